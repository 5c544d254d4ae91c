"""Benchmark: section 6.2's random workstation problems, our scheduler against PyVRP and OR-Tools.

Usage (from the repository root, after `make build`; `make bench BENCH=schedule ARGS='...'`):

    .venv/bin/python test/benchmarks/bench_schedule.py \
        --n 10,20,50,100,200,1000 --instances 50 --peers pyvrp,ortools --time-limit 1.0

Per N it prints: share solved (a feasible tour, re-checked here in real arithmetic), prefixes
expanded / N (mean; the seed: N..5N, mean 2.75N), median prefixes / N, tour length / random
path (the seed: ~0.70 at N = 10, 0.30-0.40 at N = 100), median CPU time; the peers' share
feasible, tour / random path and CPU time; and our tour over PyVRP's. Results also go to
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

from bumpers_ros.schedule.generate import (random_workstations, SLOP_RULES,  # noqa: E402
                                           strip_meta, tour_lateness, tour_length)

DEFAULT_N = (10, 20, 50, 100, 200, 1000)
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


def summarize(n: int, records: list, peers: list) -> dict:
    """Per-N figures of ours and of each peer."""
    out = {'n': n, 'instances': len(records)}
    for who in ['ours'] + peers:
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
        if who == 'ours':
            prefixes = [r['prefixes_expanded'] / n for r in rows
                        if isinstance(r.get('prefixes_expanded'), (int, float))]
            entry.update({
                'prefixes_over_n_mean': _mean(prefixes),
                'prefixes_over_n_median': _median(prefixes),
                'prefixes_over_n_max': max(prefixes) if prefixes else None,
                'claimed_but_late': sum(r['claimed_feasible'] and not r['feasible']
                                        for r in rows),
            })
        out[who] = entry
    for peer in peers:
        ratios = [rec['ours']['length'] / rec[peer]['length'] for rec in records
                  if 'ours' in rec and peer in rec and rec['ours']['feasible']
                  and rec[peer]['feasible']]
        out[f'ours_over_{peer}_mean'] = _mean(ratios)
        out[f'ours_over_{peer}_median'] = _median(ratios)
        out[f'ours_over_{peer}_max'] = max(ratios) if ratios else None
    return out


def _mean(values):
    return statistics.fmean(values) if values else None


def _median(values):
    return statistics.median(values) if values else None


def _fmt(value, spec='.3f'):
    return '-' if value is None else format(value, spec)


def print_table(summary: dict, peers: list) -> None:
    """One table per N, in the benchmark's plain-text format."""
    n = summary['n']
    print(f'\nN = {n}  ({summary["instances"]} instances)')
    print(f'  {"solver":<8} {"solved":>7} {"pfx/N":>7} {"med":>6} {"max":>6} '
          f'{"tour/rnd":>9} {"med":>6} {"cpu med s":>10} {"cpu max s":>10}')
    for who in ['ours'] + peers:
        e = summary.get(who)
        if e is None:
            continue
        print(f'  {who:<8} {_fmt(100 * e["share_solved"], ".1f"):>6}% '
              f'{_fmt(e.get("prefixes_over_n_mean"), ".2f"):>7} '
              f'{_fmt(e.get("prefixes_over_n_median"), ".2f"):>6} '
              f'{_fmt(e.get("prefixes_over_n_max"), ".2f"):>6} '
              f'{_fmt(e["tour_over_random_mean"]):>9} {_fmt(e["tour_over_random_median"]):>6} '
              f'{_fmt(e["cpu_median"]):>10} {_fmt(e["cpu_max"]):>10}')
    for peer in peers:
        if summary.get(f'ours_over_{peer}_mean') is not None:
            print(f'  ours / {peer}: mean {_fmt(summary[f"ours_over_{peer}_mean"])}, '
                  f'median {_fmt(summary[f"ours_over_{peer}_median"])}, '
                  f'worst {_fmt(summary[f"ours_over_{peer}_max"])}')
    if summary.get('ours', {}).get('claimed_but_late'):
        print(f'  !! ours claimed feasible but missed a deadline on '
              f'{summary["ours"]["claimed_but_late"]} instance(s)')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--n', default=','.join(map(str, DEFAULT_N)),
                        help='comma-separated problem sizes (default %(default)s)')
    parser.add_argument('--instances', type=int, default=50, help='instances per N')
    parser.add_argument('--first-seed', type=int, default=0, help='seed of the first instance')
    parser.add_argument('--peers', default='pyvrp,ortools',
                        help="comma-separated peers from pyvrp, ortools; 'none' for none")
    parser.add_argument('--no-ours', action='store_true', help='run only the peers')
    parser.add_argument('--peers-from', metavar='JSON',
                        help="reuse the peers' records of an earlier run of the same instances, "
                             'time limit and slop rule instead of running them again')
    parser.add_argument('--no-improve', action='store_true',
                        help='solve(problem, improve=False): the search alone')
    parser.add_argument('--time-limit', type=float, default=1.0,
                        help='seconds per instance for each peer (default %(default)s)')
    parser.add_argument('--slop-rule', default='pool', choices=SLOP_RULES,
                        help="reading of the seed's slop rule (docs/scheduler_bench.md)")
    parser.add_argument('--json', default=str(ROOT / 'bench-results' / 'schedule.json'),
                        help='where to write the results (default %(default)s)')
    args = parser.parse_args(argv)
    sizes = [int(v) for v in args.n.split(',') if v.strip()]
    peers = [] if args.peers.strip() in ('', 'none') else args.peers.split(',')
    unknown = [p for p in peers if p not in ('pyvrp', 'ortools')]
    if unknown or args.instances < 1 or not sizes or min(sizes) < 1:
        parser.error(f'bad arguments: peers {unknown}, instances {args.instances}, n {sizes}')
    options = {'improve': False} if args.no_improve else {}
    reused = _load_peers(args, peers) if args.peers_from else {}
    info = machine()
    print('bench_schedule: section 6.2 random workstations')
    print(f'machine: {info["nproc"]} x {info["cpu"]}, python {info["python"]}, '
          f'{info["platform"]}')
    print(f'instances: {args.instances} per N, seeds {args.first_seed}..'
          f'{args.first_seed + args.instances - 1}, slop rule {args.slop_rule}; peers '
          f'{", ".join(peers) or "none"} with a {args.time_limit:g} s limit each; ours '
          f'{"off" if args.no_ours else ("search only" if args.no_improve else "default")}')
    print('columns: solved share | prefixes expanded / N: mean, median, max | tour / random '
          'path: mean, median | CPU s: median, max')
    out = {'benchmark': 'schedule', 'machine': info, 'args': vars(args), 'sizes': []}
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    began = time.time()
    for n in sizes:
        records = []
        for k in range(args.instances):
            seed = args.first_seed + k
            doc = random_workstations(n, seed, slop_rule=args.slop_rule)
            record = {'seed': seed, 'random_path_length': doc['meta']['random_path_length']}
            if not args.no_ours:
                record['ours'] = run_ours(doc, options)
            for peer in peers:
                old = reused.get((n, seed), {}).get(peer)
                record[peer] = old if old is not None else run_peer(peer, doc,
                                                                    args.time_limit, seed)
            records.append(record)
        summary = summarize(n, records, peers)
        print_table(summary, peers)
        sys.stdout.flush()
        out['sizes'].append({'summary': summary, 'records': records})
        out['wall_time'] = time.time() - began
        path.write_text(json.dumps(out, indent=1))
    print(f'\nwall time {time.time() - began:.0f} s; results in {path}')
    return 0


def _load_peers(args, peers) -> dict:
    """Peer records by (n, seed) from an earlier run with the same settings."""
    old = json.loads(Path(args.peers_from).read_text())
    for key in ('time_limit', 'slop_rule'):
        if old['args'][key] != getattr(args, key):
            sys.exit(f'{args.peers_from}: args.{key} is {old["args"][key]!r}, '
                     f'this run has {getattr(args, key)!r}')
    print(f'peers: records reused from {args.peers_from} (run of the same instances)')
    return {(size['summary']['n'], rec['seed']): {p: rec[p] for p in peers if p in rec}
            for size in old['sizes'] for rec in size['records']}


if __name__ == '__main__':
    sys.exit(main())
