"""The itinerary: every step with lower, safe and upper times and its reasons (section 4.6).

Times are when a step is done, as in Table 6.3. *Lower* uses the shortest transitions and
durations; *upper* adds the longest transitions and durations to the previous step's upper
time, keeping the planned waits (the seed's pessimistic view); *safe* is the latest time a
step can be done and every later deadline still be met: deadlines propagated backwards along
the lower-bound transitions and durations, and relative deadlines counted from the lower
times of their prerequisites. A step whose safe time comes before its upper time is where
the schedule may fail (the asterisks of Table 6.3).
"""

import bisect
from dataclasses import dataclass, field
import math
from typing import Any, Dict, List, Optional

INF = math.inf
# Why a step was chosen (Appendix A's vocabulary, then ours); docs/scheduler.md explains each.
REASONS = {
    'lowest-rtt': 'the smallest resource tour time over the ready tasks (4.7.2)',
    'best-dd': 'among the least slack: deadline minus its earliest end (4.2.2)',
    'closest-dl': 'among the nearest deadlines (4.2.2)',
    'min-state-change': 'among the smallest state-transition delays (4.2.2)',
    'only-choice': 'the only ready task',
    'dependents': 'other tasks wait on it (task weight, 4.2.2)',
    'first': 'kept when no thinning criterion applies',
    'on-the-way': 'among the least time added before the approaching deadline (4.2.2)',
    'walk': "the next task of the parent's ETT walk, its best completion (4.7.1)",
    'improved': 'moved by the improvement phase after the search (improve.py)',
}


def _num(x: float) -> Optional[float]:
    return round(float(x), 6) if math.isfinite(x) else None


def build_steps(records, sda, domain, t0: float, only=None) -> List[Dict[str, Any]]:
    """Turn the search's step records into the itinerary's steps (transitions included).

    ``only`` (a set of record indexes): return one group of steps per record instead,
    ``None`` for the records left out (repeat blocks need a few of them, chapter 5).
    """
    tasks = sda.tasks
    n = len(records)
    upper_end, upper_arrive = [], []
    u = t0
    for r in records:
        t = tasks[r.task]
        arrive_up = u + r.transition.upper
        wait = max(0.0, r.start - r.arrive)
        u = arrive_up + wait + t.duration.upper
        upper_arrive.append(arrive_up)
        upper_end.append(u)
    occurrences: Dict[int, List[int]] = {}
    for k, r in enumerate(records):
        occurrences.setdefault(r.task, []).append(k)

    def next_of(task: int, k: int) -> Optional[int]:
        ks = occurrences.get(task)
        if not ks:
            return None
        at = bisect.bisect_right(ks, k)
        return ks[at] if at < len(ks) else None
    safe = [INF] * n
    later = INF
    for k in range(n - 1, -1, -1):
        r, t = records[k], tasks[records[k].task]
        bound = min(r.due, later)
        for p in sda.row[r.task]:
            po = sda.pos[p]
            m = next_of(sda.po_ends[p][1], k)
            if m is not None and m > k and po.delay > 0 and sda.pos[p].active:
                bound = min(bound, safe[m] - tasks[records[m].task].duration.lower - po.delay)
        safe[k] = bound
        later = bound - t.duration.lower - r.transition.lower
    steps: List[Dict[str, Any]] = []
    grouped: List[Optional[List[Dict[str, Any]]]] = []
    for k, r in enumerate(records):
        if only is not None and k not in only:
            grouped.append(None)
            continue
        group: List[Dict[str, Any]] = []
        t = tasks[r.task]
        tr = r.transition
        if tr.upper > 0 or tr.plan:
            step = {'task': tr.plan or f'transition to {t.name}', 'kind': 'transition',
                    'for': t.name, 'lower': _num(r.arrive),
                    'safe': _num(safe[k] - t.duration.lower), 'upper': _num(upper_arrive[k]),
                    'reasons': [], 'delay': [_num(tr.lower), _num(tr.upper)]}
            step.update({key: (_num(v) if isinstance(v, float) else v)
                         for key, v in tr.detail.items()})
            group.append(step)
        step = {'task': t.name, 'kind': 'task', 'lower': _num(r.end), 'safe': _num(safe[k]),
                'upper': _num(upper_end[k]), 'reasons': list(r.reasons),
                'start': _num(r.start),
                'duration': [_num(t.duration.lower), _num(t.duration.upper)],
                'wait': _num(max(0.0, r.start - r.arrive)),
                'at_risk': bool(safe[k] < upper_end[k] - 1e-9)}
        if r.notes:
            step['notes'] = list(r.notes)
        detail = getattr(domain, 'step_detail', None)
        if detail is not None:
            step.update(detail(t, r))
        group.append(step)
        if only is None:
            steps.extend(group)
        else:
            grouped.append(group)
    return steps if only is None else grouped


@dataclass
class Result:
    """A solved (or refused) problem: the itinerary and the search statistics."""

    problem: str
    feasible: bool
    steps: List[Dict[str, Any]] = field(default_factory=list)
    finish: Dict[str, Optional[float]] = field(
        default_factory=lambda: {'lower': None, 'upper': None})
    stats: Dict[str, Any] = field(default_factory=dict)
    reason: str = ''
    extra: Dict[str, Any] = field(default_factory=dict)    # domain entries (robot: route)

    def to_json(self) -> Dict[str, Any]:
        """Return the ``--json`` document."""
        doc = {'problem': self.problem, 'feasible': self.feasible, 'reason': self.reason,
               'finish': dict(self.finish), 'steps': list(self.steps),
               'stats': dict(self.stats)}
        doc.update(self.extra)
        return doc

    def task_steps(self) -> List[Dict[str, Any]]:
        """Only the task steps (no transitions)."""
        return [s for s in self.steps if s['kind'] == 'task']

    def table(self) -> str:
        """Return the itinerary as a table like Table 6.3."""
        if not self.feasible:
            return f'{self.problem}: {self.reason}'
        rows = [('Origin', 'Destination', 'Speed', 'Task', 'Earliest', 'Latest', 'Safe',
                 'Reasons', 'Detail')]
        rows.extend(_rows(self.steps, ''))
        widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
        lines = ['  '.join(v.ljust(w) for v, w in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, '  '.join('-' * w for w in widths))
        f = self.finish
        line = f'finish: {_fmt(f["lower"])} .. {_fmt(f["upper"])}'
        if 'prefixes_expanded' in self.stats:
            line += (f'; {self.stats["prefixes_expanded"]} prefixes expanded, '
                     f'{self.stats.get("backtracks")} backtracks, '
                     f'cpu {self.stats.get("cpu_time", 0):.3f} s')
        lines.append(line)
        if any(s.get('at_risk') for s in self.steps):
            lines.append('* the step could take long enough to violate a deadline')
        return '\n'.join(lines)


def _rows(steps, indent: str):
    """Table rows of a step list; repeat blocks indented between Repeat and End."""
    pending = None
    for s in steps:
        if s['kind'] == 'transition':
            pending = s
            continue
        if s['kind'] == 'repeat':
            rep = s['repeat']
            times = rep['times']
            n = times if isinstance(times, int) else f'{times["min"]}..{times["max"]}'
            it = rep.get('iteration', {})
            what = [f'iteration {_fmt(it.get("lower"))} .. {_fmt(it.get("upper"))}']
            if rep.get('every'):
                what.append(f'+{rep["every"]["by"]:g} {rep["every"]["property"]}')
            if rep.get('until'):
                what.append(f'until {_event(rep["until"])}')
            rows = [('', '', '', f'{indent}Repeat {n} times:', '', '', '', '',
                     ', '.join(what))]
            rows.extend(_rows(rep['body'], indent + '  '))
            if rep.get('contingency'):
                rows.append(('', '', '', f'{indent}  Contingency (no event):',
                             '', '', '', '', ''))
                rows.extend(_rows(rep['contingency'], indent + '    '))
            rows.append(('', '', '', f'{indent}End', _fmt(s['lower']), _fmt(s['upper']),
                         _fmt(s['safe']), '', ''))
            yield from rows
            pending = None
            continue
        origin = str(pending.get('from', '')) if pending else ''
        dest = str(pending.get('to', '')) if pending else ''
        speed = pending.get('speed', '') if pending else ''
        mark = '*' if s.get('at_risk') else ''
        chosen = ' '.join(f'{k} {v:g}' for k, v in (pending or {}).items()
                          if k.startswith('?') and isinstance(v, (int, float)))
        detail = s.get('action') or s.get('player') or chosen
        if 'do' in s and isinstance(s['do'], dict):
            head = '' if s.get('head') is None else f'head {s["head"]:g}'
            detail = ' '.join(x for x in (chosen, head, str(s['do'].get('action', ''))) if x)
        yield (origin, dest, '' if speed == '' else f'{speed:g}', indent + s['task'],
               _fmt(s.get('lower')), _fmt(s.get('upper')), _fmt(s.get('safe')) + mark,
               ' '.join(s.get('reasons', [])), str(detail))
        pending = None


def _event(until) -> str:
    extra = ' '.join(f'{k}={until[k]}' for k in ('side', 'n', 'window') if k in until)
    return f'{until["event"]} {extra}' if extra else str(until['event'])


def _fmt(x) -> str:
    if x is None:
        return '-'
    return f'{x:.6g}'
