"""A whole route -> the ``bumpers/plans/1`` payload (seed 1.4, 2.7.10; pipeline.md).

Each segment's index comes from its feedback; the library chooses the specification
(2.7.10); :class:`~bumpers_ros.instantiate.emit.SpecInstance` turns it into robot tasks.
The segments' tasks are chained (a segment's first tasks wait for the previous one's last),
the goal's plan closes the route, and everything goes into one ``domain: robot`` problem. A
segment no specification covers raises :class:`NoPlan`: nothing partial is returned.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Dict, List, Mapping, Optional

from bumpers_ros.instantiate.emit import (_num, InstantiationError, share_drift_budget,
                                          SpecInstance)
from bumpers_ros.instantiate.library import PlanLibrary
from bumpers_ros.instantiate.variables import plan_variables, robot_figures, segment_starts
from bumpers_ros.tsl import print_spec

PLANS_SCHEMA = 'bumpers/plans/1'
SEGMENT_KEYS = ('index', 'type', 'feedback', 'length', 'entry', 'exit')
MAX_LENGTH = 1e5        # m: no building's route is longer (loops would count billions)
MAX_SEGMENTS = 10000


class NoPlan(ValueError):
    """No specification of the library covers a segment; names it and why."""

    def __init__(self, segment: Any, reason: str):
        self.segment, self.reason = segment, reason
        super().__init__(f'segment {segment}: {reason}')


@dataclass
class Plans:
    """The instantiated specifications and the robot problem for one route."""

    goal_id: str
    specs: List[dict] = field(default_factory=list)
    problem: Dict[str, Any] = field(default_factory=dict)

    def payload(self) -> dict:
        """Return the ``bumpers/plans/1`` fields (without the schema tag)."""
        return {'goal_id': self.goal_id, 'specs': self.specs, 'problem': self.problem}


def _check_route(route: Mapping) -> None:
    if not isinstance(route, Mapping):
        raise NoPlan('-', 'the route is not a mapping')
    segs = route.get('segments')
    if not isinstance(segs, list) or not segs:
        raise NoPlan('-', 'the route has no segments')
    if len(segs) > MAX_SEGMENTS:
        raise NoPlan('-', f'{len(segs)} segments: more than {MAX_SEGMENTS}')
    for i, s in enumerate(segs):
        if not isinstance(s, Mapping):
            raise NoPlan(i, 'is not a mapping')
        if isinstance(s.get('index'), bool) or not isinstance(s.get('index'), int):
            raise NoPlan(i, f'index: {s.get("index")!r} is not a whole number')
        missing = [k for k in SEGMENT_KEYS if k not in s]
        if missing:
            raise NoPlan(s.get('index', i), f'missing field(s) {", ".join(missing)}')
        for k in ('length', 'min_length', 'max_length', 'width'):
            v = s.get(k, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or not 0 <= v <= MAX_LENGTH:
                raise NoPlan(s['index'], f'{k}: {v!r} is not a length in [0, {MAX_LENGTH:g}] m')
        for k in ('entry', 'exit'):
            p = s[k]
            if not isinstance(p, Mapping) or not all(
                    isinstance(p.get(c), (int, float)) and not isinstance(p.get(c), bool)
                    and math.isfinite(p.get(c)) for c in ('x', 'y', 'yaw')):
                raise NoPlan(s['index'], f'{k}: needs finite x, y, yaw')
    goal = route.get('goal')
    if not (isinstance(goal, (list, tuple)) and len(goal) >= 2):
        raise NoPlan('-', 'the route has no goal [x, y]')


def _reach(tasks) -> float:
    """Return the farthest position a segment's tasks plan (where the next one starts).

    A loop spaced by d m plans its iterations at ``from + k d`` up to its ``to`` or its
    event window's end, the last of them being where the robot is when it ends; a
    drift-spaced loop may go up to that end.
    """
    far = 0.0
    for t in tasks:
        far = max(far, float((t.get('requires') or {}).get('position', 0.0)))
        rep = t.get('repeat')
        if not rep:
            continue
        start = float(rep.get('from', 0.0))
        window = (rep.get('until') or {}).get('window')
        ends = [float(rep['to'])] if 'to' in rep else []
        ends += [float(window[1])] if window else []
        if not ends:
            far = max(far, start)
            continue
        end = min(ends)
        by = ((rep.get('when') or {}).get('change') or {}).get('by')
        if isinstance(by, (int, float)) and by > 0:
            end = start + math.floor((end - start) / by + 1e-9) * by
        far = max(far, start, end)
    return far


def route_summary(route: Mapping, shifts: Optional[Mapping[int, float]] = None) -> dict:
    """Return the problem's ``route:`` entry (pipeline.md): the segments for the interpreter.

    ``planned_start`` is where the problem plans the segment from: its nominal ``start`` plus
    the overrun of an earlier loop that ended on a run-time event (see :func:`instantiate`).
    """
    segs = route['segments']
    shifts = shifts or {}
    starts = segment_starts(segs)
    out = []
    for s, st in zip(segs, starts):
        wall = s.get('wall') or {}
        lm = {k: v for k, v in (s.get('landmark') or {}).items() if k not in ('wall',)}
        if 'wall' in (s.get('landmark') or {}):
            lm['wall'] = {k: s['landmark']['wall'][k] for k in ('id', 'geometry')
                          if k in s['landmark']['wall']}
        out.append(_num({
            'index': s['index'], 'feedback': s['feedback'], 'type': s['type'],
            'side': wall.get('side'), 'wall': wall.get('id'),
            'wall_distance': wall.get('distance'), 'width': s.get('width'),
            'start': st['nominal'],
            'planned_start': st['nominal'] + shifts.get(int(s['index']), 0.0),
            'length': [s.get('min_length', s['length']), s.get('max_length', s['length'])],
            'entry': dict(s['entry']), 'exit': dict(s['exit']), 'landmark': lm,
            'openings': s.get('openings') or {'left': [], 'right': []},
        }))
    first, last = segs[0]['entry'], segs[-1]['exit']
    goal = route['goal']
    # the robot's own heading at the start when the route has it (the first leg's otherwise)
    yaw = route.get('start_yaw')
    yaw = first['yaw'] if isinstance(yaw, bool) or not isinstance(yaw, (int, float)) else yaw
    return {'goal_id': route.get('goal_id', ''), 'map': route.get('map', ''),
            'start': _num({'x': first['x'], 'y': first['y'], 'yaw': yaw}),
            'goal': _num({'x': goal[0], 'y': goal[1], 'yaw': last['yaw']}),
            'length': _num(float(route.get(
                'length', starts[-1]['nominal'] + float(segs[-1]['length'])))),
            'segments': out}


def _jsonable(v: Any) -> Any:
    if isinstance(v, float):
        return round(v, 4) if math.isfinite(v) else None
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if v is None or isinstance(v, (bool, int, str)):
        return v
    return str(v)


def instantiate(route: Mapping, library: PlanLibrary, robot, deadline: Optional[float] = None,
                name: Optional[str] = None) -> Plans:
    """Return the plans for a ``bumpers/route/1`` payload (a dict), or raise NoPlan.

    Two passes: the first finds the route's shared drift budget (the smallest of its
    drift-spaced loops, see :func:`share_drift_budget`); the second instantiates every
    segment knowing it, so the looks can be aligned with the wall checks.
    """
    _check_route(route)
    figures = robot_figures(robot)
    first = _instantiate(route, library, figures, deadline, None)
    budget = share_drift_budget(first[0], figures['drift'])
    tasks, constraints, specs, shifts = _instantiate(route, library, figures, deadline, budget)
    budget = share_drift_budget(tasks, figures['drift'])
    segs = route['segments']
    goal_id = str(route.get('goal_id', ''))
    problem = {
        'domain': 'robot',
        'name': name or f'{route.get("map", "route")}-{goal_id or "route"}',
        'description': f'route {goal_id} on {route.get("map", "?")}: {len(segs)} segments, '
                       f'{len(tasks)} tasks, instantiated from {library.source}',
        'start': {'time': 0, 'position': 0.0, 'head': 0.0},
        'robot': {'speeds': dict(figures['speeds']), 'drift': dict(figures['drift']),
                  'head_rate_deg': round(math.degrees(figures['head_rate']), 6)},
        'route': dict(route_summary(route, shifts), drift_budget=budget),
        'tasks': tasks,
        'constraints': constraints,
    }
    return Plans(goal_id, specs, problem)


def _instantiate(route, library, figures, deadline, budget):
    """Instantiate every segment and the goal; return (tasks, constraints, specs, shifts)."""
    segs = route['segments']
    tasks: List[dict] = []
    constraints: List[dict] = []
    specs: List[dict] = []
    previous: List[dict] = []
    floor = 0.0         # the latest position the tasks so far may have taken the robot to
    shifts: Dict[int, float] = {}

    def add(spec, env, prefix, segment, label):
        nonlocal previous, floor
        inst = SpecInstance(spec, env, prefix, segment, {'position': env['start']})
        inst.build()
        floor = max(floor, _reach(inst.tasks.values()))
        for t in inst.entry_tasks():
            after = list(t.get('after', []))
            t['after'] = after + [p['name'] for p in previous if p['name'] not in after]
            if not t['after']:
                del t['after']
        previous = inst.exit_tasks()
        tasks.extend(inst.tasks.values())
        constraints.extend(inst.constraints)
        specs.append({'segment': label, 'schema': spec.name, 'index': spec.index,
                      'parameters': _jsonable({k: inst.values[k] for k in
                                               [*spec.parameters, *spec.declarations]}),
                      'text': print_spec(spec, inst.values)})

    if 'start' in library.index_of:       # e.g. orient on the first wall (2.6.1, activity 4)
        env = plan_variables(route, 0, figures, library.settings, deadline,
                             drift_budget=budget)
        spec, notes = library.choose(library.index_of['start'], env, {})
        if spec is None:
            raise NoPlan('start', f'no start specification applies ({"; ".join(notes)})')
        add(spec, env, 'start-', int(segs[0]['index']), 'start')
    for i, seg in enumerate(segs):
        env = plan_variables(route, i, figures, library.settings, deadline, start_at=floor,
                             drift_budget=budget)
        shifts[int(seg['index'])] = env['start'] - env['nominal_start']
        index = library.index_of.get(seg['feedback'])
        if index is None:
            raise NoPlan(seg['index'], f'no task index for feedback {seg["feedback"]!r}')
        spec, notes = library.choose(index, env, {})
        if spec is None:
            raise NoPlan(seg['index'], f'no specification of index {index!r} applies ('
                         f'{"; ".join(notes)})')
        add(spec, env, f's{seg["index"]}-', int(seg['index']), int(seg['index']))
    env = plan_variables(route, len(segs) - 1, figures, library.settings, deadline,
                         start_at=floor, drift_budget=budget)
    env['start'] = max(env['end'], floor)
    spec, notes = library.choose(library.index_of['goal'], env, {})
    if spec is None:
        raise NoPlan('goal', f'no goal specification applies ({"; ".join(notes)})')
    add(spec, env, 'goal-', int(segs[-1]['index']), 'goal')
    return tasks, constraints, specs, shifts


__all__ = ['instantiate', 'InstantiationError', 'NoPlan', 'Plans', 'PLANS_SCHEMA',
           'route_summary']
