#!/usr/bin/env python3
"""Planning chain benchmark: route -> plans -> schedule, each stage's time (issue 10).

    .venv/bin/python test/benchmarks/bench_planning.py [--pairs 10] [--repeat 3]
    make bench BENCH=planning

For ``second_left`` (start -> lab), ``hall_132`` (start -> end) and seeded place pairs of
``office``: the route query (RoutePlanner.plan, preprocessing excluded and reported
apart), the instantiation (bumpers_ros.instantiate.instantiate) and the schedule
(bumpers_ros.schedule.solve of the robot problem). Each stage is the best of ``--repeat``
runs (the cores are shared). Goal: the whole chain under 2 s for office.
"""

import argparse
from pathlib import Path
import random
import statistics
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bumpers_ros.instantiate import instantiate, load_library, NoPlan  # noqa: E402
from bumpers_ros.paths import config_path, map_path  # noqa: E402
from bumpers_ros.payload import decode, encode  # noqa: E402
from bumpers_ros.route.planner import RoutePlanner, RouteRefusal  # noqa: E402
from bumpers_ros.schedule import parse_problem, solve  # noqa: E402
from bumpers_ros.world import load_map, load_robot  # noqa: E402


def best(fn, repeat):
    """Return (result, best seconds) of ``repeat`` runs."""
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, min(times)


def chain(planner, a, b, library, robot, repeat):
    """Time the three stages for one pair; return a row dict."""
    route, t_route = best(lambda: planner.plan(a, b), repeat)
    payload = decode(encode('bumpers/route/1', **route.payload('bench')), 'bumpers/route/1')
    try:
        plans, t_inst = best(lambda: instantiate(payload, library, robot), repeat)
    except NoPlan as exc:
        return {'segments': len(payload['segments']), 'error': f'no plan: {exc}'}
    result, t_sched = best(lambda: solve(parse_problem(plans.problem, 'bench')), repeat)
    return {'segments': len(payload['segments']), 'tasks': len(plans.problem['tasks']),
            'route': t_route, 'instantiate': t_inst, 'schedule': t_sched,
            'total': t_route + t_inst + t_sched, 'feasible': result.feasible,
            'reason': result.reason, 'steps': len(result.steps)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--pairs', type=int, default=10, help='office place pairs (seeded)')
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--seed', type=int, default=0)
    args = ap.parse_args()
    robot = load_robot(config_path('robot.yaml'))
    library = load_library(config_path('plan_library.yaml'))
    cases = [('second_left', 'start', 'lab'), ('hall_132', 'start', 'end')]
    rows = []
    for name, a, b in cases:
        m = load_map(map_path(name))
        t0 = time.perf_counter()
        planner = RoutePlanner(m, robot.radius, robot.d_max)
        pre = time.perf_counter() - t0
        rows.append((name, f'{a}->{b}', pre, chain(planner, m.places[a][:2], m.places[b][:2],
                                                   library, robot, args.repeat)))
    m = load_map(map_path('office'))
    t0 = time.perf_counter()
    planner = RoutePlanner(m, robot.radius, robot.d_max)
    pre = time.perf_counter() - t0
    rng = random.Random(args.seed)
    names = sorted(m.places)
    for _ in range(args.pairs):
        a, b = rng.sample(names, 2)
        try:
            rows.append(('office', f'{a}->{b}', pre, chain(planner, m.places[a][:2],
                                                           m.places[b][:2], library, robot,
                                                           args.repeat)))
        except RouteRefusal as exc:
            rows.append(('office', f'{a}->{b}', pre, {'error': f'refused: {exc}'}))
    print(f'{"map":12} {"pair":26} {"pre s":>6} {"segs":>5} {"tasks":>6} {"route ms":>9} '
          f'{"inst ms":>8} {"sched ms":>9} {"total ms":>9}  feasible')
    for name, pair, pre, r in rows:
        if 'error' in r:
            print(f'{name:12} {pair:26} {pre:6.2f}  {r["error"]}')
            continue
        print(f'{name:12} {pair:26} {pre:6.2f} {r["segments"]:5d} {r["tasks"]:6d} '
              f'{r["route"] * 1e3:9.1f} {r["instantiate"] * 1e3:8.1f} '
              f'{r["schedule"] * 1e3:9.1f} {r["total"] * 1e3:9.1f}  {r["feasible"]}'
              f'{"" if r["feasible"] else " " + r["reason"][:60]}')
    office = [r for n, _, _, r in rows if n == 'office' and 'total' in r]
    if office:
        totals = [r['total'] for r in office]
        print(f'office chain: median {statistics.median(totals) * 1e3:.0f} ms, max '
              f'{max(totals) * 1e3:.0f} ms over {len(totals)} pairs (goal < 2000 ms); '
              f'{sum(r["feasible"] for r in office)}/{len(office)} feasible')
    return 0


if __name__ == '__main__':
    sys.exit(main())
