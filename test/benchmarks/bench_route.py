#!/usr/bin/env python3
"""Route planner benchmark: preprocessing and query times per map, and a scaling table.

    .venv/bin/python test/benchmarks/bench_route.py [--pairs 20] [--sizes 50,200,800,3200]
    make bench BENCH=route

Preprocessing = raster, regions, V-areas, V-regions and their graph (RoutePlanner()).
A query = conduit search, centerline and segments for one pair of the map's places (seeded);
each is run ``--repeat`` times and the best time counts (the machine's cores are shared);
``q_max1`` is the slowest single first run (no repeats: what a caller sees under load).
Goals (docs/route.md): office preprocessed in under 5 s, a query under 50 ms.
"""

import argparse
from dataclasses import replace
import os
from pathlib import Path
import random
import statistics
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bumpers_ros.paths import config_path  # noqa: E402
from bumpers_ros.route.planner import RoutePlanner, RouteRefusal  # noqa: E402
from bumpers_ros.route.settings import load_settings  # noqa: E402
from bumpers_ros.world import load_map, load_robot, parse_map  # noqa: E402
from bumpers_ros.world.generate import BENCHMARK_SIZES, office_floor, segment_count  # noqa


SETTINGS = None      # the default settings file; --no-visibility replaces it


def measure(m, radius, d_max, pairs, repeat, seed=0):
    """Preprocess once (timed) and run seeded place-pair queries (each the best of repeat)."""
    t0 = time.perf_counter()
    planner = RoutePlanner(m, radius, d_max, SETTINGS)
    pre = time.perf_counter() - t0
    names = sorted(m.places)
    rng = random.Random(seed)
    times, first_runs, refused, zero_f = [], [], 0, 0
    planner.plan(m.places[names[0]][:2], m.places[names[-1]][:2])     # warm-up
    for _ in range(pairs):
        a, b = rng.sample(names, 2)
        best = float('inf')
        for k in range(repeat):
            t0 = time.perf_counter()
            try:
                route = planner.plan(m.places[a][:2], m.places[b][:2])
                zero_f += route.crosses_0f and k == 0
            except RouteRefusal:
                refused += k == 0
            took = time.perf_counter() - t0
            best = min(best, took)
            if k == 0:
                first_runs.append(took)
        times.append(best)
    return planner, pre, times, first_runs, refused, zero_f


def row(label, segs, planner, pre, times, first_runs, refused, zero_f):
    s = planner.model.summary()
    times_ms = sorted(t * 1000 for t in times)
    p95 = times_ms[min(len(times_ms) - 1, int(0.95 * len(times_ms)))]
    return (f'{label:<14} {segs:>6} {s["cells"]:>9} {s["regions"]:>7} {s["v_regions"]:>8} '
            f'{pre:>8.2f} {statistics.median(times_ms):>8.1f} {p95:>7.1f} {max(times_ms):>7.1f}'
            f' {1000 * max(first_runs):>7.1f} {len(times) - refused:>3}/{len(times):<3}'
            f' {zero_f:>3}')


HEADER = (f'{"map":<14} {"segs":>6} {"cells":>9} {"regions":>7} {"v_regs":>8} '
          f'{"pre_s":>8} {"q_med_ms":>8} {"q_p95":>7} {"q_max":>7} {"q_max1":>7} '
          f'{"ok":>7} {"0F":>3}')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--pairs', type=int, default=20, help='queries per map')
    parser.add_argument('--repeat', type=int, default=5,
                        help='runs of each query; the best counts (the machine is shared)')
    parser.add_argument('--sizes', default='50,200,800,3200',
                        help='generated office sizes (wall segments) for the scaling table')
    parser.add_argument('--no-visibility', action='store_true',
                        help='type regions by every wall within D_max (regions.visibility '
                        'false): what visibility-aware typing costs and saves')
    args = parser.parse_args(argv)
    robot = load_robot(config_path('robot.yaml'))
    r, d = robot.radius, robot.d_max
    global SETTINGS
    if args.no_visibility:
        s = load_settings(config_path('route_planner.yaml'))
        SETTINGS = replace(s, typing=replace(s.typing, visibility=False))
    print(f'R = {r:.4f} m, D_max = {d:.3f} m, settings config/route_planner.yaml'
          f'{" with visibility off" if args.no_visibility else ""}; load average '
          f'{" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    print('\nSeed maps')
    print(HEADER)
    for path in sorted((ROOT / 'maps').glob('*.yaml')):
        m = load_map(path)
        segs = len(m.edges())
        print(row(m.name, segs, *measure(m, r, d, args.pairs, args.repeat)), flush=True)
    print('\nScaling: generated office floors (bumpers_ros.world.generate.office_floor, seed 0)')
    print(HEADER)
    for target in [int(v) for v in args.sizes.split(',') if v]:
        rooms = BENCHMARK_SIZES.get(target)
        if rooms is None:
            from bumpers_ros.world.generate import office_size_for_segments
            rooms = office_size_for_segments(target)
        doc = office_floor(*rooms, seed=0)
        m = parse_map(doc, f'office_floor{rooms}')
        label = f'office {rooms[0]}x{rooms[1]}'
        print(row(label, segment_count(doc), *measure(m, r, d, args.pairs, args.repeat)),
              flush=True)
    print(f'\nload average at the end {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
