"""Inter-task constraints end to end: disjunctive and conjunctive sets, MAKE-FINISHED, windows."""

import pytest

from bumpers_ros.schedule import parse_problem, solve


def _doc(tasks, constraints=(), **extra):
    doc = {'domain': 'places', 'name': 'line', 'start': {'place': 'p0', 'time': 0},
           'coordinates': {f'p{k}': [k, 0] for k in range(6)}, 'tasks': tasks,
           'constraints': list(constraints)}
    doc.update(extra)
    return doc


def _by(result):
    assert result.feasible, result.reason
    return {s['task']: s for s in result.task_steps()}


def test_disjunctive_set_keeps_the_gap_whichever_comes_first():
    """Section 4.3: not eating within an hour of the gym, in either order."""
    doc = _doc([{'name': 'lunch', 'place': 'p1', 'duration': 1},
                {'name': 'gym', 'place': 'p2', 'duration': 1}],
               [{'disjunctive': ['lunch', 'gym'], 'gap': 60}])
    by = _by(solve(parse_problem(doc)))
    first, second = sorted(by.values(), key=lambda s: s['lower'])
    assert second['start'] >= first['lower'] + 60


def test_conjunctive_set_puts_the_rest_under_a_deadline():
    """Section 4.3: once one interview is done, the others within 5 time units."""
    doc = _doc([{'name': 'a', 'place': 'p1'}, {'name': 'b', 'place': 'p5'},
                {'name': 'c', 'place': 'p3', 'may_start': 20}],
               [{'conjunctive': ['a', 'b'], 'within': 5}])
    by = _by(solve(parse_problem(doc)))
    assert abs(by['a']['lower'] - by['b']['lower']) <= 5
    doc['constraints'][0]['within'] = 3         # p1 and p5 are 4 apart: impossible
    assert not solve(parse_problem(doc)).feasible


def test_make_finished_and_if_not_scheduled():
    """MAKE-FINISHED removes a task; IF-NOT-SCHEDULED conditions an evaporation."""
    doc = _doc([{'name': 'call', 'place': 'p1'}, {'name': 'visit', 'place': 'p5'},
                {'name': 'letter', 'place': 'p2'}],
               [{'if_scheduled': 'call', 'make_finished': ['visit']},
                {'if_scheduled': 'letter', 'if_not_scheduled': ['call'],
                 'make_evaporate': ['call']}])
    result = solve(parse_problem(doc))
    by = _by(result)
    assert 'visit' not in by
    assert ['visit made finished'] in [s.get('notes') for s in by.values()]


def test_windows_with_a_gap_and_a_time_released_restriction():
    """Section 4.4 windows; a filter restriction released at a time delays the move."""
    doc = _doc([{'name': 'appointment', 'place': 'p1', 'duration': 2,
                 'windows': [[0, 0.5], [10, 12]]},
                {'name': 'errand', 'place': 'p4', 'duration': 1}],
               restrictions=[{'name': 'roadworks', 'property': 'place',
                              'filter': {'not_in': ['p4']}, 'release': {'abs_time': 30}}])
    parse_problem(doc)
    by = _by(solve(parse_problem(doc), improve=False))
    assert by['appointment']['start'] == pytest.approx(10)
    assert by['appointment']['wait'] > 0
    assert by['errand']['lower'] >= 30                  # waited for the road to reopen


def test_may_start_triggered_restriction_released_by_a_task():
    """Section 3.2.2: a machine jams 10 after it starts unless the bin is emptied first."""
    doc = _doc([{'name': 'start-machine', 'place': 'p1'},
                {'name': 'use-machine', 'place': 'p3', 'may_start': 30},
                {'name': 'empty-bin', 'place': 'p2', 'may_start': 50}],
               [{'precedes': ['start-machine', 'use-machine']}])
    free = _by(solve(parse_problem(doc), improve=False))
    assert free['use-machine']['lower'] < free['empty-bin']['lower']
    doc['restrictions'] = [{'name': 'jammed', 'property': 'place',
                            'filter': {'not_in': ['p3']},
                            'trigger': {'may_start': 'start-machine', 'delay': 10},
                            'release': {'task': 'empty-bin'}}]
    by = _by(solve(parse_problem(doc), improve=False))
    assert by['use-machine']['lower'] > by['empty-bin']['lower']   # waited for the release
    doc['tasks'][1]['may_start'] = 0                # early enough: before the jam starts
    by = _by(solve(parse_problem(doc), improve=False))
    assert by['use-machine']['lower'] < 10


def test_if_scheduled_restriction_with_a_time_release_delays_the_next_step():
    """Figure 3.6: the floor of p2 painted from p1 may not be crossed for 20 (REL-TIME)."""
    doc = _doc([{'name': 'paint-p2-floor', 'place': 'p1'},
                {'name': 'fetch-from-p2', 'place': 'p2', 'may_start': 3}],
               [{'precedes': ['paint-p2-floor', 'fetch-from-p2']}])
    assert _by(solve(parse_problem(doc)))['fetch-from-p2']['lower'] == pytest.approx(3)
    doc['restrictions'] = [{'name': 'wet', 'property': 'place', 'filter': {'not_in': ['p2']},
                            'trigger': {'if_scheduled': 'paint-p2-floor'},
                            'release': {'rel_time': 20}}]
    by = _by(solve(parse_problem(doc)))
    # painted at 1, dry at 21, then the 1 unit walk from p1 to p2
    assert by['fetch-from-p2']['lower'] == pytest.approx(by['paint-p2-floor']['lower'] + 21)


def test_shipped_restrictions_change_the_schedules():
    """The car in the shop (vehicles) and the running lathe (factory) are not decoration."""
    import yaml
    from bumpers_ros.paths import share_dir
    for name, finish_without in (('vehicle_errands', 242.0), ('forbin_factory', 34.0)):
        doc = yaml.safe_load(
            (share_dir() / 'config' / 'problems' / f'{name}.yaml').read_text())
        with_it = solve(parse_problem(doc))
        doc.pop('restrictions')
        without = solve(parse_problem(doc))
        assert without.finish['lower'] == pytest.approx(finish_without)
        assert with_it.finish['lower'] > without.finish['lower']


@pytest.mark.parametrize('order, visit_done', [(['letter', 'call'], False),
                                               (['call', 'letter'], True)])
def test_if_not_scheduled_decides_an_evaporation(order, visit_done):
    """IF-SCHEDULED letter IF-NOT-SCHEDULED call MAKE-EVAPORATE visit.

    A letter replaces the visit only when no call came first.
    """
    doc = _doc([{'name': 'call', 'place': 'p1'}, {'name': 'letter', 'place': 'p2'},
                {'name': 'visit', 'place': 'p5'}],
               [{'precedes': order},
                {'if_scheduled': 'letter', 'if_not_scheduled': ['call'],
                 'make_evaporate': ['visit']}])
    by = _by(solve(parse_problem(doc)))
    assert ('visit' in by) == visit_done
    assert {'call', 'letter'} <= set(by)


def test_also_scheduled_needs_both_tasks():
    """A conjunctive trigger: visit evaporates once both the call and the letter are done."""
    doc = _doc([{'name': 'call', 'place': 'p1'}, {'name': 'letter', 'place': 'p2'},
                {'name': 'visit', 'place': 'p5', 'may_start': 10}],
               [{'precedes': ['call', 'letter']},
                {'if_scheduled': 'letter', 'also_scheduled': ['call'],
                 'make_evaporate': ['visit']}])
    assert 'visit' not in _by(solve(parse_problem(doc)))
    doc['constraints'][0] = {'precedes': ['letter', 'call']}
    assert 'visit' in _by(solve(parse_problem(doc)))
