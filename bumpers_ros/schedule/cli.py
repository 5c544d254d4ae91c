"""``schedule <problem.yaml>``: solve a problem file offline and print its itinerary.

Prints a table like Table 6.3 (``--json``: the JSON document; ``--trace``: the search as
Appendix A prints it: ready tasks with their four numbers and reasons, SDA status,
weights). Exit status: 0 solved, 1 infeasible (the reason is printed), 2 malformed file
(``file: entry: reason``), 3 internal error (one line; never 1, which means infeasible).
"""

import argparse
import json
import math
import sys
from typing import List, Optional

from bumpers_ros.schedule.problem import load_problem, ProblemError, STRATEGIES
from bumpers_ros.schedule.solver import solve


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of the ``schedule`` console script: a crash exits 3, never 1."""
    try:
        return _main(argv)
    except (KeyboardInterrupt, BrokenPipeError):
        return 130
    except Exception as exc:                # a bug: one line, exit 3 (1 means infeasible)
        print(f'schedule: internal error: {type(exc).__name__}: {str(exc)[:300]}',
              file=sys.stderr)
        return 3


def _main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(
        prog='schedule', description='Solve a scheduling problem file (docs/scheduler.md).')
    parser.add_argument('problem', help='problem file (YAML or JSON), or a name in '
                                        'config/problems/')
    parser.add_argument('--json', action='store_true', help='print the JSON document')
    parser.add_argument('--trace', action='store_true',
                        help='print the search as Appendix A does (stderr with --json)')
    parser.add_argument('--no-improve', action='store_true',
                        help='skip the 2-opt / Or-opt phase of workstation problems')
    parser.add_argument('--no-propagate', action='store_true',
                        help='skip temporal constraint propagation (section 7.2.1)')
    parser.add_argument('--strategy', choices=STRATEGIES,
                        help="front order: 'best' (default, best-first on the ETT, 4.2.1), "
                             "'depth' (deepest first) or 'score' (Figure 6.1 score)")
    parser.add_argument('--time-limit', type=float, metavar='S',
                        help='stop the search after S seconds with the best schedule so far '
                             '(stats.status budget_exhausted)')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress lines on stderr (printed every 2 s of search)')
    parser.add_argument('--no-optimize', action='store_true',
                        help='stop at the first complete schedule')
    parser.add_argument('--no-loops', action='store_true',
                        help='unroll loops without extraction and condensation (chapter 5)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        problem = load_problem(args.problem)
    except ProblemError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    options = {}
    if args.no_improve:
        options['improve'] = False
    if args.no_propagate:
        options['propagate'] = False
    if args.strategy:
        options['strategy'] = args.strategy
    if args.no_optimize:
        options['optimize'] = False
    if args.no_loops:
        options['loops'] = False
    if args.time_limit is not None:
        if not (args.time_limit > 0 and math.isfinite(args.time_limit)):
            print(f'error: --time-limit: must be a positive number of seconds, got '
                  f'{args.time_limit:g}', file=sys.stderr)
            return 2
        options['time_limit'] = args.time_limit
    out = sys.stderr if args.json else sys.stdout
    trace = (lambda line: print(line, file=out)) if args.trace else None
    progress = None if args.quiet else _progress
    result = solve(problem, trace=trace, progress=progress, **options)
    if result.stats.get('status') == 'budget_exhausted':
        print(f'{problem.name}: budget exhausted after {result.stats.get("prefixes_expanded")} '
              f'prefixes; ' + ('best schedule so far' if result.feasible else 'no schedule'),
              file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(result.table())
    if not result.feasible:
        if args.json:
            print(f'{problem.name}: {result.reason}', file=sys.stderr)
        return 1
    return 0


def _progress(report: dict) -> None:
    """One progress line on stderr: elapsed time, prefixes, depth reached, best finish."""
    best = report.get('best_finish')
    print(f'schedule: {report["elapsed"]:.0f} s, {report["prefixes_expanded"]} prefixes, '
          f'deepest {report["deepest"]}/{report["tasks"]} tasks, best finish '
          f'{"-" if best is None else format(best, "g")}', file=sys.stderr, flush=True)


if __name__ == '__main__':
    sys.exit(main())
