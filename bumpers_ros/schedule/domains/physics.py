"""The ``physics`` domain: resources declared in the file by RESOURCE-PHYSICS (Figure 3.2).

Each resource under ``physics:`` is a motor-like property with MOVE (its ``range``), DELAY
(``|s2 - s1| / rate`` for ``kind: linear``, a fixed ``delay`` for ``kind: switch``) and PLAN
(a printed command); ``rate`` may be a scheduler variable (``'?drive-speed'``) with VALUES,
DEFAULT and COORDINATION-STRATEGY (section 3.1.2), shared by every task whose state needs
that resource. ``together`` is the rate while other motors run too (Table 3.1). A task
``requires`` states of some resources; the default state object of ``resources.py`` moves
them in parallel with time-stamps (Table 3.2). A behaviour restriction ``{max_rate: r}``
(section 3.2.2, "low gear") is passed to the delay and rules out faster values. This is the
form the plan instantiator's robot problems take (docs/instantiator.md).
"""

import math
from typing import Any, Mapping

from bumpers_ros.schedule.resources import Domain, is_number, ResourcePhysics, \
    SchedulerVariable, StateObject, STRATEGIES, World

KEYS = ('physics',)
TASK_KEYS = ('requires',)
RESOURCE_KEYS = ('kind', 'rate', 'together', 'delay', 'range', 'values', 'variables', 'units')
VARIABLE_KEYS = ('values', 'continuous', 'default', 'strategy')
INF = math.inf


def _max_rate(behaviours) -> float:
    """Return the lowest ``max_rate`` of the behaviour restrictions in force."""
    caps = [float(b['max_rate']) for b in behaviours
            if isinstance(b, Mapping) and 'max_rate' in b]
    return min(caps, default=INF)


def linear_physics(name: str, rate: Any, units: str, low: float, high: float,
                   variables=(), together: float = 1.0) -> ResourcePhysics:
    """Return Figure 3.3's physics: moved at ``rate`` units/s (a number or a ``?variable``)."""
    def rate_of(v):
        return v[rate] if isinstance(rate, str) else rate

    def move(s2, s1, time, **v):
        return is_number(s2) and low <= s2 <= high

    def delay(s2, s1, time, behaviours=(), **v):
        r = rate_of(v)
        if not is_number(r) or r <= 0 or r > _max_rate(behaviours) + 1e-12:
            return INF
        return abs(float(s2) - float(s1)) / r

    def plan(s2, s1, time, behaviours=(), **v):
        speed = f'(set {name}-speed {rate_of(v):g}{units}/s) ' if isinstance(rate, str) else ''
        return f'{speed}(move {name} {s1:g} -> {s2:g}{units})'
    return ResourcePhysics(name, move, delay, plan, tuple(variables), together)


def switch_physics(name: str, seconds: float, values) -> ResourcePhysics:
    """Return a discrete resource's physics: any listed state reached in a fixed time."""
    def move(s2, s1, time, **v):
        return not values or s2 in values
    return ResourcePhysics(name, move, lambda s2, s1, time, **v: seconds,
                           lambda s2, s1, time, **v: f'(set {name} {s2})')


class PhysicsDomain(Domain):
    """Resources moved by their declared physics; tasks need states of them."""

    name = 'physics'

    def tour_time(self, world: World, time: float, tasks) -> float:
        """Nearest-neighbour chain of state transitions through the tasks (RTT, 4.7.2)."""
        total, left = 0.0, list(tasks)
        while left:
            found = [(t.state.delay(world, time + total, self), k) for k, t in enumerate(left)]
            found = [(tr.lower, k) for tr, k in found if tr is not None]
            if not found:               # the rest cannot be reached from here: not counted
                return total
            d, k = min(found)
            task = left.pop(k)
            total += d
            world = task.state.update(world, time, time + total, None, self)
        return total

    def describe_world(self, world: World) -> str:
        return '; '.join(f'The {k} is in state: {v}' for k, v in world.values.items())


def _variable(name, spec, where, fail) -> SchedulerVariable:
    if not isinstance(name, str) or not name.startswith('?'):
        fail(where, f'a scheduler variable is named ?name, got {name!r}')
    if not isinstance(spec, Mapping):
        fail(f'{where}.{name}', 'must be a mapping with values or continuous')
    for key in spec:
        if key not in VARIABLE_KEYS:
            fail(f'{where}.{name}.{key}', f'unknown key (allowed: {", ".join(VARIABLE_KEYS)})')
    values, continuous = spec.get('values'), spec.get('continuous')
    if (values is None) == (continuous is None):
        fail(f'{where}.{name}', 'give exactly one of values (discrete) or continuous [lo, hi]')
    if values is not None and (not isinstance(values, list) or not values
                               or not all(is_number(x) for x in values)
                               or values != sorted(values)):
        fail(f'{where}.{name}.values', 'must be numbers listed from lowest to highest')
    if continuous is not None and (not isinstance(continuous, list) or len(continuous) != 2
                                   or not all(is_number(x) for x in continuous)
                                   or continuous[0] > continuous[1]):
        fail(f'{where}.{name}.continuous', 'must be [lowest, highest]')
    strategy = spec.get('strategy', ['default'])
    if isinstance(strategy, str):
        strategy = [strategy]
    if not isinstance(strategy, list) or not strategy or \
            any(s not in STRATEGIES for s in strategy):
        fail(f'{where}.{name}.strategy', f'must list strategies from {", ".join(STRATEGIES)}')
    default = spec.get('default')
    if default is not None and not is_number(default):
        fail(f'{where}.{name}.default', f'must be a number, got {default!r}')
    return SchedulerVariable(name, tuple(float(x) for x in values or ()),
                             tuple(float(x) for x in continuous) if continuous else None,
                             None if default is None else float(default), tuple(strategy))


def _resource(name, spec, fail) -> ResourcePhysics:
    where = f'physics.{name}'
    if not isinstance(spec, Mapping):
        fail(where, 'must be a mapping (kind, rate, ...)')
    for key in spec:
        if key not in RESOURCE_KEYS:
            fail(f'{where}.{key}', f'unknown key (allowed: {", ".join(RESOURCE_KEYS)})')
    kind = spec.get('kind', 'linear')
    if kind == 'switch':
        seconds = spec.get('delay', 0.0)
        if not is_number(seconds) or seconds < 0:
            fail(f'{where}.delay', f'must be a number of seconds >= 0, got {seconds!r}')
        values = spec.get('values', [])
        if not isinstance(values, list):
            fail(f'{where}.values', 'must be a list of states')
        return switch_physics(name, float(seconds), values)
    if kind != 'linear':
        fail(f'{where}.kind', f"must be 'linear' or 'switch', got {kind!r}")
    variables = [_variable(v, s, f'{where}.variables', fail)
                 for v, s in (spec.get('variables') or {}).items()]
    rate = spec.get('rate')
    if isinstance(rate, str):
        if rate not in {v.name for v in variables}:
            fail(f'{where}.rate', f'{rate!r} is not one of its variables')
    elif not is_number(rate) or rate <= 0:
        fail(f'{where}.rate', f'must be a positive number or a ?variable, got {rate!r}')
    together = spec.get('together')
    factor = 1.0
    if together is not None:
        if isinstance(rate, str) or not is_number(together) or not 0 < together <= rate:
            fail(f'{where}.together', 'must be a rate in (0, rate] of a fixed-rate resource')
        factor = float(together) / float(rate)
    bounds = spec.get('range', [-INF, INF])
    if not isinstance(bounds, list) or len(bounds) != 2 or \
            not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds):
        fail(f'{where}.range', 'must be [lowest, highest] state')
    return linear_physics(name, rate, str(spec.get('units', '')), float(bounds[0]),
                          float(bounds[1]), variables, factor)


def build(doc: Mapping, start: Mapping, fail) -> PhysicsDomain:
    """Return the domain: ``physics`` resources and their initial states under ``start``."""
    specs = doc.get('physics')
    if not isinstance(specs, Mapping) or not specs:
        fail('physics', 'must map each resource to its physics (kind, rate, ...)')
    physics = {str(name): _resource(name, spec, fail) for name, spec in specs.items()}
    values = {}
    for key, value in start.items():
        if key == 'time':
            continue
        if key not in physics:
            fail(f'start.{key}', f'not a resource of physics (known: {", ".join(physics)})')
        if not physics[key].move(value, None, 0.0):
            fail(f'start.{key}', f'state {value!r} is out of its range')
        values[key] = value
    missing = [p for p in physics if p not in values]
    if missing:
        fail(f'start.{missing[0]}', 'every resource needs its initial state')
    t0 = start.get('time', 0.0)
    t0 = float(t0) if is_number(t0) else 0.0
    return PhysicsDomain(World(values, {p: t0 for p in values}), physics)


def state(task: Mapping, domain: PhysicsDomain, fail) -> StateObject:
    """Return the task's state object: the resource states it ``requires``."""
    requires = task.get('requires', {})
    if not isinstance(requires, Mapping):
        fail('requires', 'must map resources to the states the task needs')
    for prop, value in requires.items():
        physics = domain.physics.get(prop)
        if physics is None:
            fail(f'requires.{prop}', f'unknown resource (known: {", ".join(domain.physics)})')
        if not physics.move(value, None, 0.0):
            fail(f'requires.{prop}', f'state {value!r} is out of its range')
    return StateObject(requires)
