"""Closed-loop navigation benchmark: success over seeds, against two baselines (issue 11).

Runs on the pure-Python simulator (the ROS path adds only transport): for each seed the
uncertain groups are drawn from the seed, the route comes from the route planner, the
program from the interpreter's compiler on the test fixture's itinerary (the hand-built
schedule of test/interpret_fixtures.py), and three controllers drive the same world:

* ``bumpers``: the interpreter's executor (belief from counters + sonar, loops on events);
* ``dead_reckoning``: the same route driven open-loop on the counters (pure pursuit on the
  encoder and steering counter, no sonar);
* ``wall_follower``: a reactive right-wall follower with the same single sonar at -45 deg and
  no plan, that turns left into the first opening after the route's turn window opens and
  stops after the route's remaining length (the best a planless follower can be told).

Usage: ``make bench BENCH=navigate`` or
``.venv/bin/python test/benchmarks/bench_navigate.py [--seeds 50] [--maps second_left]``.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import json
import math
import os
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'test'))

GOALS = {'second_left': ['lab'], 'hall_132': ['end'], 'office': ['room_101']}


def _world(map_name, seed):
    from bumpers_ros.sim.model import robot_model
    from bumpers_ros.world.robot import load_robot
    from interpret_fixtures import plan_route
    m, route = plan_route(str(ROOT / 'maps' / f'{map_name}.yaml'), GOALS[map_name][0])
    return m, route, robot_model(load_robot(str(ROOT / 'config' / 'robot.yaml')))


def run_bumpers(map_name, seed):
    """One closed-loop run of the interpreter; (outcome, error m, sim s, wall s, route m)."""
    from bumpers_ros.interpret import compile_schedule, Executor, RobotLimits
    from bumpers_ros.interpret.robot import run_simulation, SimulationRobot
    from bumpers_ros.sim.simulation import Simulation
    from interpret_fixtures import itinerary
    m, route, model = _world(map_name, seed)
    prog = compile_schedule(itinerary(route, m), route)
    goal = GOALS[map_name][0]
    with Simulation(m, model, seed=seed) as sim:
        ex = Executor(prog, m, SimulationRobot(sim), RobotLimits.from_model(model))
        t0 = time.perf_counter()
        run = run_simulation(sim, ex, timeout=900)
        wall = time.perf_counter() - t0
        g = sim.world.places[goal]
        err = math.hypot(run.final_truth[0] - g.x, run.final_truth[1] - g.y)
        ok = run.outcome.outcome == 'arrived' and err <= 0.5 and run.collisions == 0
        return ('ok' if ok else run.outcome.outcome, err, run.outcome.time, wall,
                route['length'])


def run_dead_reckoning(map_name, seed):
    """Drive the same route on the counters alone (no sonar)."""
    from bumpers_ros.interpret.belief import Belief, BeliefSettings
    from bumpers_ros.interpret.geometry import Polyline, pure_pursuit
    from bumpers_ros.sim.simulation import Simulation
    m, route, model = _world(map_name, seed)
    goal = GOALS[map_name][0]
    path = Polyline(route['path'])
    with Simulation(m, model, seed=seed) as sim:
        st = route['segments'][0]['entry']
        b = Belief.at(BeliefSettings(), st['x'], st['y'], st['yaw'])
        enc, s = 0.0, 0.0
        sim.command(drive=model.speeds[1])
        collided = False
        while sim.time < 900:
            for ev in sim.step():
                if not hasattr(ev, 'range'):
                    collided = True
            c = sim.counters()
            b.predict(c.encoder - enc, c.steering, c.stamp)
            enc = c.encoder
            s, _ = path.project(b.x, b.y, s - 0.5, s + 2.0)
            if collided or s >= path.length - 0.02:
                break
            x, y, _ = path.at(s + 0.5)
            sim.command(steering=round(pure_pursuit(b.x, b.y, b.yaw, (x, y), model.wheelbase,
                                                    model.steer_limit) / model.steer_step)
                        * model.steer_step)
        return _stop_and_score(sim, goal, collided, route)


def _stop_and_score(sim, goal, collided, route):
    """Drive off, let the coast end, and score a baseline run against the true goal."""
    sim.command(drive=0.0)
    sim.run(2.0)
    p = sim.truth().pose
    g = sim.world.places[goal]
    err = math.hypot(p.x - g.x, p.y - g.y)
    return ('collided' if collided else ('ok' if err <= 0.5 else 'missed'), err, sim.time,
            0.0, route['length'])


def run_wall_follower(map_name, seed):
    """Follow the right wall reactively (one sonar at -45 deg), left into an opening."""
    from bumpers_ros.sim.simulation import Simulation
    m, route, model = _world(map_name, seed)
    goal = GOALS[map_name][0]
    seg0 = route['segments'][0]
    hold = seg0['wall']['distance'] * math.sqrt(2) / math.cos(math.radians(10))
    lm = seg0['landmark']
    window_lo = (lm.get('bounds') or [0.0, 0.0])[0]
    rest = route['length'] - seg0['length']
    with Simulation(m, model, seed=seed) as sim:
        sim.command(drive=model.speeds[1], head=-math.pi / 4)
        collided, phase, turned_at, look = False, 0, None, -math.pi / 4
        while sim.time < 900 and not collided:
            sim.ping()
            for ev in sim.run(0.5):
                if not hasattr(ev, 'range'):
                    collided = True
                    continue
                enc = sim.counters().encoder
                if phase == 0:
                    r = ev.range if ev.kind != 'none' else model.d_max
                    if abs(ev.head_counter - look) < 0.05 and look < 0:
                        err = max(min(r - hold, 0.5), -0.5)
                        sim.command(steering=-err * 0.6)
                    if enc > window_lo - 1.0 and look < 0:
                        look = math.pi / 2
                        sim.command(head=look, drive=model.speeds[0])
                    elif look > 0 and abs(ev.head_counter - look) < 0.05 and \
                            ev.kind == 'none':
                        phase, turned_at = 1, enc
                        sim.command(steering=math.radians(30))
                elif phase == 1 and enc - turned_at > 1.0:
                    sim.command(steering=0.0, head=-math.pi / 4)
                    phase = 2
                elif phase == 2 and enc - turned_at > rest:
                    phase = 3
            if phase == 3:
                break
        return _stop_and_score(sim, goal, collided, route)


def _rss_kib(pid: int) -> int:
    try:
        for line in open(f'/proc/{pid}/status'):
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def ros_goals(n: int, rtf: float, map_name: str = 'second_left.yaml') -> int:
    """N goals in a row on one bringup (all five nodes over DDS): outcomes and memory growth."""
    import signal
    import subprocess
    import rclpy
    from nav_msgs.srv import GetPlan
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    from bumpers_ros.nodes.common import LATCHED
    exe_dir = Path(os.environ.get('BUMPERS_INSTALL', ROOT / 'install')) / 'lib' / 'bumpers_ros'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    log_path = ROOT / 'log' / 'bench_navigate_bringup.log'
    log_path.parent.mkdir(exist_ok=True)
    log = open(log_path, 'w')
    bring = subprocess.Popen([str(exe_dir / 'bringup'), '--map', map_name, '--seed', '3',
                              '--real-time-factor', str(rtf)], env=env, stdout=log,
                             stderr=subprocess.STDOUT, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node('bench_navigate_goals')
    results, routes = [], []
    node.create_subscription(String, '/bumpers/result', results.append, LATCHED)
    node.create_subscription(String, '/bumpers/route', routes.append, LATCHED)
    nav = node.create_client(GetPlan, '/bumpers/navigate')
    reset = node.create_client(Trigger, '/sim/reset')
    try:
        t0 = time.time()
        while not (nav.service_is_ready() and reset.service_is_ready()) and \
                time.time() - t0 < 60:
            rclpy.spin_once(node, timeout_sec=0.2)
        children = [int(p) for p in subprocess.run(
            ['pgrep', '-P', str(bring.pid)], capture_output=True, text=True).stdout.split()]
        names = {pid: next((a.rsplit('/', 1)[-1] for a in
                            open(f'/proc/{pid}/cmdline').read().split('\0')
                            if '/lib/bumpers_ros/' in a), str(pid)) for pid in children}
        rss0 = {pid: _rss_kib(pid) for pid in children}
        outcomes = []
        goals = [(24.75, 9.0), (28.5, 1.5)]
        for k in range(n):
            fut = reset.call_async(Trigger.Request())
            rclpy.spin_until_future_complete(node, fut, timeout_sec=10)
            seen = len(routes)
            req = GetPlan.Request()
            req.goal.header.frame_id = 'map'
            req.goal.pose.position.x, req.goal.pose.position.y = goals[k % 2]
            fut = nav.call_async(req)
            rclpy.spin_until_future_complete(node, fut, timeout_sec=30)
            t1 = time.time()
            while len(routes) <= seen and time.time() - t1 < 20:
                rclpy.spin_once(node, timeout_sec=0.1)
            gid = json.loads(routes[-1].data)['goal_id'] if len(routes) > seen else None
            res = None
            while res is None and time.time() - t1 < 600:
                rclpy.spin_once(node, timeout_sec=0.1)
                mine = [json.loads(r.data) for r in results
                        if json.loads(r.data).get('goal_id') == gid]
                res = mine[-1] if mine else None
            outcomes.append(res['outcome'] if res else 'no result')
            print(f'  goal {k + 1}: {outcomes[-1]} ({time.time() - t1:.0f} s wall)', flush=True)
        print(f'\n{n} goals on one bringup ({map_name}, RTF {rtf:g}, log {log_path}): '
              + ', '.join(f'{o} {outcomes.count(o)}' for o in sorted(set(outcomes))))
        print('| node | RSS before MiB | after MiB | growth MiB |')
        print('|---|---|---|---|')
        for pid in children:
            a, b = rss0[pid] / 1024, _rss_kib(pid) / 1024
            print(f'| {names[pid]} | {a:.1f} | {b:.1f} | {b - a:+.1f} |')
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        bring.send_signal(signal.SIGINT)
        try:
            bring.wait(20)
        except subprocess.TimeoutExpired:
            bring.kill()


RUNNERS = {'bumpers': run_bumpers, 'dead_reckoning': run_dead_reckoning,
           'wall_follower': run_wall_follower}


def _job(args):
    name, map_name, seed = args
    try:
        return name, map_name, seed, RUNNERS[name](map_name, seed)
    except Exception as exc:            # a crash is a failure of that run, not of the bench
        return name, map_name, seed, ('error: ' + str(exc)[:60], math.nan, 0.0, 0.0, 0.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=50)
    ap.add_argument('--maps', nargs='+', default=['second_left', 'hall_132'])
    ap.add_argument('--controllers', nargs='+', default=list(RUNNERS))
    ap.add_argument('--jobs', type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument('--verbose', action='store_true')
    ap.add_argument('--ros-goals', type=int, default=0,
                    help='instead: this many goals in a row on one bringup (over DDS)')
    ap.add_argument('--rtf', type=float, default=20.0, help='simulator speed for --ros-goals')
    a = ap.parse_args(argv)
    if a.ros_goals:
        return ros_goals(a.ros_goals, a.rtf)
    jobs = [(c, mp, s) for mp in a.maps for c in a.controllers for s in range(a.seeds)]
    t0 = time.time()
    results = {}
    with ProcessPoolExecutor(a.jobs) as pool:
        for name, mp, seed, res in pool.map(_job, jobs):
            results.setdefault((mp, name), []).append((seed, res))
            if a.verbose or not res[0] == 'ok':
                print(f'  {mp} {name} seed {seed}: {res[0]} err {res[1]:.2f} m', flush=True)
    fast = 0.3048
    print(f'\n{a.seeds} seeds per map, pure-Python simulator, {a.jobs} processes, '
          f'{time.time() - t0:.0f} s wall')
    print('| map | controller | success | collided | final error median m | '
          'time / (route / FAST) median | sim RTF median |')
    print('|---|---|---|---|---|---|---|')
    for (mp, name), rows in sorted(results.items()):
        res = [r for _, r in rows]
        ok = [r for r in res if r[0] == 'ok']
        coll = sum(1 for r in res if r[0] == 'collided')
        errs = sorted(r[1] for r in res if math.isfinite(r[1]))
        ratio = sorted(r[2] / (r[4] / fast) for r in ok if r[4] > 0)
        rtf = sorted(r[2] / r[3] for r in ok if r[3] > 0)
        med = (lambda v: f'{v[len(v) // 2]:.2f}' if v else '-')
        print(f'| {mp} | {name} | {len(ok)}/{len(res)} ({100.0 * len(ok) / len(res):.0f} %) '
              f'| {coll} | {med(errs)} | {med(ratio)} | {med(rtf) if rtf else "-"} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
