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
