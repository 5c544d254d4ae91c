"""The ``workcell`` domain: a one-handed robot among workstations with counters (5.1, 5.3).

The widget painting factory of Figure 5.1: the robot travels between places (coordinates
or a distance table, as the ``places`` domain), holds one item in its hand, and machines
keep counters (the painter's paint level). A task needs the robot at its place and its hand
holding ``hand[0]``; it leaves the hand holding ``hand[1]`` and adds ``change`` to
counters, which must stay inside their ranges ("no transition path can be found ... while
the robot is holding onto a widget", footnote 2 of chapter 5).
"""

from typing import Any, Dict, Mapping, Optional

from bumpers_ros.schedule.domains.physics import PhysicsDomain
from bumpers_ros.schedule.domains.places import travel_table
from bumpers_ros.schedule.resources import is_number, StateObject, Transition, World

KEYS = ('coordinates', 'distances', 'speed', 'counters')
TASK_KEYS = ('place', 'hand', 'change')


class WorkcellStep(StateObject):
    """Robot at ``place``, hand ``needs`` -> ``gives``, counters changed by ``change``."""

    def __init__(self, place: str, needs: Optional[str], gives: Optional[str],
                 change: Mapping[str, int]):
        super().__init__({'place': place})
        self.place, self.needs, self.gives, self.change = place, needs, gives, dict(change)

    def _legal(self, world: World, domain) -> bool:
        if self.needs is not None and world.get('hand') != self.needs:
            return False
        for name, d in self.change.items():
            lo, hi = domain.counters[name]
            if not lo <= world.get(name) + d <= hi:
                return False
        return True

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        if not self._legal(world, domain):
            return None
        here = world.get('place')
        d = domain.table.distance(here, self.place)
        t = d / domain.speed
        plan = '' if here == self.place else f'(go {here} -> {self.place})'
        return Transition(t, t, plan, {'from': here, 'to': self.place, 'distance': d})

    def optimistic(self, world: World, domain) -> float:
        return domain.table.distance(world.get('place'), self.place) / domain.speed

    def update(self, world, start, end, transition, domain):
        values: Dict[str, Any] = {'place': self.place}
        if self.gives is not None:
            values['hand'] = self.gives
        for name, d in self.change.items():
            values[name] = world.get(name) + d
        return world.evolve(values, {'place': end})

    def describe(self) -> str:
        return f'at {self.place}, hand {self.needs} -> {self.gives}, {self.change}'


class WorkcellDomain(PhysicsDomain):
    """Travel between places, one hand, machine counters."""

    name = 'workcell'

    def __init__(self, table, world: World, speed: float, counters):
        super().__init__(world, {})
        self.table, self.speed, self.counters = table, speed, counters

    def step_detail(self, task, record) -> Dict[str, Any]:
        """Figure 5.8's columns: position, counters and hand after the step."""
        s = task.state
        out: Dict[str, Any] = {'place': s.place}
        if s.gives is not None:
            out['hand'] = s.gives
        if s.change:
            out['change'] = dict(s.change)
        return out

    def describe_world(self, world: World) -> str:
        return ', '.join(f'{k} = {v}' for k, v in world.values.items())


def build(doc: Mapping, start: Mapping, fail) -> WorkcellDomain:
    """Return the domain: places, speed, counters and the start (place, hand, counters)."""
    table = travel_table(doc, fail)
    speed = doc.get('speed', 1.0)
    if not is_number(speed) or speed <= 0:
        fail('speed', f'must be a positive number, got {speed!r}')
    counters = {}
    for name, rng in (doc.get('counters') or {}).items():
        if not isinstance(rng, list) or len(rng) != 2 or not all(
                isinstance(v, int) and not isinstance(v, bool) for v in rng) or rng[0] > rng[1]:
            fail(f'counters.{name}', f'must be [lowest, highest] whole numbers, got {rng!r}')
        counters[str(name)] = (rng[0], rng[1])
    place = start.get('place')
    if place not in table.index:
        fail('start.place', f'unknown place {place!r}')
    values: Dict[str, Any] = {'place': place, 'hand': start.get('hand', 'empty')}
    for key, value in start.items():
        if key in ('time', 'place', 'hand'):
            continue
        if key not in counters:
            fail(f'start.{key}', f'not a counter (known: {", ".join(counters) or "none"})')
        if not isinstance(value, int) or not counters[key][0] <= value <= counters[key][1]:
            fail(f'start.{key}', f'must be a whole number in {list(counters[key])}')
        values[key] = value
    for name in counters:
        values.setdefault(name, counters[name][0])
    t0 = start.get('time', 0.0)
    t0 = float(t0) if is_number(t0) else 0.0
    return WorkcellDomain(table, World(values, {'place': t0}), float(speed), counters)


def state(task: Mapping, domain: WorkcellDomain, fail) -> WorkcellStep:
    """Return the task's state object."""
    place = task.get('place', task.get('name'))
    if place not in domain.table.index:
        fail('place', f'unknown place {place!r}')
    hand = task.get('hand', [None, None])
    if not isinstance(hand, list) or len(hand) != 2 or \
            not all(h is None or isinstance(h, str) for h in hand):
        fail('hand', 'must be [holding before, holding after] (null: any / unchanged)')
    change = task.get('change', {})
    if not isinstance(change, Mapping):
        fail('change', 'must map counters to whole-number changes')
    for name, d in change.items():
        if name not in domain.counters:
            fail(f'change.{name}', f'unknown counter (known: {", ".join(domain.counters)})')
        if isinstance(d, bool) or not isinstance(d, int):
            fail(f'change.{name}', f'must be a whole number, got {d!r}')
    return WorkcellStep(place, hand[0], hand[1], change)
