#!/usr/bin/env python3
"""Print map figures: segment counts and the cost of generating, loading and checking maps.

    .venv/bin/python test/benchmarks/bench_maps.py [--repeat 3]

For each shipped map and each generated benchmark size (BENCHMARK_SIZES): wall segments,
places, and the best-of-N wall-clock time to generate the document, to validate it with the
loader (parse_map) and to run the clearance/connectivity check (placement_problems).
"""

import argparse
from pathlib import Path
import sys
import time

import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bumpers_ros.paths import config_path  # noqa: E402
from bumpers_ros.world import load_robot, parse_map  # noqa: E402
from bumpers_ros.world.generate import (BENCHMARK_SIZES, office_floor,  # noqa: E402
                                        placement_problems, segment_count)


def best(fn, repeat):
    """Return (result, best wall-clock seconds) of ``repeat`` calls."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, min(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args(argv)
    radius = load_robot(config_path('robot.yaml')).radius
    rows = []
    for path in sorted((ROOT / 'maps').glob('*.yaml')):
        doc = yaml.safe_load(path.read_text())
        m, t_parse = best(lambda: parse_map(doc, str(path)), args.repeat)
        problems, t_check = best(lambda: placement_problems(m, radius), args.repeat)
        rows.append((path.stem, '-', segment_count(doc), len(m.places), None, t_parse, t_check,
                     len(problems)))
    for target, (rx, ry) in sorted(BENCHMARK_SIZES.items()):
        doc, t_gen = best(lambda: office_floor(rx, ry, seed=0), args.repeat)
        m, t_parse = best(lambda: parse_map(doc, 'generated'), args.repeat)
        problems, t_check = best(lambda: placement_problems(m, radius), args.repeat)
        rows.append((f'office_floor({rx}, {ry})', target, segment_count(doc), len(m.places),
                     t_gen, t_parse, t_check, len(problems)))
    print(f'{"map":24} {"target":>6} {"segments":>8} {"places":>6} {"generate":>9} '
          f'{"parse":>9} {"check":>9} {"problems":>8}')
    for name, target, segs, places, t_gen, t_parse, t_check, n_bad in rows:
        gen = '-' if t_gen is None else f'{t_gen * 1e3:.1f} ms'
        print(f'{name:24} {target:>6} {segs:>8} {places:>6} {gen:>9} {t_parse * 1e3:>6.1f} ms '
              f'{t_check * 1e3:>6.1f} ms {n_bad:>8}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
