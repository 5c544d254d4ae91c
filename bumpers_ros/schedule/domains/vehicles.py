"""The ``vehicles`` domain: errands on foot or by car, loads slow the walker (6.3.1).

Resources: the robot's place and its possessions. Driving needs the vehicle among the
possessions (and no ``walk`` behaviour restriction in force on it, e.g. while the car is in
the shop); walking goes at the walking speed less ``load_slowdown`` per carried load. A task
is a visit to a place that may take (``gets``) or leave (``gives``) possessions; it can only
give what the robot holds (MOVE fails otherwise). Travel time = distance / speed x time_unit.
"""

import math
from typing import Mapping, Optional

from bumpers_ros.schedule.domains.places import travel_table
from bumpers_ros.schedule.resources import Domain, StateObject, Transition, World

KEYS = ('coordinates', 'distances', 'walking_speed', 'driving_speed', 'load_slowdown',
        'loads', 'vehicle', 'minimum_speed', 'time_unit', 'units')
TASK_KEYS = ('place', 'gets', 'gives')


class Errand(StateObject):
    """so:places: be at ``place``; afterwards hold ``gets`` and no longer ``gives``."""

    def __init__(self, place: str, gets=(), gives=()):
        super().__init__({'place': place})
        self.place, self.gets, self.gives = place, frozenset(gets), frozenset(gives)

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        held = world.get('possessions')
        if not self.gives <= held:
            return None
        here = world.get('place')
        d = domain.table.distance(here, self.place)
        speed, mode = domain.speed(world, time)
        t = d / speed * domain.time_unit
        plan = '' if here == self.place else \
            f'move robot from location {here} to {self.place} at {speed:g} {domain.units}'
        return Transition(t, t, plan, {'from': here, 'to': self.place, 'distance': d,
                                       'speed': speed, 'mode': mode})

    def optimistic(self, world: World, domain) -> float:
        d = domain.table.distance(world.get('place'), self.place)
        return d / domain.fastest * domain.time_unit

    def update(self, world, start, end, transition, domain):
        held = (world.get('possessions') - self.gives) | self.gets
        return world.evolve({'place': self.place, 'possessions': held},
                            {'place': end, 'possessions': end})

    def describe(self) -> str:
        return (f'The robot-loc is in state: {self.place}; gets {sorted(self.gets)}, '
                f'gives {sorted(self.gives)}')


class VehiclesDomain(Domain):
    """Walking and driving between places."""

    name = 'vehicles'

    def __init__(self, table, start: str, possessions, walking, driving, slowdown, loads,
                 vehicle, minimum, time_unit, units):
        super().__init__(World({'place': start, 'possessions': frozenset(possessions)}))
        self.table, self.walking, self.driving = table, walking, driving
        self.slowdown, self.loads, self.vehicle = slowdown, frozenset(loads), vehicle
        self.minimum, self.time_unit, self.units = minimum, time_unit, units
        self.fastest = max(walking, driving)

    def speed(self, world: World, time: float):
        """(speed, 'drive' | 'walk') for the robot's possessions and restrictions."""
        held = world.get('possessions')
        walk_only = any(b == 'walk' for b in world.behaviours(self.vehicle, time))
        if self.vehicle in held and not walk_only:
            return self.driving, 'drive'
        carried = len(held & self.loads)
        return max(self.minimum, self.walking - self.slowdown * carried), 'walk'

    def tour_time(self, world: World, time: float, tasks) -> float:
        """Nearest-neighbour tour at the current speed (the RTT's rough estimate, 6.3.1)."""
        here = world.get('place')
        speed, _ = self.speed(world, time)
        left = [t.state.place for t in tasks]
        total = 0.0
        while left:
            k = min(range(len(left)), key=lambda i: self.table.distance(here, left[i]))
            total += self.table.distance(here, left[k]) / speed * self.time_unit
            here = left.pop(k)
        return total

    def describe_world(self, world: World) -> str:
        speed, _ = self.speed(world, math.inf)
        return (f'The speed is in state: {speed:g}; The robot-loc is in state: '
                f'{world.get("place")}; The possessions is in state: '
                f'{sorted(world.get("possessions"))}')


def build(doc: Mapping, start: Mapping, fail) -> VehiclesDomain:
    """Return the domain from a problem document."""
    table = travel_table(doc, fail, direct=True)

    def positive(key, default):
        v = doc.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or \
                not math.isfinite(v):
            fail(key, f'must be a positive number, got {v!r}')
        return float(v)
    place = start.get('place')
    if not isinstance(place, str) or place not in table.index:
        fail('start.place', f'unknown place {place!r}')
    held = start.get('possessions', [])
    if not isinstance(held, list) or not all(isinstance(h, str) for h in held):
        fail('start.possessions', 'must be a list of names')
    loads = doc.get('loads', [])
    if not isinstance(loads, list) or not all(isinstance(x, str) for x in loads):
        fail('loads', 'must be a list of names')
    slowdown = doc.get('load_slowdown', 0.0)
    if isinstance(slowdown, bool) or not isinstance(slowdown, (int, float)) or slowdown < 0:
        fail('load_slowdown', f'must be a number >= 0, got {slowdown!r}')
    unknown = set(start) - {'place', 'possessions', 'time'}
    if unknown:
        fail(f'start.{sorted(unknown)[0]}', 'unknown key (allowed: place, possessions, time)')
    return VehiclesDomain(table, place, held, positive('walking_speed', 5.0),
                          positive('driving_speed', 30.0), float(slowdown), loads,
                          str(doc.get('vehicle', 'car')), positive('minimum_speed', 1.0),
                          positive('time_unit', 1.0), str(doc.get('units', '')))


def state(task: Mapping, domain: VehiclesDomain, fail) -> Errand:
    """Return an errand: place, possessions it gets and gives."""
    place = task.get('place')
    if not isinstance(place, str) or place not in domain.table.index:
        fail('place', f'unknown place {place!r}')
    lists = {}
    for key in ('gets', 'gives'):
        v = task.get(key, [])
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            fail(key, 'must be a list of names')
        lists[key] = v
    return Errand(place, lists['gets'], lists['gives'])
