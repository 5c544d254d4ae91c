"""Resource physics declared in problem files (domain ``physics``): chapter 3 end to end.

Scheduler variables and every coordination strategy of section 3.1.2, interacting motors
(Table 3.1), time-stamps (Table 3.2) and behaviour restrictions with trigger and release
(section 3.2.2), each changing a real schedule.
"""

import copy

import pytest
import yaml

from bumpers_ros.paths import share_dir
from bumpers_ros.schedule import parse_problem, ProblemError, solve


def _file(name):
    return yaml.safe_load((share_dir() / 'config' / 'problems' / f'{name}.yaml').read_text())


def _speeds(result):
    assert result.feasible, result.reason
    return [s.get('?drive-speed') for s in result.steps if s['kind'] == 'transition']


def _ends(result):
    return {s['task']: s['lower'] for s in result.task_steps()}


# Hallway of Figure 3.3 without the low-gear restriction: look-left needs the head 5 s away
# and 4 ft of drive; look-right 10 s of head and 4 ft; pick-up 2 ft with nothing to match.
@pytest.mark.parametrize('strategy, speeds, left_done', [
    (['match-first', 'highest+wait'], [1.0, 0.4, 1.0], 6.0),   # Figure 3.3's own
    (['highest+wait'], [1.0, 1.0, 1.0], 6.0),       # fastest, then wait for the head
    (['lowest+wait'], [0.2, 0.2, 0.2], 21.0),       # slowest usable (0 cannot move)
    (['default'], [1.0, 1.0, 1.0], 6.0),            # DEFAULT 1.0, others ignored
    (['match-last'], [0.4, 0.4, 1.0], 11.0),        # not before the head: 10 s >= 5 s
    (['match-best'], [1.0, 0.4, 1.0], 6.0),         # |4 - 5| < |10 - 5|
])
def test_every_coordination_strategy_sets_drive_speed(strategy, speeds, left_done):
    doc = _file('hero_drive_speed')
    doc.pop('restrictions')
    doc['tasks'] = doc['tasks'][:3]
    doc['constraints'] = [{'precedes': ['look-left', 'look-right', 'pick-up-box']}]
    doc['physics']['position']['variables']['?drive-speed']['strategy'] = strategy
    result = solve(parse_problem(doc))
    assert _speeds(result) == speeds
    assert _ends(result)['look-left'] == pytest.approx(left_done)


def test_continuous_variable_matches_exactly():
    """VALUES continuous: match-best finds the speed that arrives with the head (4 ft / 5 s)."""
    doc = _file('hero_drive_speed')
    doc.pop('restrictions')
    var = doc['physics']['position']['variables']['?drive-speed']
    var.pop('values')
    var.update(continuous=[0.1, 1.0], strategy=['match-best'], default=1.0)
    speeds = _speeds(solve(parse_problem(doc)))
    assert speeds[0] == pytest.approx(0.8, abs=1e-6)
    assert speeds[1] == pytest.approx(0.4, abs=1e-6)


def test_low_gear_behaviour_restriction_is_triggered_and_released():
    """Section 3.2.2: picking up the box caps ?drive-speed at 0.2 until it is put down."""
    doc = _file('hero_drive_speed')
    result = solve(parse_problem(doc))
    assert _speeds(result) == [1.0, 0.4, 1.0, 0.2, 1.0]
    ends = _ends(result)
    assert ends['put-down-box'] == pytest.approx(33.0)      # 2 ft at 0.2 ft/s + 2 s
    assert ends['look-ahead'] == pytest.approx(35.0)        # released: 1.0 ft/s again
    free = copy.deepcopy(doc)
    free.pop('restrictions')
    assert _ends(solve(parse_problem(free)))['put-down-box'] == pytest.approx(25.0)
    never = copy.deepcopy(doc)
    never['restrictions'][0]['behaviour'] = {'max_rate': 0.1}   # no value is slow enough
    blocked = solve(parse_problem(never))
    assert not blocked.feasible and 'put-down-box' in blocked.reason


def test_interacting_motors_table_3_1_in_a_schedule():
    """Table 3.1: 10 ft and 40 degrees on shared power take 15 s; without sharing 13.3 s."""
    doc = _file('interacting_motors')
    result = solve(parse_problem(doc))
    first = result.steps[0]
    assert first['interacting'] == {'drive': pytest.approx(5.0), 'head': pytest.approx(15.0)}
    ends = _ends(result)
    assert ends['drive-and-look'] == pytest.approx(15.0)
    assert ends['look-ahead'] == pytest.approx(15.0 + 40.0 / 3.0)   # the head alone
    for spec in doc['physics'].values():
        spec.pop('together')
    assert _ends(solve(parse_problem(doc)))['drive-and-look'] == pytest.approx(40.0 / 3.0)


def test_time_stamps_table_3_2_in_a_schedule():
    """Table 3.2: state 1 -> 2 takes 5; the head got ready meanwhile: 2 -> 3 takes 0."""
    result = solve(parse_problem(_file('time_stamps')))
    ends = _ends(result)
    assert ends == {'state-2': pytest.approx(5.0), 'state-3': pytest.approx(5.0)}
    doc = _file('time_stamps')       # the head needed at 0 by state 2 as well: no credit
    doc['tasks'][0]['requires']['head'] = 0
    doc['start']['head'] = 1
    assert _ends(solve(parse_problem(doc)))['state-3'] == pytest.approx(10.0)


@pytest.mark.parametrize('edit, entry, words', [
    (lambda d: d['physics']['position'].update(rate='?speed'), 'physics.position.rate',
     'not one of its variables'),
    (lambda d: d['physics']['position']['variables']['?drive-speed'].update(
        strategy=['fastest']), 'physics.position.variables.?drive-speed.strategy',
     'strategies'),
    (lambda d: d['physics']['position']['variables']['?drive-speed'].update(
        values=[1.0, 0.2]), 'values', 'lowest to highest'),
    (lambda d: d['start'].pop('head'), 'start.head', 'initial state'),
    (lambda d: d['tasks'][0]['requires'].update(position=500), 'requires.position',
     'out of its range'),
    (lambda d: d['tasks'][0]['requires'].update(arm=1), 'requires.arm', 'unknown resource'),
    (lambda d: d['physics']['head'].update(together=40), 'physics.head.together', 'rate'),
    (lambda d: d['physics']['head'].update(speed=3), 'physics.head.speed', 'unknown key'),
])
def test_malformed_physics_names_the_entry(edit, entry, words):
    doc = _file('hero_drive_speed')
    edit(doc)
    with pytest.raises(ProblemError) as err:
        parse_problem(doc, 'hero.yaml')
    assert entry in err.value.entry and words in err.value.reason
    assert str(err.value).startswith('hero.yaml: ')
