"""Simulator speed on office.yaml: real-time factor while driving with 10 pings/s, cost of a ping.

Usage: ``make bench BENCH=sim`` or ``.venv/bin/python test/benchmarks/bench_sim.py
[--map office.yaml] [--seconds 600] [--no-node]``. Prints a table. It also runs the
``simulator`` executable (after ``make build``, in a sourced install; ``--no-node`` skips it)
at real_time_factor 50, 1000 and 5000, the robot driving, and reports the sim
seconds per wall second it delivers over DDS, publishing everything, and its CPU use.
"""

import argparse
import math
import os
from pathlib import Path
import random
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bumpers_ros import paths  # noqa: E402
from bumpers_ros.sim.simulation import Collision, Simulation  # noqa: E402
from bumpers_ros.world.map import load_map, Pose2D  # noqa: E402
from bumpers_ros.world.robot import load_robot  # noqa: E402

FAST = 0.3048


def wander(sim: Simulation, seconds: float, rng: random.Random) -> dict:
    """Drive FAST with a new random steering every 4 s; after a bump, move away from the wall."""
    sim.command(drive=FAST, steering=0.0, head=math.radians(45))
    counts = {'steps': 0, 'pings': 0, 'collisions': 0, 'distance': 0.0}
    next_change, backing, last = 4.0, None, sim.travel
    end = sim.time + seconds
    while sim.time < end:
        for ev in sim.step():
            if isinstance(ev, Collision):
                counts['collisions'] += 1
                dx, dy = ev.point[0] - ev.pose.x, ev.point[1] - ev.pose.y
                c, s = math.cos(ev.pose.yaw), math.sin(ev.pose.yaw)
                ahead, left = dx * c + dy * s, dy * c - dx * s
                direction = -1.0 if ahead > 0 else 1.0
                away = -0.6 if left > 0 else 0.6           # turn the heading away from the wall
                sim.command(drive=direction * FAST, steering=away * direction)
                backing = sim.time + 2.0
            else:
                counts['pings'] += 1
        counts['steps'] += 1
        counts['distance'] += abs(sim.travel - last)
        last = sim.travel
        if backing is not None and sim.time >= backing:
            backing = None
            sim.command(drive=FAST, steering=rng.uniform(-0.5, 0.5))
        elif backing is None and sim.time >= next_change:
            next_change = sim.time + 4.0
            sim.command(steering=rng.uniform(-0.5, 0.5), head=rng.uniform(-1.5, 1.5))
    return counts


def bench_core(map_file: Path, seconds: float) -> list:
    world = load_map(map_file)
    robot = load_robot(paths.config_path('robot.yaml'))
    rows = []
    for rate in (0.0, 10.0):
        with Simulation(world, robot, seed=1, sonar_rate=rate) as sim:
            t0 = time.perf_counter()
            counts = wander(sim, seconds, random.Random(2))
            wall = time.perf_counter() - t0
            travel = counts['distance']
        rows.append((f'drive, {rate:g} pings/s', seconds / wall,
                     wall / counts['steps'] * 1e6, counts['pings'], counts['collisions'], travel))
    # one ping alone: the fan of rays from random free poses
    with Simulation(world, robot, seed=3) as sim:
        rng = random.Random(4)
        poses = []
        x0, y0, x1, y1 = world.bounds()
        while len(poses) < 300:
            p = Pose2D(rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
            if sim.place(p):
                poses.append(p)
        t0 = time.perf_counter()
        for p in poses * 3:
            sim.place(p)
            sim.physics.cast_fan(p.x, p.y, p.yaw)
        cast = (time.perf_counter() - t0) / (3 * len(poses))
        t0 = time.perf_counter()
        for p in poses * 3:
            sim.place(p)
        place = (time.perf_counter() - t0) / (3 * len(poses))
        t0 = time.perf_counter()
        for p in poses * 3:
            sim.place(p)
            sim._measure()
        measure = (time.perf_counter() - t0) / (3 * len(poses))
    return rows, (cast - place) * 1e6, (measure - place) * 1e6, sim.model.sonar_rays


def bench_node(map_file: Path, wall_seconds: float) -> list:
    """Measure the sim seconds per wall second the node delivers over DDS, and its CPU use."""
    import rclpy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    exe = ROOT / 'install' / 'lib' / 'bumpers_ros' / 'simulator'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    rows = []
    rclpy.init()
    node = rclpy.create_node('bench_sim')
    stamps = []
    node.create_subscription(Clock, '/clock', lambda m: stamps.append(
        (time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)), 10)
    cmd = node.create_publisher(JointState, '/robot/cmd', 10)
    rng = random.Random(5)

    def drive():
        """Keep the robot moving: forward or back, a random steering, every 0.5 s of wall."""
        msg = JointState(name=['drive_wheel', 'steering'], position=[0.0, rng.uniform(-.5, .5)],
                         velocity=[rng.choice([FAST, -FAST]), 0.0])
        cmd.publish(msg)
    timer = node.create_timer(0.5, drive)
    try:
        for rtf in (50.0, 1000.0, 5000.0):
            proc = subprocess.Popen(
                [str(exe), '--ros-args', '-p', f'map:={map_file}',
                 '-p', f'real_time_factor:={rtf}', '-p', 'sonar_rate:=10.0'], env=env,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            try:
                stamps.clear()
                end = time.monotonic() + 20
                while len(stamps) < 20 and time.monotonic() < end:
                    rclpy.spin_once(node, timeout_sec=0.05)
                cpu0 = _cpu(proc.pid)
                w0, s0 = stamps[-1]
                end = time.monotonic() + wall_seconds
                while time.monotonic() < end:
                    rclpy.spin_once(node, timeout_sec=0.05)
                w1, s1 = stamps[-1]
                cpu = (_cpu(proc.pid) - cpu0) / (w1 - w0)
                rows.append((rtf, (s1 - s0) / (w1 - w0), cpu * 100))
            finally:
                proc.send_signal(2)
                try:
                    proc.wait(5)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
    finally:
        node.destroy_timer(timer)
        node.destroy_node()
        rclpy.try_shutdown()
    return rows


def _cpu(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--map', default='office.yaml')
    ap.add_argument('--seconds', type=float, default=600.0, help='sim seconds per core run')
    ap.add_argument('--no-node', action='store_true',
                    help='skip the simulator node (measured when install/ holds it)')
    ap.add_argument('--node-seconds', type=float, default=5.0)
    args = ap.parse_args(argv)
    map_file = paths.map_path(args.map)
    world = load_map(map_file)
    print(f'map {world.name}: {len(world.edges())} wall segments, {len(world.floors)} floor '
          f'patches; step 0.02 s; {args.seconds:g} s of sim time per run')
    rows, cast_us, measure_us, rays = bench_core(map_file, args.seconds)
    print(f'{"core simulation (no ROS)":<26} {"RTF":>8} {"us/step":>8} {"pings":>6} '
          f'{"bumps":>6} {"driven m":>9}')
    for name, rtf, per_step, pings, bumps, travel in rows:
        print(f'{name:<26} {rtf:8.0f} {per_step:8.1f} {pings:6d} {bumps:6d} {travel:9.1f}')
    print(f'one ping: ray fan of {rays} rays {cast_us:.0f} us; whole reading (fan, floor '
          f'surface, error) {measure_us:.0f} us')
    exe = ROOT / 'install' / 'lib' / 'bumpers_ros' / 'simulator'
    if not args.no_node and exe.exists():
        print(f'{"simulator node (DDS)":<26} {"asked RTF":>10} {"got RTF":>8} {"CPU %":>6}')
        for rtf, got, cpu in bench_node(map_file, args.node_seconds):
            print(f'{"drive, 10 pings/s":<26} {rtf:10.0f} {got:8.1f} {cpu:6.0f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
