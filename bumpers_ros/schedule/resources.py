"""Resource physics, scheduler variables, time-stamps, interacting motors, restrictions, SOs.

Chapter 3 of the seed. A :class:`ResourcePhysics` answers MOVE (can the resource reach a
state?), DELAY (how long does it take?) and PLAN (how?) for one resource (Figure 3.2); its
scheduler variables carry VALUES, a DEFAULT and COORDINATION-STRATEGY (section 3.1.2). The
simulated world of a prefix is a :class:`World`: resource states, their time-stamps
(Table 3.2) and the restrictions in force (section 3.2.2). A :class:`StateObject` per task
holds the states the task requires and turns a world into a transition and a new world
(Figure 3.4); domains subclass it, the scheduler core never looks inside.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

INF = math.inf
STRATEGIES = ('highest+wait', 'lowest+wait', 'default', 'match-last', 'match-first',
              'match-best')


# --- scheduler variables (section 3.1.2) ------------------------------------------------

@dataclass(frozen=True)
class SchedulerVariable:
    """A ``?variable`` set during scheduling: discrete values or a continuous range."""

    name: str
    values: Tuple[Any, ...] = ()                   # discrete, lowest to highest
    continuous: Optional[Tuple[float, float]] = None
    default: Any = None
    strategy: Tuple[str, ...] = ('default',)

    def __post_init__(self):
        if not self.values and self.continuous is None:
            raise ValueError(f'{self.name}: VALUES needs discrete values or a continuous range')
        for name in self.strategy:
            if name not in STRATEGIES:
                raise ValueError(f'{self.name}: unknown coordination strategy {name!r} '
                                 f'(one of {", ".join(STRATEGIES)})')
        if self.default is None:
            object.__setattr__(self, 'default', self.highest)

    @property
    def lowest(self):
        """The lowest acceptable value."""
        return self.values[0] if self.values else self.continuous[0]

    @property
    def highest(self):
        """The highest acceptable value."""
        return self.values[-1] if self.values else self.continuous[1]

    def choose(self, delay_of: Callable[[Any], float], target: float) -> Tuple[Any, float]:
        """Pick a value by the coordination strategies, tried in order (section 3.1.2).

        ``delay_of(value)`` is this resource's delay with that value (``inf`` when the value
        cannot be used); ``target`` is when the other resources reach their states. A match
        strategy that finds no value falls through to the next strategy, as in Figure 3.3's
        ``(COORDINATION-STRATEGY match-first highest+wait)``.
        """
        for name in self.strategy:
            value = self._apply(name, delay_of, target)
            if value is not None and math.isfinite(delay_of(value)):
                return value, delay_of(value)
        value = self.default
        return value, delay_of(value)

    def _apply(self, name: str, delay_of: Callable[[Any], float], target: float):
        if name in ('highest+wait', 'lowest+wait'):    # the highest / lowest usable value
            usable = [v for v in (self.values or self.continuous)
                      if math.isfinite(delay_of(v))]
            if not usable:
                return None
            return usable[-1] if name == 'highest+wait' else usable[0]
        if name == 'default':
            return self.default
        candidates = self._candidates(delay_of, target)
        scored = [(delay_of(v), v) for v in candidates]
        scored = [(d, v) for d, v in scored if math.isfinite(d)]
        if name == 'match-last':            # not before the others: smallest delay >= target
            late = [(d, v) for d, v in scored if d >= target - 1e-9]
            return min(late, key=lambda dv: dv[0])[1] if late else None
        if name == 'match-first':           # not after the others: largest delay <= target
            early = [(d, v) for d, v in scored if d <= target + 1e-9]
            return max(early, key=lambda dv: dv[0])[1] if early else None
        return min(scored, key=lambda dv: abs(dv[0] - target))[1] if scored else None

    def _candidates(self, delay_of: Callable[[Any], float], target: float) -> List[Any]:
        if self.values:
            return list(self.values)
        lo, hi = self.continuous
        # Delay is monotone in a rate-like variable: bisect for the value that meets target.
        d_lo, d_hi = delay_of(lo), delay_of(hi)
        candidates = [lo, hi]
        if math.isfinite(d_lo) and math.isfinite(d_hi) and min(d_lo, d_hi) <= target \
                <= max(d_lo, d_hi):
            a, b = lo, hi
            for _ in range(60):
                mid = 0.5 * (a + b)
                if (delay_of(mid) - target) * (d_lo - target) > 0:
                    a = mid
                else:
                    b = mid
            candidates += [a, b]
        return candidates


# --- resource physics (Figure 3.2) ------------------------------------------------------

@dataclass
class ResourcePhysics:
    """MOVE / DELAY / PLAN for one resource; functions of (s2, s1, time, variables)."""

    name: str
    move: Callable[..., bool] = lambda s2, s1, time, **v: True
    delay: Callable[..., float] = lambda s2, s1, time, **v: 0.0
    plan: Callable[..., Any] = lambda s2, s1, time, **v: None
    variables: Tuple[SchedulerVariable, ...] = ()
    together: float = 1.0          # speed factor while other motors run (Table 3.1)

    def transition(self, s2, s1, time: float, target: float = 0.0,
                   behaviours: Sequence[Any] = ()) -> Optional[Tuple[float, Any, dict]]:
        """(delay, plan, variable values) for s1 -> s2, or None when MOVE says no."""
        if not self.move(s2, s1, time, behaviours=behaviours):
            return None
        chosen: Dict[str, Any] = {}
        for var in self.variables:
            def delay_of(value, var=var):
                return self.delay(s2, s1, time, behaviours=behaviours,
                                  **{**chosen, var.name: value})
            chosen[var.name], _ = var.choose(delay_of, target)
        d = self.delay(s2, s1, time, behaviours=behaviours, **chosen)
        if not math.isfinite(d):
            return None
        return d, self.plan(s2, s1, time, behaviours=behaviours, **chosen), chosen


def interacting_delays(demands: Sequence[Tuple[float, float, float]]) -> List[float]:
    """Finish times of motors sharing power: (amount, speed alone, speed together) each.

    Section 3.2.1, Table 3.1: while two or more motors run each goes at its "together" speed,
    the last one alone at its full speed. Drive 10 ft (2.5 / 2 ft/s) and head 40 degrees
    (3 / 2 deg/s) finish at 5 s and 15 s.
    """
    left = [float(a) for a, _, _ in demands]
    finish = [0.0] * len(demands)
    running = [k for k, a in enumerate(left) if a > 0]
    now = 0.0
    while running:
        together = len(running) > 1
        speed = {k: demands[k][2] if together else demands[k][1] for k in running}
        step = min(left[k] / speed[k] for k in running)
        now += step
        for k in list(running):
            left[k] -= speed[k] * step
            if left[k] <= 1e-9:
                finish[k] = now
                running.remove(k)
    return finish


# --- restrictions (section 3.2.2) -------------------------------------------------------

@dataclass(frozen=True)
class Restriction:
    """SO-RESTRICTION: trigger, property, action (filter or behaviour) and release."""

    name: str
    property: str
    action: str                          # 'filter' | 'behaviour'
    rule: Any                            # filter: 'unchanged' | {'not_in'|'in'|'equals': ...}
    trigger: Optional[Tuple[str, str, float]] = None  # ('if-scheduled'|'may-start', task, d)
    release: Optional[Tuple[str, Any]] = None         # ('task', name) | ('rel-time'|'abs-time', t)

    def allows(self, current, target) -> bool:
        """Return the filter test for a property going from ``current`` to ``target``."""
        if self.action != 'filter':
            return True
        rule = self.rule
        if rule == 'unchanged':
            return target == current
        if isinstance(rule, Mapping):
            if 'not_in' in rule:
                return target not in rule['not_in']
            if 'in' in rule:
                return target in rule['in']
            if 'equals' in rule:
                return target == rule['equals']
        return True


@dataclass(frozen=True)
class ActiveRestriction:
    """A restriction in force from ``since`` until ``until`` (inf: until its release task)."""

    restriction: Restriction
    since: float
    until: float = INF


# --- the simulated world ----------------------------------------------------------------

@dataclass(frozen=True)
class World:
    """Resource states, their time-stamps and active restrictions at one point of a prefix.

    Immutable: :meth:`evolve` copies only the small mappings (copy-on-write prefixes).
    """

    values: Mapping[str, Any]
    stamps: Mapping[str, float] = field(default_factory=dict)
    restrictions: Tuple[ActiveRestriction, ...] = ()

    def get(self, prop: str, default=None):
        """Return the state of one property."""
        return self.values.get(prop, default)

    def stamp(self, prop: str, default: float = 0.0) -> float:
        """Return the time-stamp: when the property's state was last required (Table 3.2)."""
        return self.stamps.get(prop, default)

    def evolve(self, values: Optional[Mapping[str, Any]] = None,
               stamps: Optional[Mapping[str, float]] = None,
               restrictions: Optional[Iterable[ActiveRestriction]] = None) -> 'World':
        """Return a new world with some properties, stamps or the restriction list replaced."""
        return World({**self.values, **(values or {})}, {**self.stamps, **(stamps or {})},
                     self.restrictions if restrictions is None else tuple(restrictions))

    def active(self, prop: str, time: float) -> List[ActiveRestriction]:
        """Restrictions on ``prop`` in force at ``time``."""
        return [a for a in self.restrictions
                if a.restriction.property == prop and a.since <= time < a.until]

    def behaviours(self, prop: str, time: float) -> List[Any]:
        """Behaviour-modifier actions in force on ``prop`` (passed to transition functions)."""
        return [a.restriction.rule for a in self.active(prop, time)
                if a.restriction.action == 'behaviour']

    def filter_wait(self, prop: str, target, time: float) -> Optional[float]:
        """Extra wait before ``prop`` may become ``target``: 0, a wait, or None (never).

        A filter released at a known time makes the transition wait for it ("it would wait
        until the restriction had expired"); one released by a task forbids it for now.
        """
        wait = 0.0
        for a in self.active(prop, time):
            if not a.restriction.allows(self.values.get(prop), target):
                if not math.isfinite(a.until):
                    return None
                wait = max(wait, a.until - time)
        return wait

    def expire(self, time: float) -> 'World':
        """Drop restrictions whose time release has passed."""
        kept = tuple(a for a in self.restrictions if a.until > time)
        return self if len(kept) == len(self.restrictions) else self.evolve(restrictions=kept)


# --- state objects (Figure 3.4) ---------------------------------------------------------

@dataclass
class Transition:
    """A state transition into a task's required state: delay interval and the plan."""

    lower: float
    upper: float
    plan: str = ''
    detail: Dict[str, Any] = field(default_factory=dict)


class StateObject:
    """The state a task requires, and how to get there and what follows (Figure 3.4).

    ``requires`` maps property -> state. The default implementation moves each property with
    the domain's :class:`ResourcePhysics` (in parallel, less the time-stamp credit) and sets
    it; domains override :meth:`delay`, :meth:`update` and :meth:`optimistic`.
    """

    def __init__(self, requires: Optional[Mapping[str, Any]] = None):
        self.requires = dict(requires or {})

    def move(self, world: World, time: float, domain) -> bool:
        """Tell whether the required state is reachable from ``world`` at ``time``."""
        return self.delay(world, time, domain) is not None

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        """Return the transition from ``world`` into the required state, or None if impossible.

        The resources move in parallel (sections 3.2.1, 3.1.2): those without scheduler
        variables first, so that a variable's match strategy can aim at the time the others
        reach their states; motors that share power (``together`` < 1) are re-timed as in
        Table 3.1; each delay is reduced by its time-stamp credit (Table 3.2) and lengthened
        by any filter restriction's wait (3.2.2).
        """
        moves = []
        for prop, target in self.requires.items():
            current = world.get(prop)
            if current == target:
                continue
            physics = domain.physics.get(prop)
            if physics is None:
                return None               # no physics: only a task can change it
            wait = world.filter_wait(prop, target, time)
            if wait is None:
                return None
            credit = max(0.0, time - world.stamp(prop, time))
            moves.append((prop, current, target, physics, wait, credit))
        moves.sort(key=lambda m: bool(m[3].variables))
        raw: Dict[str, float] = {}
        plans, detail, reached = [], {}, 0.0
        for prop, current, target, physics, wait, credit in moves:
            found = physics.transition(target, current, time + wait,
                                       target=max(0.0, reached - wait + credit),
                                       behaviours=world.behaviours(prop, time))
            if found is None:
                return None
            d, plan, chosen = found
            raw[prop] = d
            reached = max(reached, wait + max(0.0, d - credit))
            plans.append(plan or f'{prop}: {current} -> {target}')
            detail.update(chosen)
        shared = [m for m in moves if m[3].together < 1.0 and raw[m[0]] > 0]
        if len(shared) > 1:
            finish = interacting_delays([(raw[m[0]], 1.0, m[3].together) for m in shared])
            raw.update({m[0]: f for m, f in zip(shared, finish)})
            detail['interacting'] = {m[0]: round(f, 6) for m, f in zip(shared, finish)}
        worst = max((wait + max(0.0, raw[prop] - credit)
                     for prop, _, _, _, wait, credit in moves), default=0.0)
        return Transition(worst, worst, '; '.join(str(p) for p in plans), detail)

    def optimistic(self, world: World, domain) -> float:
        """Return a lower bound on the delay from ``world`` (used to detect dead ends early)."""
        found = self.delay(world, -INF, domain)
        return 0.0 if found is None else found.lower

    def update(self, world: World, start: float, end: float, transition: Transition,
               domain) -> World:
        """Return the world after the task: required states set and time-stamped at ``end``."""
        return world.evolve(self.requires, {p: end for p in self.requires})

    def describe(self) -> str:
        """Return the STATE OBJECT block of a trace."""
        return ', '.join(f'{p} = {v}' for p, v in self.requires.items()) or '(no state)'


def is_number(v) -> bool:
    """Tell whether a value read from a problem file is a finite int or float (not a bool)."""
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


class Domain:
    """A problem's physics: initial world, resource physics, domain score and reports."""

    name = 'generic'

    def __init__(self, world: World, physics: Optional[Mapping[str, ResourcePhysics]] = None):
        self.initial_world = world
        self.physics = dict(physics or {})

    def optimistic_delays(self, world: World, tasks: Sequence[Any]) -> List[float]:
        """Lower bounds on the transition into each task (vectorized by fast domains)."""
        return [t.state.optimistic(world, self) for t in tasks]

    def transitions(self, world: World, time: float, tasks: Sequence[Any]) \
            -> List[Optional[Transition]]:
        """Return the transition into each task's state (vectorized by fast domains)."""
        return [t.state.delay(world, time, self) for t in tasks]

    def score(self, world: World, task) -> float:
        """Domain-specific score of doing ``task`` next (Figure 6.1's domain term)."""
        return task.utility

    def describe_world(self, world: World) -> str:
        """One line of the world for traces."""
        return ', '.join(f'{k} = {v}' for k, v in world.values.items())
