"""The itinerary: every step with lower, safe and upper times and its reasons (section 4.6).

Times are when a step is done, as in Table 6.3. *Lower* uses the shortest transitions and
durations; *upper* adds the longest transitions and durations to the previous step's upper
time, keeping the planned waits (the seed's pessimistic view); *safe* is the latest time a
step can be done and every later deadline still be met: deadlines propagated backwards along
the lower-bound transitions and durations, and relative deadlines counted from the lower
times of their prerequisites. A step whose safe time comes before its upper time is where
the schedule may fail (the asterisks of Table 6.3).
"""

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
    'improved': 'moved by the improvement phase after the search (improve.py)',
}


def _num(x: float) -> Optional[float]:
    return round(float(x), 6) if math.isfinite(x) else None


def build_steps(records, sda, domain, t0: float) -> List[Dict[str, Any]]:
    """Turn the search's step records into the itinerary's steps (transitions included)."""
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
    position = {r.task: k for k, r in enumerate(records)}
    safe = [INF] * n
    later = INF
    for k in range(n - 1, -1, -1):
        r, t = records[k], tasks[records[k].task]
        bound = min(r.due, later)
        for p in sda.row[r.task]:
            po = sda.pos[p]
            m = position.get(sda.po_ends[p][1])
            if m is not None and m > k and po.delay > 0 and sda.pos[p].active:
                bound = min(bound, safe[m] - tasks[records[m].task].duration.lower - po.delay)
        safe[k] = bound
        later = bound - t.duration.lower - r.transition.lower
    steps = []
    for k, r in enumerate(records):
        t = tasks[r.task]
        tr = r.transition
        if tr.upper > 0 or tr.plan:
            step = {'task': tr.plan or f'transition to {t.name}', 'kind': 'transition',
                    'for': t.name, 'lower': _num(r.arrive),
                    'safe': _num(safe[k] - t.duration.lower), 'upper': _num(upper_arrive[k]),
                    'reasons': [], 'delay': [_num(tr.lower), _num(tr.upper)]}
            step.update({key: (_num(v) if isinstance(v, float) else v)
                         for key, v in tr.detail.items()})
            steps.append(step)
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
        steps.append(step)
    return steps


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

    def to_json(self) -> Dict[str, Any]:
        """Return the ``--json`` document."""
        return {'problem': self.problem, 'feasible': self.feasible, 'reason': self.reason,
                'finish': dict(self.finish), 'steps': list(self.steps),
                'stats': dict(self.stats)}

    def task_steps(self) -> List[Dict[str, Any]]:
        """Only the task steps (no transitions)."""
        return [s for s in self.steps if s['kind'] == 'task']

    def table(self) -> str:
        """Return the itinerary as a table like Table 6.3."""
        if not self.feasible:
            return f'{self.problem}: {self.reason}'
        rows = [('Origin', 'Destination', 'Speed', 'Task', 'Earliest', 'Latest', 'Safe',
                 'Reasons', 'Detail')]
        pending = None
        for s in self.steps:
            if s['kind'] == 'transition':
                pending = s
                continue
            origin = str(pending.get('from', '')) if pending else ''
            dest = str(pending.get('to', '')) if pending else ''
            speed = pending.get('speed', '') if pending else ''
            mark = '*' if s.get('at_risk') else ''
            chosen = ' '.join(f'{k} {v:g}' for k, v in (pending or {}).items()
                              if k.startswith('?') and isinstance(v, (int, float)))
            rows.append((origin, dest, '' if speed == '' else f'{speed:g}', s['task'],
                         _fmt(s['lower']), _fmt(s['upper']), _fmt(s['safe']) + mark,
                         ' '.join(s['reasons']),
                         str(s.get('action') or s.get('player') or chosen)))
            pending = None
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


def _fmt(x) -> str:
    if x is None:
        return '-'
    return f'{x:.6g}'
