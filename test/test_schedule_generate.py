"""Section 6.2's random workstation generator: seeded, consistent with its own random path."""

import math

import pytest
import yaml

from bumpers_ros.schedule.generate import (distance, random_workstations, strip_meta,
                                           tour_lateness, tour_length)


def _arrivals(doc, order):
    here, now, out = doc['start']['place'], 0.0, {}
    for place in order:
        now += distance(doc, here, place)
        out[place] = now
        here = place
    return out


def test_same_seed_same_problem_other_seed_other_problem():
    assert random_workstations(20, 7) == random_workstations(20, 7)
    assert random_workstations(20, 7) != random_workstations(20, 8)
    assert random_workstations(20, 7)['name'] == 'random-n20-s7'


def test_document_is_a_places_problem_of_n_workstations_on_the_square():
    doc = random_workstations(30, 4)
    assert doc['domain'] == 'places' and doc['speed'] == 1.0
    assert doc['start'] == {'place': 'start', 'time': 0.0}
    names = [task['name'] for task in doc['tasks']]
    assert names == [f'w{k}' for k in range(1, 31)]
    assert set(doc['coordinates']) == set(names) | {'start'}
    for x, y in doc['coordinates'].values():
        assert 0.0 <= x <= 100.0 and 0.0 <= y <= 100.0
    for task in doc['tasks']:
        assert task['place'] == task['name'] and task['duration'] == 0.0
    assert sorted(doc['meta']['random_path']) == sorted(names)
    assert yaml.safe_load(yaml.safe_dump(doc)) == doc          # plain YAML, no Python tags
    assert 'meta' not in strip_meta(doc) and strip_meta(doc)['tasks'] == doc['tasks']


@pytest.mark.parametrize('n,seed', [(1, 0), (10, 1), (100, 2), (1000, 3)])
def test_random_path_meets_every_deadline_and_its_length_is_recorded(n, seed):
    doc = random_workstations(n, seed)
    path = doc['meta']['random_path']
    assert tour_lateness(doc, path) <= 0.0
    assert doc['meta']['random_path_length'] == pytest.approx(tour_length(doc, path), abs=1e-9)


def _slops(doc):
    path = doc['meta']['random_path']
    arrival = _arrivals(doc, path)
    deadline = {task['place']: task['deadline'] for task in doc['tasks']}
    return path, arrival, [deadline[p] - arrival[p] for p in path]


def test_slop_is_moved_to_the_first_stations_of_the_path():
    doc = random_workstations(10, 5)
    path, arrival, slop = _slops(doc)
    length = doc['meta']['random_path_length']
    assert slop[0] == pytest.approx(0.20 * length)             # 2 % per station, at the first
    for i, extra in enumerate(slop, start=1):                  # then linearly down to none
        assert extra == pytest.approx(0.20 * length * (10 - i) / 9, abs=1e-9)
    assert all(a > b for a, b in zip(slop, slop[1:]))
    assert slop[-1] == 0.0
    assert random_workstations(1, 5)['tasks'][0]['deadline'] == pytest.approx(
        random_workstations(1, 5)['meta']['random_path_length'])


def test_remaining_rule_gives_two_percent_of_the_travel_still_ahead():
    doc = random_workstations(10, 5, slop_rule='remaining')
    assert doc['coordinates'] == random_workstations(10, 5)['coordinates']
    path, arrival, slop = _slops(doc)
    length = doc['meta']['random_path_length']
    for place, extra in zip(path, slop):
        assert extra == pytest.approx(0.02 * (length - arrival[place]), abs=1e-9)
    assert all(a > b for a, b in zip(slop, slop[1:])) and slop[-1] == 0.0
    # With ten stations the first one has roughly 20 % slop over its own travel time.
    ratios = []
    for seed in range(200):
        path, arrival, slop = _slops(random_workstations(10, seed, slop_rule='remaining'))
        ratios.append(slop[0] / max(arrival[path[0]], 1e-9))
    assert 0.12 < sorted(ratios)[len(ratios) // 2] < 0.35


def test_a_different_slop_changes_only_the_deadlines():
    loose, tight = random_workstations(12, 9, slop=0.1), random_workstations(12, 9, slop=0.0)
    assert loose['meta']['slop'] == 0.1 and loose['meta']['slop_rule'] == 'pool'
    assert loose['coordinates'] == tight['coordinates']
    assert loose['meta']['random_path'] == tight['meta']['random_path']
    arrival = _arrivals(tight, tight['meta']['random_path'])
    for task in tight['tasks']:
        assert task['deadline'] == pytest.approx(arrival[task['place']])
    assert all(a['deadline'] >= b['deadline'] for a, b in zip(loose['tasks'], tight['tasks']))


def test_late_tour_is_measured():
    doc = random_workstations(8, 3)
    path = doc['meta']['random_path']
    reverse = list(reversed(path))
    assert tour_lateness(doc, reverse) > 0.0                  # the last deadline has no slop
    assert math.isfinite(tour_length(doc, reverse))


@pytest.mark.parametrize('kwargs', [{'n': 0, 'seed': 1}, {'n': 2.5, 'seed': 1},
                                    {'n': True, 'seed': 1}, {'n': 5, 'seed': 'x'},
                                    {'n': 5, 'seed': 1, 'slop': -0.1},
                                    {'n': 5, 'seed': 1, 'slop_rule': 'even'},
                                    {'n': 5, 'seed': 1, 'size': math.nan}])
def test_bad_arguments_are_refused_with_the_reason(kwargs):
    with pytest.raises(ValueError, match='random_workstations: '):
        random_workstations(**kwargs)


def test_the_scheduler_reads_and_solves_a_generated_problem():
    """The contract with bumpers_ros.schedule: `meta` is accepted, the itinerary is in time."""
    from bumpers_ros.schedule import parse_problem, solve

    for seed in range(3):
        doc = random_workstations(10, seed)
        lengths = []
        for improve in (False, True):
            report = solve(parse_problem(doc, doc['name']), improve=improve).to_json()
            assert report['feasible']
            order = [s['task'] for s in report['steps'] if s['kind'] == 'task']
            assert sorted(order) == sorted(t['name'] for t in doc['tasks'])
            assert tour_lateness(doc, order) <= 1e-6
            legs = sum(s['distance'] for s in report['steps'] if s['kind'] == 'transition')
            assert legs == pytest.approx(tour_length(doc, order), abs=1e-4)
            lengths.append(legs)
        assert lengths[1] <= lengths[0] + 1e-6
