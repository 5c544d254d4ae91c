"""The ``places`` domain: errands and workstations on coordinates or a distance table (6.2).

One resource, the robot's place; every task is a visit to one place. Travel time is distance
over ``speed``; a distance table is closed under shortest paths (the robot may pass through
other places), coordinates use straight lines. The domain answers transition delays for many
tasks at once (numpy), which keeps an expansion of a 1000-station problem cheap.
"""

import math
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

from bumpers_ros.schedule.resources import Domain, is_number, StateObject, Transition, World

KEYS = ('coordinates', 'distances', 'speed')
TASK_KEYS = ('place',)


class TravelTable:
    """Shortest travel distances between named places."""

    def __init__(self, names: Sequence[str], matrix: np.ndarray):
        self.names = list(names)
        self.index = {n: k for k, n in enumerate(self.names)}
        self.matrix = matrix

    @classmethod
    def from_coordinates(cls, coordinates: Mapping[str, Sequence[float]]) -> 'TravelTable':
        """Straight-line distances between points."""
        names = list(coordinates)
        xy = np.array([[float(v) for v in coordinates[n]] for n in names], dtype=float)
        diff = xy[:, None, :] - xy[None, :, :]
        return cls(names, np.sqrt((diff ** 2).sum(axis=2)))

    @classmethod
    def from_distances(cls, table: Mapping[str, Mapping[str, float]],
                       direct: bool = False) -> 'TravelTable':
        """Return a (possibly one-sided) table, made symmetric and closed by Floyd-Warshall.

        With ``direct`` the given entries stay as they are (travel takes the direct road
        even where a detour through other places is shorter); only missing pairs are
        filled with shortest paths.
        """
        names = list(dict.fromkeys(list(table) + [b for row in table.values() for b in row]))
        index = {n: k for k, n in enumerate(names)}
        m = np.full((len(names), len(names)), math.inf)
        np.fill_diagonal(m, 0.0)
        for a, row in table.items():
            for b, d in row.items():
                i, j = index[a], index[b]
                m[i, j] = min(m[i, j], float(d))
                m[j, i] = min(m[j, i], float(d))
        given = np.isfinite(m)
        closed = m
        for k in range(len(names)):
            closed = np.minimum(closed, closed[:, k:k + 1] + closed[k:k + 1, :])
        return cls(names, np.where(given, m, closed) if direct else closed)

    def distance(self, a: str, b: str) -> float:
        """Shortest distance from a to b."""
        return float(self.matrix[self.index[a], self.index[b]])

    def unreachable(self) -> List[str]:
        """Pairs that no path connects."""
        bad = np.argwhere(~np.isfinite(self.matrix))
        return [f'{self.names[i]} - {self.names[j]}' for i, j in bad if i < j]


class PlaceVisit(StateObject):
    """A task that needs the robot at one place (so:places without possessions)."""

    def __init__(self, place: str):
        super().__init__({'place': place})
        self.place = place

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        here = world.get('place')
        d = domain.table.distance(here, self.place)
        t = d / domain.speed
        plan = '' if here == self.place else f'move from {here} to {self.place}'
        if world.restrictions and here != self.place:
            wait = world.filter_wait('place', self.place, time)   # section 3.2.2
            if wait is None:
                return None
            if wait > 0:
                t += wait
                plan += f' (waits {wait:g} for a restriction)'
        return Transition(t, t, plan, {'from': here, 'to': self.place, 'distance': d})

    def optimistic(self, world: World, domain) -> float:
        return domain.table.distance(world.get('place'), self.place) / domain.speed

    def update(self, world, start, end, transition, domain):
        return world.evolve({'place': self.place}, {'place': end})


class PlacesDomain(Domain):
    """Travel between places at one speed."""

    name = 'places'

    def __init__(self, table: TravelTable, start: str, speed: float):
        super().__init__(World({'place': start}, {'place': 0.0}))
        self.table, self.speed = table, speed
        self.times = table.matrix / speed
        self.task_place = np.zeros(0, dtype=np.int64)

    def bind(self, tasks) -> None:
        """Index each task's place (for the vectorized delays)."""
        self.task_place = np.array([self.table.index[t.state.place] for t in tasks],
                                   dtype=np.int64)

    def vector_delays(self, world: World, idx: np.ndarray, optimistic: bool = False):
        """Travel times from the world's place to the places of tasks ``idx``."""
        return self.times[self.table.index[world.get('place')], self.task_place[idx]]

    def optimistic_delays(self, world, tasks):
        here = self.table.index[world.get('place')]
        return [float(self.times[here, self.table.index[t.state.place]]) for t in tasks]

    def tour_time(self, world: World, time: float, tasks) -> float:
        """Nearest-neighbour tour from the world's place through the tasks' places."""
        here = self.table.index[world.get('place')]
        left = [self.table.index[t.state.place] for t in tasks]
        total = 0.0
        while left:
            row = self.times[here]
            k = min(range(len(left)), key=lambda i: row[left[i]])
            total += row[left[k]]
            here = left.pop(k)
        return total

    def describe_world(self, world: World) -> str:
        return f'The robot-loc is in state: {world.get("place")}'


def build(doc: Mapping, start: Mapping, fail) -> PlacesDomain:
    """Return the domain from a problem document (``fail(entry, reason)`` raises ProblemError)."""
    table = travel_table(doc, fail)
    speed = doc.get('speed', 1.0)
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not speed > 0 \
            or not math.isfinite(speed):
        fail('speed', f'must be a positive number, got {speed!r}')
    place = start.get('place')
    if not isinstance(place, str) or place not in table.index:
        fail('start.place', f'unknown place {place!r}')
    return PlacesDomain(table, place, float(speed))


def travel_table(doc: Mapping, fail, key_coords='coordinates', key_dist='distances',
                 direct: bool = False) -> TravelTable:
    """Read ``coordinates`` or ``distances`` (exactly one) into a TravelTable."""
    has_c, has_d = key_coords in doc, key_dist in doc
    if has_c == has_d:
        fail(f'{key_coords}/{key_dist}', 'give exactly one of them')
    if has_c:
        coords = doc[key_coords]
        if not isinstance(coords, Mapping) or not coords:
            fail(key_coords, 'must be a mapping of place: [x, y]')
        for name, xy in coords.items():
            if (not isinstance(xy, (list, tuple)) or len(xy) != 2
                    or not all(is_number(v) for v in xy)):
                fail(f'{key_coords}.{name}', f'must be [x, y] numbers, got {xy!r}')
        with np.errstate(over='ignore', invalid='ignore'):
            result = TravelTable.from_coordinates(coords)
        if not np.isfinite(result.matrix).all():
            fail(key_coords, 'coordinates too large: distances overflow')
        return result
    table = doc[key_dist]
    if not isinstance(table, Mapping) or not table:
        fail(key_dist, 'must be a mapping of place: {place: distance}')
    for a, row in table.items():
        if not isinstance(row, Mapping):
            fail(f'{key_dist}.{a}', 'must be a mapping of place: distance')
        for b, d in row.items():
            if not is_number(d) or d < 0:
                fail(f'{key_dist}.{a}.{b}', f'must be a distance >= 0, got {d!r}')
    result = TravelTable.from_distances(table, direct)
    gaps = result.unreachable()
    if gaps:
        fail(key_dist, f'no path between {gaps[0]}')
    return result


def state(task: Mapping, domain: PlacesDomain, fail) -> PlaceVisit:
    """Return the state object of one task: a visit to ``place`` (default: the task's name)."""
    place = task.get('place', task.get('name'))
    if not isinstance(place, str) or place not in domain.table.index:
        fail('place', f'unknown place {place!r}')
    return PlaceVisit(place)


def visit_stats(steps) -> Dict[str, float]:
    """Tour length of an itinerary's transition steps."""
    return {'tour_length': sum(s.get('distance', 0.0) for s in steps
                               if s['kind'] == 'transition')}
