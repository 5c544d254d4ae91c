"""The ``factory`` domain: the Forbin factory's two-handed robot and its lathe (6.4).

Resources: the robot's place (travel times of Table 6.4), two hands, the lathe's chuck, the
lathe hopper and the shelves. A task is one of a few actions at a place; its state object
checks the action's preconditions (MOVE fails when they cannot hold: e.g. putting a bit into
a full chuck) and applies its effects. The lathe run is a PO delay from ``push-button`` to
``get-product``; while it runs a restriction (problem file) keeps the chuck unchanged, so a
bit change waits for the end of the run. Bit plans are alternatives that evaporate (4.5).
"""

import math
from typing import Mapping, Optional

from bumpers_ros.schedule.domains.places import travel_table
from bumpers_ros.schedule.resources import Domain, StateObject, Transition, World

KEYS = ('distances', 'coordinates', 'hands', 'products')
TASK_KEYS = ('action', 'place', 'bit', 'product', 'keep')
ACTIONS = ('get-bit', 'put-bit', 'remove-bit', 'return-bit', 'check-bit', 'push-button',
           'get-product', 'put-product')


class FactoryStep(StateObject):
    """One robot action of the factory (preconditions and effects per ``action``)."""

    def __init__(self, action: str, place: Optional[str], item: Optional[str] = None,
                 keep: Optional[str] = None):
        super().__init__({'place': place} if place else {})
        self.action, self.place, self.item, self.keep = action, place, item, keep

    def _effect(self, world: World, domain):
        """Return (changes, hand used, chuck target) or None when the preconditions fail."""
        hands = domain.hands
        held = {h: world.get(h) for h in hands}
        free = [h for h in hands if held[h] is None]
        chuck = world.get('chuck')
        a, x = self.action, self.item
        if a == 'get-bit':
            return ({free[0]: ('bit', x)}, free[0], None) if free else None
        if a == 'put-bit':
            hand = next((h for h in hands if held[h] == ('bit', x)), None)
            if hand is None or chuck is not None:
                return None
            return {hand: None, 'chuck': x}, hand, x
        if a == 'remove-bit':
            if not free or chuck is None or chuck == self.keep:
                return None
            return {free[0]: ('bit', chuck), 'chuck': None}, free[0], 'empty'
        if a == 'return-bit':
            hand = next((h for h in hands if held[h] and held[h][0] == 'bit'
                         and held[h][1] != self.keep), None)
            return ({hand: None}, hand, None) if hand else None
        if a == 'check-bit':
            return ({}, None, None) if chuck == x else None
        if a == 'push-button':
            if chuck != x:
                return None
            return {'hopper': world.get('hopper') | {x}}, None, None
        if a == 'get-product':
            if not free or x not in world.get('hopper'):
                return None
            return {free[0]: ('product', x), 'hopper': world.get('hopper') - {x}}, free[0], None
        if a == 'put-product':
            hand = next((h for h in hands if held[h] == ('product', x)), None)
            if hand is None:
                return None
            shelves = dict(world.get('shelves'))
            shelves[x] = shelves.get(x, 0) + 1
            return {hand: None, 'shelves': tuple(sorted(shelves.items()))}, hand, None
        return None

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        effect = self._effect(world, domain)
        if effect is None:
            return None
        _, hand, chuck_target = effect
        here = world.get('place')
        there = self.place or here
        travel = domain.table.distance(here, there)
        wait = 0.0
        if chuck_target is not None:
            target = None if chuck_target == 'empty' else chuck_target
            found = world.filter_wait('chuck', target, time + travel)
            if found is None:
                return None
            wait = found
        plan = '' if there == here else f'move from {here} to {there}'
        if wait:
            plan = (plan + '; ' if plan else '') + f'wait {wait:g} for the chuck'
        return Transition(travel + wait, travel + wait, plan,
                          {'from': here, 'to': there, 'travel': travel, 'hand': hand})

    def optimistic(self, world: World, domain) -> float:
        if not self.place:
            return 0.0
        return domain.table.distance(world.get('place'), self.place)

    def update(self, world, start, end, transition, domain):
        changes, _, _ = self._effect(world, domain)
        if self.place:
            changes = {**changes, 'place': self.place}
        return world.evolve(changes)

    def describe(self) -> str:
        return f'({self.action} {self.item or ""}) at {self.place or "-"}'


class FactoryDomain(Domain):
    """The factory floor."""

    name = 'factory'

    def __init__(self, table, start: str, hands, chuck):
        values = {'place': start, 'chuck': chuck, 'hopper': frozenset(), 'shelves': ()}
        values.update({h: None for h in hands})
        super().__init__(World(values))
        self.table, self.hands = table, tuple(hands)

    def tour_time(self, world: World, time: float, tasks) -> float:
        """Nearest-neighbour tour through the tasks' places."""
        here, total = world.get('place'), 0.0
        left = [t.state.place or here for t in tasks]
        while left:
            k = min(range(len(left)), key=lambda i: self.table.distance(here, left[i]))
            total += self.table.distance(here, left[k])
            here = left.pop(k)
        return total

    def step_detail(self, task, record):
        """Return the Table 6.5 form of a step: ``(get (bit widget) hand1)``."""
        s = task.state
        hand = record.transition.detail.get('hand')
        what = f'(bit {s.item})' if s.action.endswith('bit') and s.item else (s.item or '')
        if s.action == 'remove-bit':
            what = '(bit)'
        return {'action': f'({s.action} {what}{" " + hand if hand else ""})'.replace('  ', ' '),
                'place': s.place or ''}

    def describe_world(self, world: World) -> str:
        hands = ', '.join(f'{h} = {world.get(h)}' for h in self.hands)
        return (f'robot at {world.get("place")}; {hands}; chuck = {world.get("chuck")}; '
                f'hopper = {sorted(world.get("hopper"))}; shelves = {world.get("shelves")}')


def build(doc: Mapping, start: Mapping, fail) -> FactoryDomain:
    """Return the domain from a problem document."""
    table = travel_table(doc, fail, direct=True)
    place = start.get('place')
    if not isinstance(place, str) or place not in table.index:
        fail('start.place', f'unknown place {place!r}')
    hands = doc.get('hands', ['hand1', 'hand2'])
    if not isinstance(hands, list) or not hands or not all(isinstance(h, str) for h in hands):
        fail('hands', 'must be a non-empty list of names')
    chuck = start.get('chuck')
    if chuck is not None and not isinstance(chuck, str):
        fail('start.chuck', 'must be a bit name or null (empty)')
    return FactoryDomain(table, place, hands, chuck)


def state(task: Mapping, domain: FactoryDomain, fail) -> FactoryStep:
    """Return the step of one task: action, place, bit or product."""
    action = task.get('action')
    if action not in ACTIONS:
        fail('action', f'must be one of {", ".join(ACTIONS)}, got {action!r}')
    place = task.get('place')
    if place is not None and place not in domain.table.index:
        fail('place', f'unknown place {place!r}')
    if place is None and action != 'check-bit':
        fail('place', f'{action} needs a place')
    item = task.get('bit', task.get('product'))
    if action not in ('remove-bit', 'return-bit') and not isinstance(item, str):
        fail('bit' if 'bit' in action else 'product', f'{action} needs one')
    return FactoryStep(action, place, item, task.get('keep'))


_ = math
