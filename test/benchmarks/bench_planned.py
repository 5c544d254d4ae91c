"""Closed-loop success of the real planning chain over seeds (docs/interpreter.md).

For each map, goal and seed: the route planner's route, the plan instantiator's problem, the
task scheduler's ``solve``, the compiler and the executor on the pure-Python simulator (the
uncertain groups drawn from the seed), as the nodes chain them over DDS. Prints the outcome,
the distance of the true final pose from the true goal and the collisions per seed, and a
summary per route.

Usage: ``make bench BENCH=planned`` or
``.venv/bin/python test/benchmarks/bench_planned.py [--seeds 12] [--routes second_left:lab]``.
"""

import argparse
import math
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT), str(ROOT / 'test')]
ROUTES = ('second_left:lab', 'hall_132:end', 'second_left:hall_end')


def run(map_name: str, goal: str, seed: int, start: str = ''):
    """Plan and drive one goal; return (outcome, reason, m from the true goal, collisions)."""
    from interpret_fixtures import planned, run_itinerary
    try:
        m, route, doc = planned(str(ROOT / 'maps' / f'{map_name}.yaml'), goal, start or None)
    except AssertionError as exc:
        return 'infeasible', str(exc), math.nan, 0
    r, _, world = run_itinerary(m, route, doc, seed, timeout=1200, start=start or None)
    g = world.places[goal]
    x, y, _ = r.final_truth
    return r.outcome.outcome, r.outcome.reason, math.hypot(x - g.x, y - g.y), r.collisions


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=12)
    ap.add_argument('--routes', nargs='*', default=list(ROUTES), help='map:goal[:start]')
    args = ap.parse_args(argv)
    for spec in args.routes:
        map_name, goal, start = (spec.split(':') + [''])[:3]
        arrived = near = collided = 0
        t0 = time.time()
        for seed in range(args.seeds):
            outcome, reason, d, bumps = run(map_name, goal, seed, start)
            arrived += outcome == 'arrived'
            near += outcome == 'arrived' and d <= 0.5
            collided += bumps > 0
            print(f'{map_name} -> {goal} seed {seed:2d}: {outcome:11s} {d:5.2f} m '
                  f'collisions {bumps}  {reason}', flush=True)
        print(f'{map_name} -> {goal}: arrived {arrived}/{args.seeds}, within 0.5 m '
              f'{near}/{args.seeds}, collided {collided}/{args.seeds} '
              f'({time.time() - t0:.0f} s)\n', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
