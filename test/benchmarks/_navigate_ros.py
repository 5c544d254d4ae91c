"""Navigation benchmarks over DDS: the five real nodes and the scheduler's itineraries (issue 11).

* :func:`ros_goals`: N goals in a row on one ``bringup``, ``/sim/reset`` before each, the
  goals alternating between two places; each goal's outcome (matched by its goal id) and
  the resident memory of every node before and after.
* :func:`ros_seeds`: success over seeds through the ROS path; each run is one
  ``navigate --launch`` process (its own bringup) with its own ``ROS_DOMAIN_ID`` (71..79),
  ``jobs`` at a time; outcome, final error against the true goal of the seed's world, time
  to goal over (route length / FAST), the simulator's achieved real-time factor and the
  interpreter's counters lag (the result's ``counters_lag``: wall time from the simulator
  publishing ``/robot/joint_states`` to the interpreter taking it).

Called from ``bench_navigate.py --ros-goals N`` and ``--ros-seeds K [--ros-maps MAP:GOAL ...]
[--ros-jobs J] [--rtf R]``.
"""

from concurrent.futures import ThreadPoolExecutor
import json
import math
import os
from pathlib import Path
import queue
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional, Sequence, Tuple

ROOT = Path(__file__).resolve().parents[2]
FAST = 0.3048                   # m/s, the robot's FAST speed (config/robot.yaml)
DOMAINS = range(71, 80)         # one ROS_DOMAIN_ID per parallel run
GOAL_TOLERANCE = 0.5            # m from the true goal for a success
DEFAULT_SPECS = ('second_left:lab',)


def exe_dir() -> Path:
    """Return the installed executables' folder (BUMPERS_INSTALL's, else install/)."""
    return Path(os.environ.get('BUMPERS_INSTALL', ROOT / 'install')) / 'lib' / 'bumpers_ros'


def rss_kib(pid: int) -> int:
    """Resident memory of a process in KiB (0 if it is gone)."""
    try:
        for line in open(f'/proc/{pid}/status'):
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def stop(proc: subprocess.Popen, wait: float = 20.0) -> None:
    """Stop a child we started, by its PID: SIGINT (it stops its own children), then kill."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(wait)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def ros_goals(n: int, rtf: float, map_name: str = 'second_left.yaml', seed: int = 3) -> int:
    """N goals in a row on one bringup (all five nodes over DDS): outcomes and memory growth."""
    import rclpy
    from nav_msgs.srv import GetPlan
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    from bumpers_ros.nodes.common import LATCHED
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    log_path = ROOT / 'log' / 'bench_navigate_bringup.log'
    log_path.parent.mkdir(exist_ok=True)
    log = open(log_path, 'w')
    bring = subprocess.Popen([str(exe_dir() / 'bringup'), '--map', map_name, '--seed',
                              str(seed), '--real-time-factor', str(rtf)], env=env, stdout=log,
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
        rss0 = {pid: rss_kib(pid) for pid in children}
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
            why = f': {res.get("reason", "")}' if res and res['outcome'] != 'arrived' else ''
            print(f'  goal {k + 1} {goals[k % 2]}: {outcomes[-1]} ({time.time() - t1:.0f} s '
                  f'wall){why}', flush=True)
        print(f'\n{n} goals on one bringup ({map_name}, seed {seed}, RTF {rtf:g}, log '
              f'{log_path}): ' + ', '.join(f'{o} {outcomes.count(o)}'
                                           for o in sorted(set(outcomes))))
        print('| node | RSS before MiB | after MiB | growth MiB |')
        print('|---|---|---|---|')
        for pid in children:
            a, b = rss0[pid] / 1024, rss_kib(pid) / 1024
            print(f'| {names[pid]} | {a:.1f} | {b:.1f} | {b - a:+.1f} |')
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        stop(bring)
        log.close()


def parse_spec(spec: str) -> Tuple[str, str, str]:
    """``MAP:GOAL[:START]`` (a map in maps/, its places or x,y) -> (map, goal, start or '').

    Without a start the robot starts at the map's ``robot_start``; the pure simulator's
    routes name theirs (``office:room_101:lobby``), and so can these, to drive the same route.
    """
    name, sep, rest = spec.partition(':')
    goal, _, start = rest.partition(':')
    if not sep or not name or not goal:
        raise ValueError(f'--ros-maps {spec!r}: must be MAP:GOAL[:START], e.g. second_left:lab '
                         'or office:room_101:lobby')
    return name[:-5] if name.endswith('.yaml') else name, goal, start


def _tag(map_name: str, goal: str, start: str) -> str:
    return f'{map_name}:{goal}' + (f':{start}' if start else '')


def true_goal(map_name: str, goal: str, seed: int) -> Tuple[float, float]:
    """Return the goal in the seed's true world, drawn as the simulator node draws it."""
    import numpy as np
    from bumpers_ros import paths
    from bumpers_ros.sim.simulation import true_amounts
    from bumpers_ros.world import load_map
    nominal = load_map(paths.map_path(f'{map_name}.yaml'))
    # the simulator's generator draws the uncertain amounts first (Simulation.__init__)
    amounts = true_amounts(nominal, {}, np.random.default_rng(int(seed)))
    world = nominal.with_amounts(amounts) if amounts else nominal
    g = world.resolve_place(goal)
    return g.x, g.y


def _run_one(map_name: str, goal: str, start: str, seed: int, rtf: float, timeout: float,
             domains: 'queue.Queue[int]') -> Dict:
    """One ``navigate --launch`` on a free domain id; its summary plus the bench's scores."""
    folder = f'{map_name}_{start}_{goal}' if start else f'{map_name}_{goal}'
    out = ROOT / 'log' / 'bench_navigate_ros' / folder / f'seed_{seed}'
    out.mkdir(parents=True, exist_ok=True)
    for stale in ('result.json', 'summary.txt', 'run.png'):
        (out / stale).unlink(missing_ok=True)
    domain = domains.get()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(domain))
    cmd = [str(exe_dir() / 'navigate'), '--launch', '--map', f'{map_name}.yaml', '--to', goal,
           '--seed', str(seed), '--real-time-factor', repr(float(rtf)), '--out', str(out),
           '--timeout', repr(float(timeout))] + (['--from', start] if start else [])
    t0 = time.monotonic()
    with open(out / 'navigate.log', 'w') as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        try:
            code = proc.wait(timeout + 180.0)     # navigate's own timeout, plus start-up
        except subprocess.TimeoutExpired:
            stop(proc, 30.0)
            code = None
        finally:
            domains.put(domain)
    row = {'map': map_name, 'goal': goal, 'start': start, 'seed': seed, 'domain': domain,
           'exit': code,
           'wall_s': time.monotonic() - t0, 'outcome': {3: 'refused', 4: 'timeout'}.get(
               code, 'no result'), 'reason': '', 'error_m': math.nan, 'ratio': math.nan,
           'sim_rtf': math.nan, 'lag_ms': math.nan, 'out': str(out)}
    try:
        doc = json.loads((out / 'result.json').read_text())
        summary = doc['summary']
    except (OSError, ValueError, KeyError):
        return row
    lag = (doc.get('result') or {}).get('counters_lag') or {}
    if isinstance(lag.get('p95'), (int, float)):
        row['lag_ms'] = 1000.0 * lag['p95']
    row.update(outcome=summary['outcome'], reason=summary.get('reason') or '')
    if summary.get('final_pose'):
        gx, gy = true_goal(map_name, goal, seed)
        x, y = summary['final_pose']
        row['error_m'] = math.hypot(x - gx, y - gy)
    length, t = summary.get('route_length_m'), summary.get('time_s')
    if isinstance(length, (int, float)) and length > 0 and isinstance(t, (int, float)):
        row['ratio'] = t / (length / FAST)
    if isinstance(summary.get('sim_rtf'), (int, float)):
        row['sim_rtf'] = float(summary['sim_rtf'])
    return row


def _median(values: Sequence[float]) -> Optional[float]:
    v = sorted(x for x in values if math.isfinite(x))
    return v[len(v) // 2] if v else None


def ros_seeds(specs: Sequence[str], seeds: int, rtf: float = 20.0, jobs: int = 2,
              timeout: float = 600.0, first_seed: int = 0) -> int:
    """Success over seeds through the ROS path (``navigate --launch``), ``jobs`` at a time."""
    try:
        pairs = [parse_spec(s) for s in specs or DEFAULT_SPECS]
        for m, g, _ in pairs:
            true_goal(m, g, first_seed)          # an unknown map or place: said before any run
    except (ValueError, OSError) as exc:
        print(f'bench_navigate: {exc}', file=sys.stderr)
        return 2
    jobs = max(1, min(int(jobs), len(DOMAINS)))
    domains: 'queue.Queue[int]' = queue.Queue()
    for d in list(DOMAINS)[:jobs]:
        domains.put(d)
    runs = [(m, g, st, s) for m, g, st in pairs for s in range(first_seed, first_seed + seeds)]
    t0 = time.time()
    load0 = os.getloadavg()
    rows: List[Dict] = []
    with ThreadPoolExecutor(jobs) as pool:
        futures = [pool.submit(_run_one, m, g, st, s, rtf, timeout, domains)
                   for m, g, st, s in runs]
        for fut in futures:
            r = fut.result()
            rows.append(r)
            print(f'  {_tag(r["map"], r["goal"], r["start"])} seed {r["seed"]} '
                  f'(domain {r["domain"]}): '
                  f'{r["outcome"]} err {r["error_m"]:.2f} m, time ratio {r["ratio"]:.2f}, '
                  f'sim RTF {r["sim_rtf"]:.1f}, counters lag p95 {r["lag_ms"]:.0f} ms, '
                  f'{r["wall_s"]:.0f} s wall'
                  + (f' -- {r["reason"][:90]}' if r['outcome'] != 'arrived' else ''),
                  flush=True)
    load1 = os.getloadavg()
    print(f'\n{seeds} seeds per goal over DDS (navigate --launch: five nodes per run, the '
          f"scheduler's itineraries), RTF {rtf:g} asked, {jobs} runs at a time, "
          f'{time.time() - t0:.0f} s wall, load average {load0[0]:.2f} at the start, '
          f'{load1[0]:.2f} at the end')
    print('| map:goal | success | collided | plan_failed | other | final error median m | '
          'time / (route / FAST) median | sim RTF median | counters lag p95 ms median |')
    print('|---|---|---|---|---|---|---|---|---|')
    for m, g, st in pairs:
        mine = [r for r in rows if (r['map'], r['goal'], r['start']) == (m, g, st)]
        ok = [r for r in mine if r['outcome'] == 'arrived' and r['error_m'] <= GOAL_TOLERANCE]
        coll = sum(r['outcome'] == 'collided' for r in mine)
        failed = sum(r['outcome'] == 'plan_failed' for r in mine)
        other = len(mine) - len(ok) - coll - failed
        fmt = (lambda v: '-' if v is None else f'{v:.2f}')
        print(f'| {_tag(m, g, st)} | {len(ok)}/{len(mine)} '
              f'({100.0 * len(ok) / len(mine):.0f} %) | '
              f'{coll} | {failed} | {other} | {fmt(_median([r["error_m"] for r in mine]))} | '
              f'{fmt(_median([r["ratio"] for r in ok]))} | '
              f'{fmt(_median([r["sim_rtf"] for r in mine]))} | '
              f'{fmt(_median([r["lag_ms"] for r in mine]))} |')
    print('success: arrived and the true final pose within '
          f'{GOAL_TOLERANCE} m of the true goal; other: arrived too far off, refused, '
          'timeout or no result; counters lag: wall time from the simulator publishing '
          '/robot/joint_states to the interpreter taking it (x RTF in sim time)')
    return 0
