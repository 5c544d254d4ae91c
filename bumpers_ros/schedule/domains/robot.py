"""The ``robot`` domain: one sonar, a forward drive and a turning head (1.2.4, 2.6.1, 3.1.2).

Resources: the position along the route (m, forward only) driven at the scheduler variable
``?drive-speed`` (0, SLOW, MEDIUM, FAST of the robot file, strategies match-first then
highest+wait, Figure 3.3), the sonar head's direction (rad, left positive, 18 deg/s) and the
lateral drift since each drift-spaced loop's last wall check (Figure 2.16: ``drift.bound``
per metre at each speed), which no transition in the loop's route segment may take past the
loop's own budget while it is in force (from its ``from`` to its end). A task needs a head
direction and a position; a loop spaced by position (``WHEN (CHANGE 'position d)``, section
1.2.4) puts iteration k at ``from + k d``, or, spaced by ``{drift: e}``, each as far as its
drift budget allows at the speed driven. The scheduler inserts the head turns and speed
changes as transitions; ``do:`` is copied to the step for the interpreter and ``route:`` to
the itinerary (docs/robot_domain.md).
"""

import math
from typing import Any, Dict, List, Mapping, Optional, Tuple

from bumpers_ros.schedule.domains.physics import PhysicsDomain
from bumpers_ros.schedule.resources import is_number, StateObject, STRATEGIES, Transition, \
    World

KEYS = ('robot', 'route')
TASK_KEYS = ('requires', 'segment', 'do')
ROBOT_KEYS = ('file', 'speeds', 'drift', 'head_rate_deg', 'head_travel_deg', 'strategy')
SPEED_NAMES = ('slow', 'medium', 'fast')
EVENTS = {'opening': ('side', 'n', 'window', 'wall_distance', 'depth'),
          'far_wall': ('distance', 'window'),
          'position': ('at',),
          'goal': ('distance', 'window')}
MAX_DO_DEPTH = 4
EPS = 1e-9
INF = math.inf


def repeat_property(prop: str, by: Any, where: str, fail) -> Tuple[str, float]:
    """Check a position spacing: ``by: d`` (m) or ``by: {drift: e}`` (m of lateral drift)."""
    if prop != 'position':
        fail(f'{where}.property', f"the robot domain spaces loops by 'position' or 'time', "
                                  f'got {prop!r}')
    if isinstance(by, Mapping):
        if list(by) != ['drift'] or not is_number(by['drift']) or by['drift'] <= 0:
            fail(f'{where}.by', 'must be a distance d > 0 (m) or {drift: e} with e > 0 m')
        return ('drift', float(by['drift']))
    if not is_number(by) or by <= 0:
        fail(f'{where}.by', f'must be a distance d > 0 (m) or {{drift: e}}, got {by!r}')
    return ('fixed', float(by))


def check_event(until: Mapping, where: str, fail) -> None:
    """Check an ``until`` event against the interpreter's events (pipeline.md)."""
    event = until['event']
    if event not in EVENTS:
        fail(f'{where}.event', f'unknown event {event!r} (known: {", ".join(EVENTS)})')
    for key, value in until.items():
        if key == 'event':
            continue
        if key not in EVENTS[event]:
            fail(f'{where}.{key}', f'unknown parameter of {event} '
                                   f'(allowed: {", ".join(EVENTS[event])})')
        if key == 'window':
            if not isinstance(value, list) or len(value) != 2 or \
                    not all(is_number(v) for v in value) or value[0] > value[1]:
                fail(f'{where}.window', f'must be [lowest, highest] position, got {value!r}')
        elif key == 'side':
            if value not in ('left', 'right'):
                fail(f'{where}.side', f"must be 'left' or 'right', got {value!r}")
        elif key == 'n':
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                fail(f'{where}.n', f'must be a whole number >= 1, got {value!r}')
        elif not is_number(value):
            fail(f'{where}.{key}', f'must be a number, got {value!r}')


def repeat_times(spec) -> Optional[Tuple[int, int]]:
    """Return the iteration bounds of a fixed-spaced loop from ``to`` or its window (5.4)."""
    if spec.prop != 'position' or not spec.by or spec.by[0] != 'fixed':
        return None
    d = spec.by[1]
    start = spec.start if spec.start is not None else 0.0
    if spec.stop is not None:
        n = int(math.floor((spec.stop - start) / d + 1e-9)) + 1
        return (n, n)
    window = (spec.until or {}).get('window')
    if window:
        lo = max(1, int(math.ceil((window[0] - start) / d - 1e-9)) + 1)
        hi = max(1, int(math.floor((window[1] - start) / d + 1e-9)) + 1)
        return (min(lo, hi), hi)
    return None


class RobotStep(StateObject):
    """A robot step: head direction and position needed, and its loop's position spacing."""

    def __init__(self, name: str, head: Optional[float], position: Optional[float],
                 spacing: Optional[Tuple[str, float]], start: float, segment: Optional[int],
                 do: Optional[Mapping], linked: Optional[str] = None):
        requires: Dict[str, Any] = {}
        if head is not None:
            requires['head'] = head
        if position is not None:
            requires['position'] = position
        super().__init__(requires)
        self.name, self.head, self.position = name, head, position
        self.spacing, self.start, self.segment, self.do = spacing, start, segment, do
        self.linked = linked                    # repeat.while: the loop it runs with
        self.counter = f'#n:{name}'             # iterations done
        self.check_at = f'#at:{name}'           # a wall check: where the last one was
        self.worst = f'#b:{name}'               # ... and the worst drift bound driven since

    @property
    def checks_drift(self) -> bool:
        """A wall check: spaced by the drift budget, it resets the drift."""
        return bool(self.spacing) and self.spacing[0] == 'drift'

    def targets(self, world: World, domain):
        """(speed, position) candidates; None when the step's position is already passed."""
        p = world.get('position')
        if self.spacing and self.spacing[0] == 'fixed':
            x = self.start + world.get(self.counter, 0) * self.spacing[1]
        elif self.checks_drift:
            if world.get(self.counter, 0) == 0:
                x = max(p, self.start)
            else:               # as far from its last check as its drift budget allows
                at, worst = world.get(self.check_at, p), world.get(self.worst, 0.0)
                out = []
                for v in domain.speeds:
                    b = max(worst, domain.bound[v])
                    x = at + self.spacing[1] / b if v > 0 and b > 0 else INF
                    if v > 0 and x > p + 1e-9 and math.isfinite(x):
                        out.append((v, x))
                return out
        elif self.position is not None:
            x = self.position
        else:
            x = p
        if x < p - 1e-6:
            return None
        if x <= p + 1e-9:
            return [(0.0, p)]
        return [(v, x) for v in domain.speeds if v > 0]

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        p, h = world.get('position'), world.get('head')
        turn = 0.0 if self.head is None else self.head - h
        head_time = abs(turn) / domain.head_rate
        options = self.targets(world, domain)
        if not options:
            return None
        usable = []
        for v, x in options:
            t = 0.0 if x <= p + 1e-9 else (x - p) / v
            if not domain.within_budgets(world, self, v, x):
                continue
            usable.append((v, x, t))
        if not usable:
            return None
        v, x, t = domain.choose(usable, head_time)
        total = max(head_time, t)
        parts = []
        if abs(turn) > 1e-9:
            parts.append(f'(set head {self.head:.4g}rad)')
        if x > p + 1e-9:
            parts.append(f'(set drive-speed {v:g}m/s) (drive to {x:.4g}m)')
        if head_time > t + 1e-9 and x > p + 1e-9:
            parts.append('(set drive-speed 0)')
        detail = {'?drive-speed': v, 'from': p, 'to': x, 'turn': turn,
                  'wait': max(0.0, head_time - t), 'position': x, 'head': self.head,
                  'segment': domain.segment_of(x, self.segment)}
        return Transition(total, total, ' '.join(parts), detail)

    def optimistic(self, world: World, domain) -> float:
        """Lower bound of the transition; inf once the step's position is passed for good."""
        if self.targets(world, domain) is None:
            return INF
        found = self.delay(world, -INF, domain)
        return 0.0 if found is None else found.lower

    def update(self, world, start, end, transition, domain):
        detail = transition.detail if transition is not None else {}
        p = world.get('position')
        x = detail.get('to', p)
        v = detail.get('?drive-speed', 0.0)
        values: Dict[str, Any] = {'position': x, 'speed': v,
                                  self.counter: world.get(self.counter, 0) + 1}
        if x > p + 1e-9:        # every wall-check loop in force: the worst speed since
            for c in domain.in_force(world, x):
                values[c.worst] = max(world.get(c.worst, 0.0), domain.bound[v])
        if self.checks_drift:
            values.update({self.check_at: x, self.worst: 0.0})
        if self.head is not None:
            values['head'] = self.head
        return world.evolve(values, {'position': end, 'head': end})

    def describe(self) -> str:
        return f'head {self.head}, position {self.position}, spacing {self.spacing}'


class RobotDomain(PhysicsDomain):
    """Position, head and drift of the Hero-1-class robot; ``route`` for the interpreter."""

    name = 'robot'

    def __init__(self, world: World, speeds, bound, head_rate: float, strategy, route,
                 head_limit: float):
        super().__init__(world, {})
        self.speeds = tuple(speeds)                 # 0 first, then lowest to highest
        self.bound = dict(bound)                    # m of drift per m, per speed value
        self.head_rate = head_rate                  # rad/s
        self.strategy = tuple(strategy)
        self.route = route
        self.head_limit = head_limit
        self.tasks: List[Any] = []
        self.spaced: List[RobotStep] = []
        self.checks: List[RobotStep] = []          # the drift-spaced loops (wall checks)
        self._loops: Optional[Dict[str, Tuple]] = None
        self.spans = []
        for seg in (route or {}).get('segments', []) if isinstance(route, Mapping) else []:
            try:
                start = float(seg.get('start', 0.0))
                length = seg.get('length', [0.0, 0.0])
                end = start + float(length[1] if isinstance(length, list) else length)
                self.spans.append((start, end, int(seg.get('index', len(self.spans)))))
            except (TypeError, ValueError, IndexError, AttributeError):
                continue

    def bind(self, tasks) -> None:
        """Keep the tasks: the spaced loops, the wall checks among them, the loop bounds."""
        self.tasks = list(tasks)
        self.spaced = [t.state for t in tasks
                       if isinstance(t.state, RobotStep) and t.state.spacing]
        self.checks = [s for s in self.spaced if s.checks_drift]
        self.home = {c.name: self.segment_of(c.start, c.segment) for c in self.checks}
        self._loops = None

    def loop_bounds(self) -> Dict[str, Tuple]:
        """Return each loop's (member counters, planned iterations, while-loop) (5.2).

        Read from the tasks once the loop pre-processor has set their bounds (after bind).
        """
        if self._loops is None:
            table: Dict[str, Tuple] = {}
            for t in self.tasks:
                if getattr(t, 'loop', None) is None or not isinstance(t.state, RobotStep):
                    continue
                members, _, linked = table.get(t.loop, ((), None, None))
                if t.name == t.loop:
                    linked = t.state.linked
                planned = None if t.repeat is None else t.repeat[1]
                table[t.loop] = (members + (t.state.counter,), planned, linked)
            if any(c.name not in table for c in self.checks):
                return table            # not pre-processed yet: do not keep it
            self._loops = table
        return self._loops

    def ended(self, world: World, name: str) -> bool:
        """Tell whether a loop has done its planned iterations (or its while-loop has)."""
        table = self.loop_bounds()
        for _ in range(len(table) + 1):         # the while links form no cycle (loops.py)
            if name not in table:
                return False
            members, planned, linked = table[name]
            if planned is not None:
                return all(world.get(m, 0) >= planned for m in members)
            if linked is None:
                return False
            name = linked
        return False

    def in_force(self, world: World, x: float,
                 segments: Optional[set] = None) -> List[RobotStep]:
        """Return the drift-spaced loops whose budget holds at x: past from, not ended.

        A loop's budget is in force from its ``from`` (where its first check is due) until
        it has done its planned iterations, or the loop it runs ``while`` has; ``segments``
        keeps those of these route segments only.
        """
        return [c for c in self.checks
                if (segments is None or self.home[c.name] in segments)
                and x > world.get(c.check_at, c.start) - 1e-9
                and not self.ended(world, c.name)]

    def loop_state(self, world: World, names=()) -> Tuple:
        """Return what must recur for a piece to repeat (drift, head, loop phases).

        The phase of a position-spaced loop in the piece is its next position less the
        current one; the drift of the wall-check loops in force in the piece's segments is
        where each last checked less the current position and the worst bound since.
        """
        p = world.get('position')
        phase, segments = [], set()
        for s in self.spaced:
            if s.name not in names:
                continue
            segments.add(self.segment_of(s.start, s.segment))
            if s.spacing[0] == 'fixed':
                phase.append(round(s.start + world.get(s.counter, 0) * s.spacing[1] - p, 5))
        drift = []
        for c in self.in_force(world, p, segments):
            drift += [round(world.get(c.check_at, p) - p, 5), world.get(c.worst, 0.0)]
        return (len(drift), *drift, world.get('head'), *phase)

    def drift(self, world: World, check: RobotStep, v: float, x: float) -> float:
        """Bound on the lateral drift at x since the loop's last check (Figure 2.16), at v.

        The worst bound of the speeds driven since the check (before the first: since the
        loop's ``from``), times the distance: at one speed exactly Figure 2.16's bound, and
        never less than the sum over the stretches.
        """
        p = world.get('position')
        worst = max(world.get(check.worst, 0.0), self.bound[v] if x > p + 1e-9 else 0.0)
        return worst * max(0.0, x - world.get(check.check_at, check.start))

    def within_budgets(self, world: World, step: RobotStep, v: float, x: float) -> bool:
        """Tell whether x at v keeps the step's segment's checks in force within budget.

        Each drift-spaced loop has its own budget, its ``{drift: e}``.
        """
        if not self.checks:
            return True
        return all(self.drift(world, c, v, x) <= c.spacing[1] + 1e-9
                   for c in self.in_force(world, x, {self.segment_of(x, step.segment)}))

    def segment_of(self, x: float, given: Optional[int]) -> int:
        """Return the route segment holding position x (or the task's own)."""
        if given is not None:
            return given
        for lo, hi, index in self.spans:
            if lo - 1e-9 <= x <= hi + 1e-9:
                return index
        return 0

    def choose(self, usable, head_time: float):
        """Set ?drive-speed by the coordination strategies against the head (3.1.2)."""
        for name in self.strategy:
            if name == 'match-first':
                early = [u for u in usable if u[2] <= head_time + 1e-9 and u[0] > 0]
                if early and head_time > 0:
                    return max(early, key=lambda u: (u[2], -u[0]))
            elif name == 'match-last':
                late = [u for u in usable if u[2] >= head_time - 1e-9]
                if late:
                    return min(late, key=lambda u: u[2])
            elif name == 'match-best':
                return min(usable, key=lambda u: abs(u[2] - head_time))
            elif name == 'highest+wait':
                return max(usable, key=lambda u: u[0])
            elif name == 'lowest+wait':
                return min(usable, key=lambda u: (u[0] == 0 and len(usable) > 1, u[0]))
            elif name == 'default':
                fast = [u for u in usable if u[0] == self.speeds[-1]]
                if fast:
                    return fast[0]
        return max(usable, key=lambda u: u[0])

    def slack(self, world: World, task, transition) -> Optional[float]:
        """Time left before the head must start turning for the task (delay-delay, 5.3).

        The drive reaches the task's position anyway at the current speed (a window in
        position, not a state transition); only the head's turn is the task's own. A task
        the current speed cannot reach within the drift budget is not due yet (None).
        """
        s = task.state
        if not isinstance(s, RobotStep):
            return -transition.lower
        options = s.targets(world, self)
        if not options:
            return None
        p = world.get('position')
        v = world.get('speed', 0.0) or self.speeds[-1]
        x = min(o[1] for o in options)
        if not self.within_budgets(world, s, v, x):
            return None
        turn = 0.0 if s.head is None else abs(s.head - world.get('head'))
        return max(0.0, x - p) / v - turn / self.head_rate

    def step_detail(self, task, record) -> Dict[str, Any]:
        """Segment, position, head and the task's ``do`` (pipeline.md)."""
        s = task.state
        detail = record.transition.detail
        x = detail.get('to')
        out: Dict[str, Any] = {'segment': detail.get('segment', s.segment or 0),
                               'position': None if x is None else round(x, 6),
                               'head': s.head}
        if s.do is not None:
            out['do'] = dict(s.do)
        return out

    def step_signature(self, record) -> Tuple:
        """Return what two iterations must share to be one block: speed, turn, distance."""
        d = record.transition.detail
        return (round(d.get('?drive-speed', 0.0), 6), round(d.get('turn', 0.0), 4),
                round(d.get('to', 0.0) - d.get('from', 0.0), 4))

    def advance(self, before, after) -> Optional[Dict[str, Any]]:
        """Position gained per block iteration: the same step one iteration apart."""
        a, b = before[-1].get('position'), after[-1].get('position')
        if isinstance(a, (int, float)) and isinstance(b, (int, float)):
            return {'property': 'position', 'by': round(b - a, 6)}
        return None

    def itinerary_extra(self) -> Dict[str, Any]:
        """Return the problem's ``route:`` entry for the itinerary (pipeline.md)."""
        return {'route': self.route} if self.route is not None else {}

    def describe_world(self, world: World) -> str:
        p = world.get('position')
        drift = max((self.drift(world, c, 0.0, p) for c in self.in_force(world, p)),
                    default=0.0)
        return (f'position {p:.4g} m, head {world.get("head"):.4g} rad, '
                f'drift {drift:.3g} m, speed {world.get("speed", 0.0):g}')


def _robot_file(spec: Mapping, fail):
    from bumpers_ros.paths import config_path, DEFAULT_ROBOT
    from bumpers_ros.world.robot import load_robot, RobotConfigError
    name = spec.get('file', DEFAULT_ROBOT)
    if not isinstance(name, str) or not name:
        fail('robot.file', f'must name a robot file, got {name!r}')
    try:
        return load_robot(config_path(name)).as_dict()
    except RobotConfigError as exc:
        fail('robot.file', str(exc))


def _per_speed(value, where, fail, positive=True) -> Dict[str, float]:
    if not isinstance(value, Mapping) or set(value) != set(SPEED_NAMES):
        fail(where, f'must give {", ".join(SPEED_NAMES)}')
    out = {}
    for k in SPEED_NAMES:
        v = value[k]
        if not is_number(v) or (v <= 0 if positive else v < 0):
            fail(f'{where}.{k}', f'must be a {"positive " if positive else ""}number, got {v!r}')
        out[k] = float(v)
    return out


def _plain(value, where, fail, depth=0) -> None:
    if depth > MAX_DO_DEPTH:
        fail(where, f'nests deeper than {MAX_DO_DEPTH} levels')
    if value is None or isinstance(value, (str, bool)) or is_number(value):
        return
    if isinstance(value, list):
        for k, v in enumerate(value):
            _plain(v, f'{where}[{k}]', fail, depth + 1)
        return
    if isinstance(value, Mapping):
        for k, v in value.items():
            if not isinstance(k, str):
                fail(where, f'keys must be strings, got {k!r}')
            _plain(v, f'{where}.{k}', fail, depth + 1)
        return
    fail(where, f'must hold plain values (strings, numbers, booleans, lists), got {value!r}')


def build(doc: Mapping, start: Mapping, fail) -> RobotDomain:
    """Return the domain: the robot's speeds, drift and head rate, the start, the route."""
    spec = doc.get('robot', {})
    if not isinstance(spec, Mapping):
        fail('robot', 'must be a mapping of overrides (file, speeds, drift, head_rate_deg, ...)')
    for key in spec:
        if key not in ROBOT_KEYS:
            fail(f'robot.{key}', f'unknown key (allowed: {", ".join(ROBOT_KEYS)})')
    robot = _robot_file(spec, fail)
    speeds = _per_speed(spec.get('speeds', robot['drive']['speeds']), 'robot.speeds', fail)
    drift = _per_speed(spec.get('drift', robot.get('drift', {}).get('bound')), 'robot.drift',
                       fail, positive=False)
    rate = spec.get('head_rate_deg', robot.get('head', {}).get('rate_deg', 18.0))
    travel = spec.get('head_travel_deg', robot.get('head', {}).get('travel_deg', 350.0))
    for key, v in (('head_rate_deg', rate), ('head_travel_deg', travel)):
        if not is_number(v) or v <= 0:
            fail(f'robot.{key}', f'must be a positive number, got {v!r}')
    strategy = spec.get('strategy', ['match-first', 'highest+wait'])
    if isinstance(strategy, str):
        strategy = [strategy]
    if not isinstance(strategy, list) or not strategy or \
            any(s not in STRATEGIES for s in strategy):
        fail('robot.strategy', f'must list strategies from {", ".join(STRATEGIES)}')
    if [speeds[k] for k in SPEED_NAMES] != sorted(speeds.values()):
        fail('robot.speeds', 'must rise from slow to fast')
    values = (0.0,) + tuple(speeds[k] for k in SPEED_NAMES)
    bound = {0.0: 0.0, **{speeds[k]: drift[k] for k in SPEED_NAMES}}
    route = doc.get('route')
    if route is not None:
        if not isinstance(route, Mapping):
            fail('route', 'must be a mapping (the route summary of pipeline.md)')
        segments = route.get('segments', [])
        if not isinstance(segments, list):
            fail('route.segments', 'must be a list of segments')
        _plain(route, 'route', fail, -100)
    limit = math.radians(float(travel)) / 2.0
    for key in start:
        if key not in ('time', 'position', 'head'):
            fail(f'start.{key}', 'unknown key (allowed: time, position, head)')
    p0 = start.get('position', 0.0)
    h0 = start.get('head', 0.0)
    if not is_number(p0) or p0 < 0:
        fail('start.position', f'must be a position >= 0 m, got {p0!r}')
    if not is_number(h0) or abs(h0) > limit + 1e-9:
        fail('start.head', f'must be a direction within +-{limit:.4g} rad, got {h0!r}')
    t0 = start.get('time', 0.0)
    t0 = float(t0) if is_number(t0) else 0.0
    world = World({'position': float(p0), 'head': float(h0), 'speed': 0.0},
                  {'position': t0, 'head': t0})
    return RobotDomain(world, values, bound, math.radians(float(rate)), strategy,
                       None if route is None else dict(route), limit)


def state(task: Mapping, domain: RobotDomain, fail) -> RobotStep:
    """Return the task's state object from ``requires``, ``segment``, ``do`` and ``repeat``."""
    requires = task.get('requires', {})
    if not isinstance(requires, Mapping):
        fail('requires', 'must map head and/or position to the states the step needs')
    for key in requires:
        if key not in ('head', 'position'):
            fail(f'requires.{key}', 'unknown resource (known: head, position)')
    head = requires.get('head')
    if head is not None and (not is_number(head) or abs(head) > domain.head_limit + 1e-9):
        fail('requires.head', f'must be a direction within +-{domain.head_limit:.4g} rad, '
                              f'got {head!r}')
    position = requires.get('position')
    if position is not None and (not is_number(position) or position < 0):
        fail('requires.position', f'must be a position >= 0 m, got {position!r}')
    segment = task.get('segment')
    if segment is not None and (isinstance(segment, bool) or not isinstance(segment, int)
                                or segment < 0):
        fail('segment', f'must be a route segment index >= 0, got {segment!r}')
    do = task.get('do')
    if do is not None:
        if not isinstance(do, Mapping):
            fail('do', "must be a mapping (the interpreter's instruction and parameters)")
        _plain(do, 'do', fail)
    spacing, start, linked = None, domain.initial_world.get('position'), None
    repeat = task.get('repeat')
    if isinstance(repeat, Mapping) and isinstance(repeat.get('while'), Mapping) and \
            isinstance(repeat['while'].get('loop'), str):
        linked = repeat['while']['loop']        # checked with the loop (loops.py)
    if isinstance(repeat, Mapping) and isinstance(repeat.get('when'), Mapping):
        change = repeat['when'].get('change')
        if isinstance(change, Mapping) and change.get('property') == 'position':
            spacing = repeat_property('position', change.get('by'), 'repeat.when.change', fail)
            if position is not None:
                fail('requires.position', 'a loop spaced by position sets its own positions')
            if 'from' in repeat:
                if not is_number(repeat['from']) or repeat['from'] < 0:
                    fail('repeat.from', f'must be a position >= 0 m, got {repeat["from"]!r}')
                start = float(repeat['from'])
    return RobotStep(str(task.get('name')), None if head is None else float(head),
                     None if position is None else float(position), spacing, float(start),
                     segment, None if do is None else dict(do), linked)
