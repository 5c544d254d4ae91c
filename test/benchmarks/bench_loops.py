"""Benchmark: loops (seed chapter 5) -- condensation against unrolling.

Usage (from the repository root; `make bench BENCH=loops ARGS='...'`):

    .venv/bin/python test/benchmarks/bench_loops.py --widgets 10,100,1000,10000 \
        --unrolled 10,100,1000 --hallways 10,20,50,100,200,500

Painting n widgets with n/2 cans (the factory of Figure 5.1, config/problems/
painting_six.yaml scaled): prefixes expanded, CPU time and output size (top-level steps) with
loops condensed; the same with `loops: false` (RPO unrolling only, every step searched) and
with the loop written out as n one-shot tasks chained by PRECEDES. The hallway of
second_left_hallway.yaml with the second opening moved to L m: program size and CPU time.
Results also go to bench-results/loops.json.
"""

import argparse
import copy
import json
import os
from pathlib import Path
import platform
import sys
import time

import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bumpers_ros.schedule import parse_problem, solve  # noqa: E402


def _load(name: str) -> dict:
    return yaml.safe_load((ROOT / 'config' / 'problems' / f'{name}.yaml').read_text())


def painting(n: int) -> dict:
    """Paint n widgets (n even) with n/2 cans, as two loops."""
    doc = _load('painting_six')
    doc['name'] = f'painting-{n}'
    doc['counters'] = {'painter': [0, n + 2]}
    doc['loops'][0]['repeat'] = {'times': n // 2}
    doc['loops'][1]['repeat'] = {'times': n}
    return doc


def painting_written_out(n: int) -> dict:
    """Write the same plan out with every iteration a task of its own (no loops)."""
    doc = _load('painting_six')
    base = {t['name']: t for t in doc['tasks']}
    tasks, chain = [], []
    for k in range(n):
        names = []
        if k < n // 2:
            names += ['get-paint', 'fill-painter']
        names += ['get-widget', 'paint-widget', 'put-away-widget']
        for name in names:
            t = dict(base[name], name=f'{name}-{k}')
            tasks.append(t)
            chain.append(t['name'])
    doc.update(name=f'painting-{n}-written-out', tasks=tasks,
               counters={'painter': [0, n + 2]},
               constraints=[{'precedes': chain}])
    del doc['loops']
    return doc


def hallway(length: float) -> dict:
    """Return the second-left hallway with the second opening's centre at ``length`` m."""
    doc = _load('second_left_hallway')
    shift = length - 21.75
    look = doc['tasks'][1]['repeat']
    look['until']['window'] = [round(19.3 + shift, 3), round(24.2 + shift, 3)]
    if shift > 0:
        look['from'] = round(4.05 + shift, 3)
    doc['name'] = f'hallway-{length:g}'
    return doc


def run(doc: dict, **options) -> dict:
    """Solve once; return the figures."""
    problem = parse_problem(copy.deepcopy(doc), doc['name'])
    began = time.process_time()
    result = solve(problem, **options)
    cpu = time.process_time() - began
    stats = result.stats
    return {'problem': doc['name'], 'feasible': result.feasible,
            'prefixes_expanded': stats.get('prefixes_expanded'), 'cpu_s': round(cpu, 4),
            'steps_out': len(result.steps), 'steps_unrolled': stats.get('unrolled_steps'),
            'blocks': stats.get('blocks', 0), 'finish': result.finish.get('upper')}


def _ints(text: str):
    return [int(x) for x in text.split(',') if x]


def main(argv=None) -> int:
    """Run the tables and print them."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--widgets', default='10,100,1000,10000')
    ap.add_argument('--unrolled', default='10,100,1000',
                    help='sizes for the loops: false comparison (every step searched)')
    ap.add_argument('--written-out', default='10,100',
                    help='sizes for the written-out comparison (n one-shot tasks in a '
                         'PRECEDES chain; the SDA recurses along the chain, keep n small)')
    ap.add_argument('--hallways', default='10,20,50,100,200,500')
    ap.add_argument('--out', default=str(ROOT / 'bench-results' / 'loops.json'))
    args = ap.parse_args(argv)
    rows = {'machine': {'nproc': os.cpu_count(), 'python': platform.python_version()},
            'painting': [], 'hallway': []}
    print('Painting n widgets with n/2 cans')
    print(f'{"n":>6} {"mode":>12} {"expanded":>9} {"cpu s":>8} {"out":>4} {"unrolled":>8} '
          f'{"blocks":>6} {"finish":>10}')
    unrolled, written = set(_ints(args.unrolled)), set(_ints(args.written_out))
    for n in _ints(args.widgets):
        modes = [('loops', painting(n), {})]
        if n in unrolled:
            modes.append(('no-loops', painting(n), {'loops': False}))
        if n in written:
            modes.append(('written-out', painting_written_out(n), {}))
        for mode, doc, options in modes:
            r = run(doc, **options)
            r.update(n=n, mode=mode)
            rows['painting'].append(r)
            print(f'{n:>6} {mode:>12} {r["prefixes_expanded"]!s:>9} {r["cpu_s"]:>8.3f} '
                  f'{r["steps_out"]:>4} {r["steps_unrolled"]!s:>8} {r["blocks"]:>6} '
                  f'{r["finish"]!s:>10}')
    print()
    print('Second-left hallway, second opening at L m')
    print(f'{"L m":>6} {"expanded":>9} {"cpu s":>8} {"out":>4} {"unrolled":>8} {"blocks":>6} '
          f'{"finish s":>10}')
    for length in _ints(args.hallways):
        r = run(hallway(float(length)))
        r.update(length=length)
        rows['hallway'].append(r)
        print(f'{length:>6} {r["prefixes_expanded"]!s:>9} {r["cpu_s"]:>8.3f} '
              f'{r["steps_out"]:>4} {r["steps_unrolled"]!s:>8} {r["blocks"]:>6} '
              f'{r["finish"]!s:>10}')
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
