"""``solve(problem)``: reduction check, propagation, search, improvement, itinerary."""

import dataclasses
import math
import time as _time
from typing import Callable, List, Optional

from bumpers_ros.schedule.itinerary import build_steps, Result
from bumpers_ros.schedule.loops import block_spans, build_blocks, Condenser, \
    contingency_steps, needed_records
from bumpers_ros.schedule.problem import Problem
from bumpers_ros.schedule.propagation import InconsistentConstraints, propagate
from bumpers_ros.schedule.rating import Weights
from bumpers_ros.schedule.sda import CycleError, SDA
from bumpers_ros.schedule.search import Searcher, SearchOptions, STRATEGIES

PROPAGATE_MAX_TASKS = 300
OPTIONS = ('improve', 'propagate', 'front', 'bushiness', 'backup', 'backup_factor', 'thin',
           'max_expansions', 'weights', 'strategy', 'optimize', 'optimize_expansions',
           'loops', 'time_limit', 'deadline_chain', 'ett_walk')


def solve(problem: Problem, trace: Optional[Callable[[str], None]] = None,
          progress: Optional[Callable[[dict], None]] = None, **options) -> Result:
    """Schedule a problem; options override the file's ``options`` (docs/scheduler.md).

    Options: improve (bool), propagate (bool), front, bushiness, backup, backup_factor,
    thin, max_expansions, weights (mapping of Table 6.2 factors), strategy (best, depth,
    score), optimize, optimize_expansions, loops, time_limit (s: then the best so far and
    ``stats.status = 'budget_exhausted'``), deadline_chain (bool: the deadline-chain
    critic and the on-the-way rating, docs/scheduler.md "The search"), ett_walk (None: auto;
    bool: the ETT as the finish of a greedy completion that keeps the deadline chain).
    ``progress`` gets a dict every 2 s of search.
    """
    cpu0 = _time.process_time()
    opts = {**problem.options, **options}
    unknown = set(opts) - set(OPTIONS)
    if unknown:
        raise TypeError(f'solve: unknown option(s) {", ".join(sorted(unknown))}')
    weights = Weights(**(opts.get('weights') or {}))
    search_opts = SearchOptions(
        front=opts.get('front'), bushiness=opts.get('bushiness'), backup=opts.get('backup'),
        backup_factor=opts.get('backup_factor', 8), thin=opts.get('thin', 2),
        max_expansions=opts.get('max_expansions'), weights=weights,
        strategy=opts.get('strategy'), optimize=opts.get('optimize'),
        optimize_expansions=opts.get('optimize_expansions'),
        time_limit=opts.get('time_limit'), progress=progress,
        deadline_chain=opts.get('deadline_chain', True), ett_walk=opts.get('ett_walk'))
    if search_opts.strategy not in STRATEGIES + (None,):
        raise TypeError(f'solve: strategy must be one of {", ".join(STRATEGIES)}, got '
                        f'{search_opts.strategy!r}')
    limit = search_opts.time_limit
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float))
                              or not limit > 0 or not math.isfinite(limit)):
        raise TypeError(f'solve: time_limit must be a positive number of seconds, got '
                        f'{limit!r}')
    tasks, pos = [dataclasses.replace(t) for t in problem.tasks], list(problem.pos)
    extra_stats = {}
    sda = SDA(tasks, pos, problem.conditionals, problem.loops)
    try:
        sda.reduce()
    except CycleError as exc:
        return _refused(problem, f'infeasible: {exc}', cpu0)
    if opts.get('propagate', True) and sda.has_relative and len(tasks) <= PROPAGATE_MAX_TASKS \
            and not problem.loops:
        skip = {n for conds in sda.conditionals for c in conds for n in c.make_evaporate}
        try:
            implied = propagate(tasks, pos, problem.start_time, skip)
        except InconsistentConstraints as exc:
            return _refused(problem, f'infeasible: {exc}', cpu0)
        if implied.pos or implied.windows:
            for name, (opens, deadline) in implied.windows.items():
                t = tasks[sda.index[name]]
                t.window = t.window.tightened(opens, deadline)
            pos = pos + implied.pos
            sda = SDA(tasks, pos, problem.conditionals, problem.loops)
        extra_stats['implied_constraints'] = [
            f'MAY-START {p.dependent} {p.delay:g} {p.prerequisite}' for p in implied.pos]
    searcher = Searcher(sda, problem.domain, problem.start_time, search_opts, trace)
    if sda.loops and opts.get('loops', True):
        searcher.condenser = Condenser(searcher, sda.loops, searcher._say)
    outcome = searcher.run()
    stats = {**outcome.stats, **extra_stats}
    if searcher.condenser is not None:
        stats.update(searcher.condenser.stats)
    if outcome.prefix is None:
        stats['cpu_time'] = round(_time.process_time() - cpu0, 6)
        return Result(problem.name, False, stats=stats, reason=outcome.reason)
    final = outcome.prefix
    if opts.get('improve', True) and problem.domain_name == 'places' and not sda.pos \
            and not any(sda.conditionals):
        final, saved = _improve(searcher, problem, final)
        stats['improved_by'] = round(saved, 6)
    records = final.steps()
    if sda.loops:
        spans = block_spans(records, sda, problem.domain, sda.loops)
        groups = build_steps(records, sda, problem.domain, problem.start_time,
                             only=needed_records(spans, len(records)))
        steps = [st for g in groups if g is not None for st in g]
    else:
        steps = build_steps(records, sda, problem.domain, problem.start_time)
    tasks_steps = [s for s in steps if s['kind'] == 'task']
    finish = {'lower': tasks_steps[-1]['lower'] if tasks_steps else problem.start_time,
              'upper': tasks_steps[-1]['upper'] if tasks_steps else problem.start_time}
    if sda.loops:
        contingency = contingency_steps(searcher, final, problem.start_time)
        steps = build_blocks(groups, records, sda, problem.domain, sda.loops, contingency,
                             spans)
        finish['lower'] = steps[-1]['lower'] if steps else finish['lower']
        stats['unrolled_steps'] = len(records)
        stats['output_steps'] = len(steps)
    extra = getattr(problem.domain, 'itinerary_extra', None)
    result_extra = extra() if extra is not None else {}
    distances = [s.get('distance') for s in steps if s['kind'] == 'transition'] \
        if not sda.loops else [r.transition.detail.get('distance') for r in records
                               if r.transition.upper > 0 or r.transition.plan]
    if distances and all(isinstance(d, (int, float)) for d in distances):
        stats['tour_length'] = round(sum(distances), 6)
    stats['cpu_time'] = round(_time.process_time() - cpu0, 6)
    return Result(problem.name, True, steps, finish, stats, extra=result_extra)


def _improve(searcher: Searcher, problem: Problem, final):
    """2-opt / Or-opt after the search (improve.py), re-simulated into a new prefix."""
    try:
        from bumpers_ros.schedule.improve import improve_sequence
    except ImportError:
        return final, 0.0
    records = final.steps()
    tasks = searcher.tasks
    domain = problem.domain
    order = [tasks[r.task].name for r in records]
    start_key = '\0start'
    place = {t.name: t.state.place for t in tasks}
    place[start_key] = domain.initial_world.get('place')

    def travel(a, b):
        return domain.table.distance(place[a], place[b]) / domain.speed
    duration = {t.name: t.duration.lower for t in tasks}
    windows = {t.name: [(lo, hi) for lo, hi in t.window.windows] for t in tasks}
    better = improve_sequence(order, start_key, problem.start_time, travel, duration,
                              windows, must_finish=True)
    if better == order:
        return final, 0.0
    reasons = {r.task: list(r.reasons) for r in records}
    index = searcher.sda.index
    moved = {name for k, name in enumerate(better) if order[k] != name}
    for name in moved:
        reasons[index[name]] = reasons.get(index[name], []) + ['improved']
    redo = searcher.follow([index[n] for n in better], reasons)
    if redo is None:
        return final, 0.0

    def length(prefix):
        return sum(r.transition.detail.get('distance', 0.0) for r in prefix.steps())
    saved = length(final) - length(redo)
    if saved <= 1e-9:
        return final, 0.0
    return redo, saved


def _refused(problem: Problem, reason: str, cpu0: float) -> Result:
    return Result(problem.name, False, reason=reason,
                  stats={'prefixes_expanded': 0, 'backtracks': 0, 'critics_fired': {},
                         'status': 'infeasible',
                         'cpu_time': round(_time.process_time() - cpu0, 6)})


def simulate(problem: Problem, order: List[str]) -> Result:
    """Return the itinerary of a given task order (no search): for checking reference schedules."""
    sda = problem.sda()
    searcher = Searcher(sda, problem.domain, problem.start_time, SearchOptions())
    prefix = searcher.follow([sda.index[n] for n in order])
    if prefix is None:
        return Result(problem.name, False, reason='the order breaks a constraint')
    steps = build_steps(prefix.steps(), sda, problem.domain, problem.start_time)
    last = [s for s in steps if s['kind'] == 'task'][-1]
    return Result(problem.name, True, steps, {'lower': last['lower'], 'upper': last['upper']})


_ = math
