"""Random workstation problems: the seed's section 6.2 generator, seeded and reproducible.

Workstations are placed at random on a 100 x 100 square; the robot starts at one more
station; a random path runs from the robot's station through every workstation; each
workstation's deadline is its arrival time along that path plus slop, and all the slop is
moved to the first stations of the path: the first one gets the most, the last one none.

Readings the seed leaves open (documented in docs/scheduler_bench.md):

* Coordinates are real numbers drawn uniformly in [0, size] x [0, size].
* The robot's station (``start``) is an extra point, not one of the ``n`` tasks, so that a
  problem of ``n`` workstations has ``n`` visits and a solution at least ``n`` search nodes.
* The slop (``slop_rule='pool'``, the default): every station brings 2 % (``slop``) of the
  random path's length ``L`` to a pool, ``slop * n * L`` in all; all of it is moved to the first
  station, and the slop then falls linearly along the path to none at the last station:
  ``deadline_i = arrival_i + slop * n * L * (n - i) / (n - 1)`` for path position
  ``i = 1..n``. At ``n = 10`` the first station has 20 % of the path as slop, as the seed says.
  This reading is the one consistent with the seed's figures: with it the best tours of
  ``n = 10`` problems average about 0.53 of the random path, so the seed's 0.70 is possible.
* ``slop_rule='remaining'`` (a harder family, for comparison): 2 % of the travel still ahead,
  ``deadline_i = arrival_i + slop * (L - arrival_i)``; the first station then has about 20 %
  of its own travel time as slop, but the best tours at ``n = 10`` average 0.77 of the
  random path, above the seed's reported 0.70, so this cannot be the seed's generator.
* Travel time = distance / ``speed`` (1 distance unit per time unit); visits take no time.
"""

import math
import random
from typing import Mapping, Sequence

DEFAULT_SIZE = 100.0
DEFAULT_SLOP = 0.02
SLOP_RULES = ('pool', 'remaining')


def random_workstations(n: int, seed: int, *, slop: float = DEFAULT_SLOP,
                        size: float = DEFAULT_SIZE, slop_rule: str = 'pool') -> dict:
    """Build one `places` problem document of ``n`` workstations (section 6.2, Figure 6.2)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f'random_workstations: n must be an integer >= 1, got {n!r}')
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ValueError(f'random_workstations: seed must be an integer, got {seed!r}')
    if not (math.isfinite(slop) and slop >= 0.0):
        raise ValueError(f'random_workstations: slop must be finite and >= 0, got {slop!r}')
    if not (math.isfinite(size) and size > 0.0):
        raise ValueError(f'random_workstations: size must be finite and > 0, got {size!r}')
    if slop_rule not in SLOP_RULES:
        raise ValueError(f'random_workstations: slop_rule must be one of {SLOP_RULES}, '
                         f'got {slop_rule!r}')
    rng = random.Random(seed)
    coordinates = {'start': [rng.uniform(0.0, size), rng.uniform(0.0, size)]}
    names = [f'w{k}' for k in range(1, n + 1)]
    for name in names:
        coordinates[name] = [rng.uniform(0.0, size), rng.uniform(0.0, size)]
    path = list(names)
    rng.shuffle(path)
    arrival = _arrival_times(coordinates, 'start', path)
    length = arrival[path[-1]]
    deadline = {name: arrival[name] + _slop(slop_rule, slop, n, length, i, arrival[name])
                for i, name in enumerate(path, start=1)}
    return {
        'domain': 'places',
        'name': f'random-n{n}-s{seed}',
        'start': {'place': 'start', 'time': 0.0},
        'speed': 1.0,
        'coordinates': coordinates,
        'tasks': [{'name': name, 'place': name, 'duration': 0.0, 'deadline': deadline[name]}
                  for name in names],
        'meta': {
            'generator': 'section 6.2 random workstations',
            'n': n, 'seed': seed, 'slop': slop, 'slop_rule': slop_rule, 'size': size,
            'random_path': path,
            'random_path_length': length,
        },
    }


def _slop(rule: str, slop: float, n: int, length: float, position: int,
          arrival: float) -> float:
    """Slop time of the station at ``position`` (1..n) on the random path (section 6.2)."""
    if rule == 'remaining':
        return slop * (length - arrival)
    return slop * n * length * (n - position) / (n - 1) if n > 1 else 0.0


def strip_meta(doc: Mapping) -> dict:
    """Return the problem document without the generator's ``meta`` entry."""
    return {key: value for key, value in doc.items() if key != 'meta'}


def distance(doc: Mapping, a: str, b: str) -> float:
    """Straight-line distance between two places of a generated problem."""
    (ax, ay), (bx, by) = doc['coordinates'][a], doc['coordinates'][b]
    return math.hypot(bx - ax, by - ay)


def tour_length(doc: Mapping, order: Sequence[str]) -> float:
    """Length of the open tour from the start place through ``order`` (no return leg)."""
    here, total = doc['start']['place'], 0.0
    for place in order:
        total += distance(doc, here, place)
        here = place
    return total


def tour_lateness(doc: Mapping, order: Sequence[str]) -> float:
    """Largest amount by which visiting ``order`` misses a deadline (0 if it meets all)."""
    deadline = {task['place']: task['deadline'] for task in doc['tasks']}
    late = 0.0
    for place, time in _arrival_times(doc['coordinates'], doc['start']['place'],
                                      order, doc['start'].get('time', 0.0),
                                      doc.get('speed', 1.0)).items():
        late = max(late, time - deadline[place])
    return late


def _arrival_times(coordinates: Mapping, start: str, order: Sequence[str],
                   time: float = 0.0, speed: float = 1.0) -> dict:
    """Arrival time at each place when driving ``order`` from ``start`` without waiting."""
    arrival, here = {}, start
    for place in order:
        (ax, ay), (bx, by) = coordinates[here], coordinates[place]
        time += math.hypot(bx - ax, by - ay) / speed
        arrival[place] = time
        here = place
    return arrival
