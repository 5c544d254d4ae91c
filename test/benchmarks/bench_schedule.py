"""Benchmark: section 6.2's random workstations: the seed's search, its add-ons, the peers.

Usage (from the repository root, after `make build`; `make bench BENCH=schedule ARGS='...'`):

    .venv/bin/python test/benchmarks/bench_schedule.py \
        --n 10,50,100,200,1000 --instances 10 --families pool,remaining,slop10

Per family and N it prints, for each solver: share solved (a feasible tour, re-checked here in
real arithmetic), prefixes expanded / N (ours; the seed: N..5N, mean 2.75N), tour length /
random path (the seed: ~0.70 at N = 10, 0.30-0.40 at N = 100), tour over PyVRP's on the same
instance, and CPU time. Solvers (``--solvers``):

* ``search``: the seed's search alone, best-first with the seed's stopping rule (the first
  complete schedule): ``solve(optimize=False, improve=False)``;
* ``bnb``: the search then branch and bound (``optimize=True``; ``--bnb-limit`` seconds);
* ``improve``: the search then the 2-opt / Or-opt phase (the package default for these);
* ``nowalk``: the search alone with the ETT's sampled step instead of the walk
  (``ett_walk=False``: the default before issue 12's walk);
* ``depth``: the greedy depth-first front order (``strategy='depth'``), search alone;
* ``nn``: nearest neighbour (the nearest station that keeps every other one reachable in
  time) then the same improvement phase: the plain baseline; ``nn0``: without improvement;
* ``pyvrp``, ``ortools``: the peers (``--peer-time``: seconds each, or ``same`` for the CPU
  our ``improve`` run took on that instance, at least 0.1 s).

Families: ``pool`` (the seed's reading), ``remaining`` (2 % of the travel still ahead: binding
deadlines) and ``slop10`` (the ``remaining`` rule with 10 % slop). Results also go to
bench-results/schedule.json.
"""

import argparse
import json
import os
from pathlib import Path
import platform
import statistics
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bumpers_ros.schedule.generate import (random_workstations, strip_meta,  # noqa: E402
                                           tour_lateness, tour_length)

DEFAULT_N = (10, 50, 100, 200, 1000)
FAMILIES = {'pool': ('pool', 0.02), 'remaining': ('remaining', 0.02),
            'slop10': ('remaining', 0.10)}
OURS = {'search': {'optimize': False, 'improve': False},
        'bnb': {'optimize': True, 'improve': False},
        'improve': {'optimize': False, 'improve': True},
        'depth': {'optimize': False, 'improve': False, 'strategy': 'depth'},
        'nowalk': {'optimize': False, 'improve': False, 'ett_walk': False}}
SOLVERS = tuple(OURS) + ('nn', 'nn0', 'pyvrp', 'ortools')
TOLERANCE = 1e-6        # plus the peers' rounding allowance: lateness that counts as in time


def machine() -> dict:
    """Describe the machine the figures come from."""
    model = 'unknown'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return {'nproc': os.cpu_count(), 'cpu': model, 'python': platform.python_version(),
            'platform': platform.platform()}


def run_ours(doc: dict, options: dict) -> dict:
    """Solve with our scheduler; check its tour here; return one record."""
    from bumpers_ros.schedule import parse_problem, solve

    try:
        problem = parse_problem(doc, doc['name'])
    except Exception:                   # a parser that refuses the generator's `meta` key
        problem = parse_problem(strip_meta(doc), doc['name'])
    began = time.process_time()
    result = solve(problem, **options)
    cpu = time.process_time() - began
    report = result.to_json()
    stats = report.get('stats', {})
    order = [step['task'] for step in report.get('steps', []) if step.get('kind') == 'task']
    record = {'claimed_feasible': bool(report.get('feasible')), 'cpu_time': cpu,
              'prefixes_expanded': stats.get('prefixes_expanded'),
              'backtracks': stats.get('backtracks'), 'improved_by': stats.get('improved_by'),
              'solver_cpu_time': stats.get('cpu_time')}
    record.update(_check(doc, order if report.get('feasible') else None))
    legs = [step.get('distance') for step in report.get('steps', [])
            if step.get('kind') == 'transition']
    if record['feasible'] and all(isinstance(d, (int, float)) for d in legs):
        record['reported_length'] = float(sum(legs))
    return record


def run_nn(doc: dict, improve: bool = True) -> dict:
    """Nearest neighbour that keeps every other station reachable in time, then improve.py."""
    import math

    from bumpers_ros.schedule.improve import improve_sequence

    began = time.process_time()
    xy = doc['coordinates']
    due = {t['name']: t['deadline'] for t in doc['tasks']}
    here, now, left, order = 'start', 0.0, set(due), []
    while left:
        pick = None
        for c in sorted(left, key=lambda c: (math.dist(xy[here], xy[c]), c)):
            t = now + math.dist(xy[here], xy[c])
            if t <= due[c] + 1e-9 and all(t + math.dist(xy[c], xy[o]) <= due[o] + 1e-9
                                          for o in left if o != c):
                pick = (c, t)
                break
        if pick is None:
            order = None
            break
        here, now = pick
        left.remove(here)
        order.append(here)
    if order is not None and improve:
        def travel(a, b):
            return math.dist(xy[a], xy[b])
        order = improve_sequence(order, 'start', 0.0, travel, {n: 0.0 for n in due},
                                 {n: [(-math.inf, d)] for n, d in due.items()},
                                 must_finish=True)
    record = {'cpu_time': time.process_time() - began}
    record.update(_check(doc, order))
    return record


def run_peer(name: str, doc: dict, time_limit: float, seed: int) -> dict:
    """Solve with one peer under its time limit; check its tour here; return one record."""
    from _peers import PEERS

    answer = PEERS[name](doc, time_limit, seed=seed)
    record = {'cpu_time': answer.cpu_time}
    record.update(_check(doc, answer.order))
    return record


def _check(doc: dict, order) -> dict:
    """Feasibility and length of a visiting order, computed here from the coordinates."""
    places = {task['place'] for task in doc['tasks']}
    if order is None or sorted(order) != sorted(places):
        return {'feasible': False, 'length': None, 'lateness': None}
    from _peers import allowance

    late = tour_lateness(doc, order)
    return {'feasible': late <= TOLERANCE + allowance(len(places)),
            'length': tour_length(doc, order), 'lateness': late}


def summarize(n: int, records: list, solvers: list) -> dict:
    """Per-N figures of each solver, and its tour over PyVRP's on the same instances."""
    out = {'n': n, 'instances': len(records)}
    for who in solvers:
        rows = [r[who] for r in records if who in r]
        if not rows:
            continue
        good = [(rec[who], rec['random_path_length']) for rec in records
                if who in rec and rec[who]['feasible']]
        entry = {
            'share_solved': sum(r['feasible'] for r in rows) / len(rows),
            'tour_over_random_mean': _mean([row['length'] / path for row, path in good]),
            'tour_over_random_median': _median([row['length'] / path for row, path in good]),
            'cpu_median': _median([r['cpu_time'] for r in rows]),
            'cpu_max': max(r['cpu_time'] for r in rows),
        }
        prefixes = [r['prefixes_expanded'] / n for r in rows
                    if isinstance(r.get('prefixes_expanded'), (int, float))]
        if prefixes:
            entry.update({
                'prefixes_over_n_mean': _mean(prefixes),
                'prefixes_over_n_median': _median(prefixes),
                'prefixes_over_n_max': max(prefixes),
                'claimed_but_late': sum(r['claimed_feasible'] and not r['feasible']
                                        for r in rows),
            })
        ratios = [rec[who]['length'] / rec['pyvrp']['length'] for rec in records
                  if who in rec and 'pyvrp' in rec and rec[who]['feasible']
                  and rec['pyvrp']['feasible']]
        entry['over_pyvrp_mean'] = _mean(ratios)
        entry['over_pyvrp_max'] = max(ratios) if ratios else None
        out[who] = entry
    return out


def _mean(values):
    return statistics.fmean(values) if values else None


def _median(values):
    return statistics.median(values) if values else None


def _fmt(value, spec='.3f'):
    return '-' if value is None else format(value, spec)


def print_table(summary: dict, solvers: list) -> None:
    """One table per family and N, in the benchmark's plain-text format."""
    n = summary['n']
    print(f'\nN = {n}  ({summary["instances"]} instances)')
    print(f'  {"solver":<8} {"solved":>7} {"pfx/N":>6} {"max":>6} {"tour/rnd":>9} {"med":>6} '
          f'{"/pyvrp":>7} {"worst":>6} {"cpu med":>8} {"cpu max":>8}')
    for who in solvers:
        e = summary.get(who)
        if e is None:
            continue
        print(f'  {who:<8} {_fmt(100 * e["share_solved"], ".1f"):>6}% '
              f'{_fmt(e.get("prefixes_over_n_mean"), ".2f"):>6} '
              f'{_fmt(e.get("prefixes_over_n_max"), ".2f"):>6} '
              f'{_fmt(e["tour_over_random_mean"]):>9} {_fmt(e["tour_over_random_median"]):>6} '
              f'{_fmt(e["over_pyvrp_mean"]):>7} {_fmt(e["over_pyvrp_max"]):>6} '
              f'{_fmt(e["cpu_median"]):>8} {_fmt(e["cpu_max"]):>8}')
        if e.get('claimed_but_late'):
            print(f'  !! {who} claimed feasible but missed a deadline on '
                  f'{e["claimed_but_late"]} instance(s)')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--n', default=','.join(map(str, DEFAULT_N)),
                        help='comma-separated problem sizes (default %(default)s)')
    parser.add_argument('--instances', type=int, default=10, help='instances per N')
    parser.add_argument('--first-seed', type=int, default=0, help='seed of the first instance')
    parser.add_argument('--families', default=','.join(FAMILIES),
                        help=f'comma-separated families from {", ".join(FAMILIES)}')
    parser.add_argument('--solvers', default=','.join(SOLVERS),
                        help=f'comma-separated solvers from {", ".join(SOLVERS)}')
    parser.add_argument('--peer-time', default='1.0',
                        help="seconds each peer gets per instance, or 'same': the CPU our "
                             "'improve' run took (at least 0.1 s)")
    parser.add_argument('--bnb-limit', type=float, default=10.0,
                        help='time limit (s) of the branch-and-bound run (default %(default)s)')
    parser.add_argument('--json', default=str(ROOT / 'bench-results' / 'schedule.json'),
                        help='where to write the results (default %(default)s)')
    args = parser.parse_args(argv)
    sizes = [int(v) for v in args.n.split(',') if v.strip()]
    families = [f for f in args.families.split(',') if f]
    solvers = [v for v in args.solvers.split(',') if v]
    bad = [f for f in families if f not in FAMILIES] + [v for v in solvers if v not in SOLVERS]
    same = args.peer_time == 'same'
    try:
        peer_time = None if same else float(args.peer_time)
    except ValueError:
        parser.error(f'--peer-time: a number of seconds or same, got {args.peer_time!r}')
    if bad or args.instances < 1 or not sizes or min(sizes) < 1 or \
            (same and 'improve' not in solvers):
        parser.error(f'bad arguments: unknown {bad}, instances {args.instances}, n {sizes} '
                     "(--peer-time same needs the 'improve' solver)")
    info = machine()
    print('bench_schedule: section 6.2 random workstations')
    print(f'machine: {info["nproc"]} x {info["cpu"]}, python {info["python"]}, '
          f'{info["platform"]}')
    print(f'instances: {args.instances} per N, seeds {args.first_seed}..'
          f'{args.first_seed + args.instances - 1}; families {", ".join(families)}; solvers '
          f'{", ".join(solvers)}; peers {args.peer_time} s; bnb limit {args.bnb_limit:g} s')
    print('columns: solved share | prefixes expanded / N: mean, max | tour / random path: '
          "mean, median | tour / PyVRP's: mean, worst | CPU s: median, max")
    out = {'benchmark': 'schedule', 'machine': info, 'args': vars(args), 'families': {}}
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    began = time.time()
    for family in families:
        rule, slop = FAMILIES[family]
        print(f'\n=== family {family} (slop rule {rule}, slop {slop:g})')
        out['families'][family] = []
        for n in sizes:
            records = []
            for k in range(args.instances):
                seed = args.first_seed + k
                doc = random_workstations(n, seed, slop_rule=rule, slop=slop)
                record = {'seed': seed,
                          'random_path_length': doc['meta']['random_path_length']}
                for who in solvers:
                    if who in OURS:
                        options = dict(OURS[who])
                        if who == 'bnb':
                            options['time_limit'] = args.bnb_limit
                        record[who] = run_ours(doc, options)
                    elif who in ('nn', 'nn0'):
                        record[who] = run_nn(doc, improve=who == 'nn')
                for who in ('pyvrp', 'ortools'):
                    if who in solvers:
                        limit = max(0.1, record['improve']['cpu_time']) if same else peer_time
                        record[who] = run_peer(who, doc, limit, seed)
                records.append(record)
            summary = summarize(n, records, solvers)
            print_table(summary, solvers)
            sys.stdout.flush()
            out['families'][family].append({'summary': summary, 'records': records})
            out['wall_time'] = time.time() - began
            path.write_text(json.dumps(out, indent=1))
    print(f'\nwall time {time.time() - began:.0f} s; results in {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
