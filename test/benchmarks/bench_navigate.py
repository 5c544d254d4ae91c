"""Closed-loop navigation benchmark: success over seeds, against two baselines (issue 11).

Runs on the pure-Python simulator (the ROS path adds only transport; ``--ros-seeds`` runs it
over DDS). For each route and seed the uncertain groups are drawn from the seed, and three
controllers drive the same world from the same start:

* ``bumpers``: the real chain, as the nodes chain it: the route planner's route, the plan
  instantiator's problem, the task scheduler's itinerary, the compiler's program and the
  executor (belief from counters + sonar, loops ended on their events);
* ``dead_reckoning``: the same route driven open-loop on the counters (pure pursuit on the
  encoder and steering counter, no sonar);
* ``wall_follower``: a reactive wall follower with the same single sonar at 45 deg toward the
  route's first wall and no plan, that turns toward the route's first turn into the first
  opening after the turn window opens and stops after the route's remaining length (the best
  a planless follower can be told).

A route is ``map:goal[:start]`` (start: a place; default the map's robot_start). Success: the
program ended ``arrived`` (the baselines: stopped), within 0.5 m of the true goal, no
collision; each count comes with its 95 % Wilson interval (50 seeds bound a rate only
loosely), and with every route's runs pooled. Time is reported over (route / FAST) for the
run (over the successes, with how many of them took at most 1.5 x, the time goal) and for
the scheduler's itinerary (its ``finish.lower``): the second is what the plan allows before
it is run, so the two tell the plan's share of the time from the executor's.

``--node-timing TICK STATE_RATE [LAG]`` runs the Bumpers program at the simulator node's
timing instead of every 0.02 s step (commands applied and messages handed over once a TICK s
of sim time, the counters at STATE_RATE Hz, at most once a tick; over DDS at RTF 10: ``0.04
20``), each way LAG ticks late (a loaded machine): the same seeds' worlds as a second,
different run each, as over DDS.

Usage: ``make bench BENCH=navigate`` or
``.venv/bin/python test/benchmarks/bench_navigate.py [--seeds 50] [--first-seed 0] [--routes
second_left:lab]`` (``--first-seed S``: seeds S .. S + N - 1, a second sample of a route).
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import math
import os
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'test'))

ROUTES = ['second_left:lab', 'office:room_101:lobby', 'office:room_202:lobby',
          'office:room_404:lobby', 'rooms_hall_l_turn:leg_end', 'three_branches_right:third',
          'hall_132:end']


def _spec(route: str):
    """Split ``map:goal[:start]`` into (map file, goal, start or None)."""
    parts = route.split(':') + ['']
    return str(ROOT / 'maps' / f'{parts[0]}.yaml'), parts[1], parts[2] or None


def _world(route: str):
    from bumpers_ros.sim.model import robot_model
    from bumpers_ros.world.map import load_map
    from bumpers_ros.world.robot import load_robot
    from interpret_fixtures import plan_route
    map_file, goal, start = _spec(route)
    pose = tuple(load_map(map_file).resolve_place(start)) if start else None
    m, payload = plan_route(map_file, goal, start=pose)
    return m, payload, robot_model(load_robot(str(ROOT / 'config' / 'robot.yaml'))), goal, start


TIMING = None       # (tick s, state Hz): --node-timing, set in each worker by _init


def _init(timing) -> None:
    global TIMING
    TIMING = timing


def run_bumpers(route: str, seed: int):
    """One closed-loop run of the real chain.

    Returns (outcome, error m, sim s, wall s, route m, the itinerary's lower finish s).
    """
    from bumpers_ros.interpret.robot import ControlTiming
    from interpret_fixtures import planned, run_itinerary
    map_file, goal, start = _spec(route)
    m, payload, doc = planned(map_file, goal, start)
    timing = ControlTiming(TIMING[0], TIMING[1], int(TIMING[2]) if len(TIMING) > 2 else 0) \
        if TIMING else None
    t0 = time.perf_counter()
    run, _, world = run_itinerary(m, payload, doc, seed, timeout=1200, start=start,
                                  timing=timing)
    wall = time.perf_counter() - t0
    g = world.places[goal]
    err = math.hypot(run.final_truth[0] - g.x, run.final_truth[1] - g.y)
    ok = run.outcome.outcome == 'arrived' and err <= 0.5 and run.collisions == 0
    return ('ok' if ok else ('collided' if run.collisions else run.outcome.outcome), err,
            run.outcome.time, wall, payload['length'], float(doc['finish']['lower']))


def run_dead_reckoning(route: str, seed: int):
    """Drive the same route on the counters alone (no sonar)."""
    from bumpers_ros.interpret.belief import Belief, BeliefSettings
    from bumpers_ros.interpret.geometry import Polyline, pure_pursuit
    from bumpers_ros.sim.simulation import Simulation
    m, payload, model, goal, start = _world(route)
    path = Polyline(payload['path'])
    with Simulation(m, model, seed=seed, start=start) as sim:
        st = sim.start
        b = Belief.at(BeliefSettings(), st.x, st.y, st.yaw)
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
        return _stop_and_score(sim, goal, collided, payload)


def _stop_and_score(sim, goal, collided, route):
    """Drive off, let the coast end, and score a baseline run against the true goal."""
    sim.command(drive=0.0)
    sim.run(2.0)
    p = sim.truth().pose
    g = sim.world.places[goal]
    err = math.hypot(p.x - g.x, p.y - g.y)
    return ('collided' if collided else ('ok' if err <= 0.5 else 'missed'), err, sim.time,
            0.0, route['length'], math.nan)


def run_wall_follower(route: str, seed: int):
    """Follow the route's first wall reactively (one sonar at 45 deg), turn into an opening."""
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.sim.tricycle import wrap
    m, payload, model, goal, start = _world(route)
    segs = payload['segments']
    seg0 = next((g for g in segs if g['feedback'] == 'follow_wall'), segs[0])
    wall_side = 1.0 if seg0['wall']['side'] == 'left' else -1.0
    hold = seg0['wall']['distance'] * math.sqrt(2) / math.cos(math.radians(10))
    window_lo = (seg0['landmark'].get('bounds') or [0.0, 0.0])[0]
    rest = payload['length'] - seg0['length']
    later = [g for g in segs if g['index'] > seg0['index'] and g['feedback'] == 'follow_wall']
    turn = wrap(later[0]['entry']['yaw'] - seg0['exit']['yaw']) if later else 0.0
    turn_side = 1.0 if turn >= 0 else -1.0
    side_look = wall_side * math.pi / 4
    with Simulation(m, model, seed=seed, start=start) as sim:
        sim.command(drive=model.speeds[1], head=side_look)
        collided, phase, turned_at, look = False, 0, None, side_look
        while sim.time < 900 and not collided:
            sim.ping()
            for ev in sim.run(0.5):
                if not hasattr(ev, 'range'):
                    collided = True
                    continue
                enc = sim.counters().encoder
                if phase == 0:
                    r = ev.range if ev.kind != 'none' else model.d_max
                    if abs(ev.head_counter - look) < 0.05 and look == side_look:
                        err = max(min(r - hold, 0.5), -0.5)
                        sim.command(steering=wall_side * err * 0.6)
                    if later and enc > window_lo - 1.0 and look == side_look:
                        look = turn_side * math.pi / 2
                        sim.command(head=look, drive=model.speeds[0])
                    elif look != side_look and abs(ev.head_counter - look) < 0.05 and \
                            ev.kind == 'none':
                        phase, turned_at = 1, enc
                        sim.command(steering=turn_side * math.radians(30))
                    elif not later and enc > payload['length']:
                        phase = 3
                elif phase == 1 and enc - turned_at > 1.0:
                    sim.command(steering=0.0, head=side_look)
                    phase = 2
                elif phase == 2 and enc - turned_at > rest:
                    phase = 3
            if phase == 3:
                break
        return _stop_and_score(sim, goal, collided, payload)


RUNNERS = {'bumpers': run_bumpers, 'dead_reckoning': run_dead_reckoning,
           'wall_follower': run_wall_follower}


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple:
    """Wilson score interval of a success rate k / n (95 % at z = 1.96), as fractions.

    50 seeds tell 98 % from 90 % only loosely (49/50 is 0.89-1.00): the interval says how far
    a route's count can be taken as its rate.
    """
    if n <= 0:
        return (math.nan, math.nan)
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _rate(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f'{k}/{n} ({100.0 * k / n:.0f} %, 95 % interval {100 * lo:.0f}-{100 * hi:.0f})'


def _job(args):
    name, route, seed = args
    try:
        return name, route, seed, RUNNERS[name](route, seed)
    except Exception as exc:            # a crash is a failure of that run, not of the bench
        return name, route, seed, ('error: ' + str(exc)[:60], math.nan, 0.0, 0.0, 0.0, math.nan)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=50)
    ap.add_argument('--first-seed', type=int, default=0,
                    help='the seeds run are FIRST_SEED .. FIRST_SEED + SEEDS - 1')
    ap.add_argument('--routes', nargs='+', default=ROUTES, metavar='MAP:GOAL[:START]')
    ap.add_argument('--controllers', nargs='+', default=list(RUNNERS))
    ap.add_argument('--jobs', type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument('--verbose', action='store_true')
    ap.add_argument('--node-timing', nargs='+', type=float,
                    metavar='TICK STATE_RATE [LAG]',
                    help='the Bumpers program at the simulator node timing: commands and '
                    'messages once a TICK s of sim time, counters at STATE_RATE Hz (over DDS '
                    'at RTF 10: 0.04 20), each way LAG ticks late (default 0)')
    ap.add_argument('--ros-goals', type=int, default=0,
                    help='instead: this many goals in a row on one bringup (over DDS)')
    ap.add_argument('--ros-seeds', type=int, default=0,
                    help='instead: this many seeds per --ros-maps goal through navigate --launch')
    ap.add_argument('--ros-maps', nargs='+', default=['second_left:lab'],
                    metavar='MAP:GOAL[:START]',
                    help='goals of --ros-seeds (e.g. office:room_101:lobby; no START: the '
                         "map's robot_start)")
    ap.add_argument('--ros-jobs', type=int, default=min(2, os.cpu_count() or 1),
                    help='--ros-seeds runs at a time, each with its own ROS_DOMAIN_ID (71..79)')
    ap.add_argument('--rtf', type=float, default=20.0,
                    help='simulator speed for --ros-goals and --ros-seeds')
    a = ap.parse_args(argv)
    if a.node_timing and len(a.node_timing) not in (2, 3):
        ap.error('--node-timing takes TICK STATE_RATE [LAG]')
    if a.ros_goals or a.ros_seeds:
        from _navigate_ros import ros_goals, ros_seeds
        if a.ros_goals:
            return ros_goals(a.ros_goals, a.rtf)
        return ros_seeds(a.ros_maps, a.ros_seeds, a.rtf, a.ros_jobs)
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    jobs = [(c, mp, s) for mp in a.routes for c in a.controllers for s in seeds]
    t0 = time.time()
    results = {}
    with ProcessPoolExecutor(a.jobs, initializer=_init, initargs=(a.node_timing,)) as pool:
        for name, mp, seed, res in pool.map(_job, jobs):
            results.setdefault((mp, name), []).append((seed, res))
            if a.verbose or not res[0] == 'ok':
                print(f'  {mp} {name} seed {seed}: {res[0]} err {res[1]:.2f} m', flush=True)
    fast = 0.3048
    lag = f', {a.node_timing[2]:g} ticks late' if a.node_timing and len(a.node_timing) > 2 \
        else ''
    timing = (f', at the node timing (tick {a.node_timing[0]:g} s, counters at '
              f'{a.node_timing[1]:g} Hz{lag})' if a.node_timing else '')
    span = f'seeds {seeds[0]}..{seeds[-1]}' if a.first_seed else f'{a.seeds} seeds'
    print(f'\n{span} per route, pure-Python simulator{timing}, {a.jobs} processes, '
          f'{time.time() - t0:.0f} s wall, load average {os.getloadavg()[0]:.1f}')
    print('| route | controller | success | collided | final error median m | '
          'time / (route / FAST) median | arrived within 1.5 x | planned / (route / FAST) | '
          'sim RTF median |')
    print('|---|---|---|---|---|---|---|---|---|')
    pooled = {}
    for (mp, name), rows in sorted(results.items()):
        res = [r for _, r in rows]
        ok = [r for r in res if r[0] == 'ok']
        coll = sum(1 for r in res if r[0] == 'collided')
        errs = sorted(r[1] for r in res if math.isfinite(r[1]))
        ratio = sorted(r[2] / (r[4] / fast) for r in ok if r[4] > 0)
        rtf = sorted(r[2] / r[3] for r in ok if r[3] > 0)
        # the itinerary's own lower finish time: what the plan allows, before it is run
        plan = sorted(r[5] / (r[4] / fast) for r in res if r[4] > 0 and math.isfinite(r[5]))
        med = (lambda v: f'{v[len(v) // 2]:.2f}' if v else '-')
        quick = sum(1 for v in ratio if v <= 1.5)
        print(f'| {mp} | {name} | {_rate(len(ok), len(res))} | {coll} | {med(errs)} '
              f'| {med(ratio)} | {quick}/{len(ratio)} | {med(plan)} | {med(rtf)} |')
        k, n = pooled.get(name, (0, 0))
        pooled[name] = (k + len(ok), n + len(res))
    for name, (k, n) in sorted(pooled.items()):
        print(f'{name} over every route: {_rate(k, n)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
