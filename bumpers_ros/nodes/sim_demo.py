"""``sim_demo``: drive the simulated Hero-1 down the default hallway and show its errors.

Starts the ``simulator`` executable from the same install directory as a child process,
drives a scripted route over DDS (FAST down the hallway, a steering change, SLOW, drive off and
coast, head sweeps with pings) and prints what the counters and the sonar said next to the
ground truth. The child is always stopped, also on Ctrl-C or an error. As a demo (not a
planner) it reads ``/sim/ground_truth``.
"""

import argparse
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable, List, Optional

from bumpers_ros.nodes.bringup import stop
from bumpers_ros.nodes.common import SENSOR_QOS, yaw_of

FAST, MEDIUM, SLOW = 0.3048, 0.12192, 0.06096
INTERRUPTED = False     # set by SIGINT / SIGTERM


def parse_args(argv):
    ap = argparse.ArgumentParser(prog='sim_demo', description=__doc__.splitlines()[0])
    ap.add_argument('--map', default='second_left.yaml', help='map file or name (maps/)')
    ap.add_argument('--seed', type=int, default=0, help='simulator seed')
    ap.add_argument('--real-time-factor', type=float, default=20.0,
                    help='sim seconds per wall second')
    ap.add_argument('--timeout', type=float, default=60.0, help='wall seconds for the whole run')
    return ap.parse_args(argv)


def simulator_executable() -> Path:
    """Return the ``simulator`` installed next to this program (``lib/bumpers_ros/``)."""
    return Path(sys.argv[0]).resolve().parent / 'simulator'


def start_simulator(args, log) -> subprocess.Popen:
    exe = simulator_executable()
    if not exe.exists():
        raise FileNotFoundError(f'{exe} not found: run sim_demo from the install tree')
    cmd = [str(exe), '--ros-args', '-p', f'map:={args.map}', '-p', f'seed:={args.seed}',
           '-p', f'real_time_factor:={float(args.real_time_factor)}']
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)


class DemoFailed(RuntimeError):
    """The simulator died or stopped answering."""


class Driver:
    """The demo's rclpy node: commands, pings, and what came back."""

    def __init__(self, proc, deadline: float, world, wheelbase: float):
        import rclpy
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState, Range
        from std_msgs.msg import Empty

        self.JointState, self.Empty = JointState, Empty
        self.proc, self.deadline, self.world = proc, deadline, world
        self.wheelbase = wheelbase
        self.node = rclpy.create_node('sim_demo')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.clock = None
        self.joints = self.truth = self.true_joints = None
        self.sonar: List = []
        n = self.node
        n.create_subscription(Clock, '/clock', lambda m: setattr(self, 'clock', m), 10)
        n.create_subscription(JointState, '/robot/joint_states', self._on_joints, SENSOR_QOS)
        n.create_subscription(JointState, '/sim/true_joint_states',
                              lambda m: setattr(self, 'true_joints', m), SENSOR_QOS)
        n.create_subscription(Odometry, '/sim/ground_truth',
                              lambda m: setattr(self, 'truth', m), SENSOR_QOS)
        n.create_subscription(Range, '/robot/sonar', self.sonar.append, SENSOR_QOS)
        self.cmd = n.create_publisher(JointState, '/robot/cmd', SENSOR_QOS)
        self.ping_pub = n.create_publisher(Empty, '/robot/ping', SENSOR_QOS)
        self.dead_reckoning = None
        self._last_encoder = None
        self.rows: List[tuple] = []

    def _on_joints(self, msg) -> None:
        from bumpers_ros.sim.tricycle import advance, TricyclePose
        self.joints = msg
        enc, steer = msg.position[0], msg.position[1]
        if self.dead_reckoning is None and self.truth is not None:   # standing at the start
            p = self.truth.pose.pose
            self.dead_reckoning = TricyclePose(p.position.x, p.position.y, yaw_of(p.orientation))
            self._last_encoder = enc
        elif self.dead_reckoning is not None:
            self.dead_reckoning = advance(self.dead_reckoning, enc - self._last_encoder, steer,
                                          self.wheelbase)
            self._last_encoder = enc

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()

    def now(self) -> float:
        """Latest sim time heard on /clock."""
        if self.clock is None:
            return 0.0
        return self.clock.clock.sec + self.clock.clock.nanosec * 1e-9

    def wait(self, predicate: Callable[[], bool], what: str) -> None:
        while not predicate():
            if INTERRUPTED:
                raise KeyboardInterrupt
            if self.proc.poll() is not None:
                raise DemoFailed(f'the simulator exited (code {self.proc.returncode}) while '
                                 f'waiting for {what}')
            if time.monotonic() > self.deadline:
                raise DemoFailed(f'timed out waiting for {what}')
            self.executor.spin_once(timeout_sec=0.01)

    def sleep(self, sim_seconds: float) -> None:
        end = self.now() + sim_seconds
        self.wait(lambda: self.now() >= end, f'{sim_seconds:g} s of sim time')

    def send(self, drive: Optional[float] = None, steering: Optional[float] = None,
             head: Optional[float] = None) -> None:
        """One /robot/cmd: drive speed (m/s) and steering/head angles (rad); None = unchanged."""
        msg = self.JointState()
        for name, value in (('drive_wheel', drive), ('steering', steering), ('head', head)):
            if value is None:
                continue
            msg.name.append(name)
            msg.position.append(0.0 if name == 'drive_wheel' else float(value))
            msg.velocity.append(float(value) if name == 'drive_wheel' else 0.0)
        self.cmd.publish(msg)

    def turn_head(self, angle: float) -> None:
        self.send(head=angle)
        self.sleep(0.1)
        self.wait(lambda: abs(self.joints.position[2] - angle) < 1e-4, 'the head to turn')

    def ping(self):
        n = len(self.sonar)
        self.ping_pub.publish(self.Empty())
        self.wait(lambda: len(self.sonar) > n, 'a sonar reading')
        return self.sonar[n]

    def record(self, action: str, reading=None) -> None:
        """One table row from a state whose counters and truth carry the same stamp."""
        self.sleep(0.06)
        stamp = lambda m: (m.header.stamp.sec, m.header.stamp.nanosec)  # noqa: E731
        self.wait(lambda: stamp(self.joints) == stamp(self.truth) == stamp(self.true_joints),
                  'a consistent state')
        j, tj, p = self.joints, self.true_joints, self.truth.pose.pose
        yaw = yaw_of(p.orientation)
        expected = None
        if reading is not None:
            beam = yaw + tj.position[2]
            expected = cone_range(self.world, p.position.x, p.position.y, beam,
                                  reading.field_of_view / 2, reading.max_range)
        dr = self.dead_reckoning
        st = self.truth.header.stamp
        self.rows.append((st.sec + st.nanosec * 1e-9, action, j.position[0], tj.position[0],
                          math.degrees(j.position[1]), math.degrees(tj.position[1]),
                          math.degrees(j.position[2]), math.degrees(tj.position[2]),
                          None if reading is None else reading.range, expected,
                          p.position.x, p.position.y, math.degrees(yaw),
                          dr.x if dr else math.nan, dr.y if dr else math.nan))


def _interrupted(_signum, _frame) -> None:
    global INTERRUPTED
    INTERRUPTED = True


def cone_range(world, x: float, y: float, beam: float, phi: float, d_max: float) -> float:
    """Return what a perfect sonar reads from a pose on the nominal map: the nearest wall."""
    from shapely.geometry import LineString, Point
    best, origin = d_max, Point(x, y)
    walls = [w.geometry.boundary if w.closed else w.geometry for w in world.walls]
    for k in range(41):
        a = beam - phi + 2 * phi * k / 40
        ray = LineString([(x, y), (x + d_max * math.cos(a), y + d_max * math.sin(a))])
        for w in walls:
            hit = ray.intersection(w)
            if not hit.is_empty:
                best = min(best, hit.distance(origin))
    return best


def script(d: Driver) -> None:
    """Drive the scripted route, recording a table row after each move."""
    d.record('start')
    d.turn_head(-math.pi / 2)
    d.record('head -90 (right wall)', d.ping())
    d.send(drive=FAST, steering=0.0)
    for k in range(3):
        d.sleep(4.0)
        d.record(f'FAST {4 * (k + 1)} s', d.ping())
    d.send(drive=MEDIUM, steering=math.radians(15))
    d.sleep(3.0)
    d.record('MEDIUM, steer +15', d.ping())
    d.send(steering=math.radians(-15))
    d.sleep(3.0)
    d.record('steer -15', d.ping())
    d.send(drive=SLOW, steering=0.0)
    d.sleep(8.0)
    d.record('SLOW 8 s', d.ping())
    d.send(drive=FAST)
    d.sleep(4.0)
    d.record('FAST 4 s')
    d.send(drive=0.0)
    d.record('drive off')
    d.sleep(3.0)
    d.record('coasted')
    for deg, label in ((90, 'left wall'), (0, 'ahead'), (-45, 'right, 45 deg')):
        d.turn_head(math.radians(deg))
        d.record(f'head {deg:+d} ({label})', d.ping())


def print_table(rows, out=sys.stdout) -> None:
    head = (f'{"t[s]":>6}  {"action":<24} {"encoder":>8} {"travel":>8} {"steer c/t [deg]":>15} '
            f'{"head c/t [deg]":>16} {"sonar":>6} {"map":>6} {"true x,y,yaw":>20} '
            f'{"dead-reckoned":>14}')
    print(head, file=out)
    print('-' * len(head), file=out)
    for r in rows:
        t, action, enc, trav, sc, stt, hc, ht, rng, exp, x, y, yaw, dx, dy = r
        sonar = f'{rng:6.3f}' if rng is not None else '     -'
        mp = f'{exp:6.3f}' if exp is not None else '     -'
        print(f'{t:6.1f}  {action:<24} {enc:8.3f} {trav:8.3f} {sc:7.1f}/{stt:<7.1f} '
              f'{hc:8.1f}/{ht:<7.1f} {sonar} {mp} {x:7.3f},{y:6.3f},{yaw:6.1f} '
              f'{dx:7.3f},{dy:6.3f}', file=out)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from bumpers_ros import paths
    from bumpers_ros.world.map import load_map, MapError
    from bumpers_ros.world.robot import load_robot, RobotConfigError
    try:
        world = load_map(paths.map_path(args.map))
        wheelbase = load_robot(paths.config_path(paths.DEFAULT_ROBOT)).body.wheelbase
    except (MapError, RobotConfigError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    # Ctrl-C (or SIGTERM) only sets a flag that the wait loop turns into KeyboardInterrupt:
    # rclpy's own handler, or an exception raised inside rclpy's C++ calls, would surface as
    # an unrelated error; so the child is always stopped and the exit code is 130
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _interrupted)
    log = tempfile.NamedTemporaryFile('w+', prefix='sim_demo-', suffix='.log', delete=False)
    proc = start_simulator(args, log)
    code = 1
    driver = None
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    try:
        driver = Driver(proc, time.monotonic() + args.timeout, world, wheelbase)
        driver.wait(lambda: driver.joints is not None and driver.truth is not None
                    and driver.true_joints is not None and driver.clock is not None
                    and driver.dead_reckoning is not None,
                    'the simulator to start')
        driver.wait(lambda: driver.cmd.get_subscription_count() > 0
                    and driver.ping_pub.get_subscription_count() > 0, 'the simulator to listen')
        print(f'sim_demo: map {world.name}, seed {args.seed}, real-time factor '
              f'{args.real_time_factor:g}, simulator pid {proc.pid}; counters (c) versus truth '
              '(t); "map" is what a perfect sonar reads from the true pose on the nominal map',
              flush=True)
        script(driver)
        print_table(driver.rows)
        dr, p = driver.dead_reckoning, driver.truth.pose.pose.position
        print(f'\ndead reckoning from the counters ends at ({dr.x:.3f}, {dr.y:.3f}); the robot '
              f'is really at ({p.x:.3f}, {p.y:.3f}): {math.hypot(dr.x - p.x, dr.y - p.y):.3f} m '
              'apart')
        code = 0
    except (KeyboardInterrupt, ExternalShutdownException):
        print('sim_demo: interrupted', file=sys.stderr)
        code = 130
    except DemoFailed as exc:
        print(f'sim_demo: {exc}', file=sys.stderr)
        log.flush()
        print(Path(log.name).read_text()[-3000:], file=sys.stderr)
    finally:
        stop({'simulator': proc})
        if driver is not None:
            driver.close()
        rclpy.try_shutdown()
        log.close()
        os.unlink(log.name)
    return code


if __name__ == '__main__':
    sys.exit(main())
