"""The robot domain (seed 1.2.4, 2.6.1, 3.1.2, 5.4): the second-left hallway of Figure 1.14.

The schedule is re-simulated, unrolled, through the domain's state objects at both ends of
the hallway's length bounds, and every spacing (wall checks within the drift budget, looks
to the left at most 1.5 m apart) is checked in every iteration.
"""

import copy
import math

import pytest
import yaml

from bumpers_ros.paths import share_dir
from bumpers_ros.schedule import parse_problem, ProblemError, solve
from bumpers_ros.schedule.loops import expand

FAST, MEDIUM, SLOW = 0.3048, 0.12192, 0.06096
BOUND = {FAST: 0.2, MEDIUM: 0.15, SLOW: 0.1, 0.0: 0.0}
RIGHT, LEFT = -1.5708, 1.5708


@pytest.fixture(scope='module')
def doc():
    return yaml.safe_load((share_dir() / 'config' / 'problems' /
                           'second_left_hallway.yaml').read_text())


@pytest.fixture(scope='module')
def result(doc):
    r = solve(parse_problem(copy.deepcopy(doc), 'second_left_hallway.yaml'))
    assert r.feasible, r.reason
    return r


def _resimulate(problem, steps):
    """Drive the unrolled steps through the state objects; return the task steps."""
    domain = problem.domain
    by_name = {t.name: t for t in problem.tasks}
    world, now, out = domain.initial_world, problem.start_time, []
    for s in steps:
        if s['kind'] != 'task':
            continue
        task = by_name[s['task']]
        tr = task.state.delay(world, now, domain)
        assert tr is not None, f'{s["task"]} at {s.get("position")}: no legal transition'
        if task.state.spacing:      # after the loop the robot is wherever the event was
            assert tr.detail['to'] == pytest.approx(s['position'], abs=1e-5), s['task']
        now += tr.lower + task.duration.lower
        world = task.state.update(world, now - task.duration.lower, now, tr, domain)
        out.append(dict(s, speed=tr.detail['?drive-speed'], start_at=tr.detail['from']))
    return out


def test_schedule_has_the_form_of_figure_1_14(result):
    steps = result.steps
    kinds = [s['kind'] for s in steps]
    blocks = [s for s in steps if s['kind'] == 'repeat']
    assert len(blocks) >= 2 and kinds[-1] == 'task' and steps[-1]['task'] == 'turn-left'
    # first the head turns right and the wall is checked where the robot stands
    assert steps[0]['kind'] == 'transition' and steps[0]['head'] == RIGHT
    assert steps[0]['?drive-speed'] == 0.0
    # a wall-following block at FAST, up to the earliest start of the first corridor
    fast = blocks[0]['repeat']
    assert {s['task'] for s in fast['body'] if s['kind'] == 'task'} == {'check-right-wall'}
    assert all(s['?drive-speed'] == FAST for s in fast['body'] if s['kind'] == 'transition')
    assert fast['every'] == {'property': 'position', 'by': pytest.approx(0.3 / 0.2)}
    last_fast = max(s['position'] for s in expand([blocks[0]]) if s['kind'] == 'task')
    assert last_fast <= 4.05
    # then a block interleaving wall checks and looks left, ended by the second opening
    until = [b for b in blocks if 'until' in b['repeat']]
    assert until
    main = until[0]['repeat']
    body = [s['task'] for s in main['body'] if s['kind'] == 'task']
    assert set(body) == {'check-right-wall', 'look-left'}
    assert main['until']['event'] == 'opening' and main['until']['n'] == 2
    assert main['until']['window'] == [19.3, 24.2]
    assert isinstance(main['times'], dict) and main['times']['min'] < main['times']['max']
    # slower than FAST on average: the head's swings do not fit the spacing at FAST
    speed = main['every']['by'] / main['iteration']['lower']
    assert speed < FAST
    # a contingency past the longest hallway: the stop, in the last block of the loop
    assert until[-1]['repeat']['contingency'][-1]['task'] == 'past-second-left'
    assert until[-1]['repeat']['contingency'][-1]['do']['action'] == 'stop'
    assert 'past-second-left' not in [s['task'] for s in expand(steps)]
    # the route and the do: mappings pass through untouched
    assert result.to_json()['route']['segments'][0]['landmark']['n'] == 2
    assert steps[-1]['do'] == {'action': 'turn', 'side': 'left', 'into': 1}
    # turning left happens after 12 .. 14 looks: its time is uncertain
    assert steps[-1]['lower'] < steps[-1]['upper']


def _looks_and_checks(steps):
    looks = [s for s in steps if s['task'] == 'look-left']
    checks = [s for s in steps if s['task'] == 'check-right-wall']
    return looks, checks


@pytest.mark.parametrize('end', ['min', 'max'])
def test_every_spacing_holds_in_every_iteration(doc, result, end):
    problem = parse_problem(copy.deepcopy(doc))
    unrolled = expand(result.steps, minimum=end == 'min')
    done = _resimulate(problem, unrolled)
    positions = [s['position'] for s in done]
    assert positions == sorted(positions)                       # forward only
    looks, checks = _looks_and_checks(done)
    # the looks: from the earliest start of the first opening, never more than 1.5 m apart
    assert looks[0]['position'] == pytest.approx(4.05)
    gaps = [b['position'] - a['position'] for a, b in zip(looks, looks[1:])]
    assert max(gaps) <= 1.5 + 1e-6
    lo, hi = 19.3, 24.2
    if end == 'max':          # the longest hallway: looks cover the whole window
        assert looks[-1]['position'] >= hi - 1.5 and len(looks) == 14
    else:                     # the shortest: at least up to where the opening may start
        assert looks[-1]['position'] >= lo and len(looks) == 12
    # the wall checks: the drift since the last check (Figure 2.16, at the speeds driven)
    # stays within 0.3 m, every head direction as required
    drift, worst = 0.0, 0.0
    for s in done:
        drift += BOUND[s['speed']] * (s['position'] - s['start_at'])
        worst = max(worst, drift)
        if s['task'] == 'check-right-wall':
            assert s['head'] == RIGHT
            drift = 0.0
        elif s['task'] == 'look-left':
            assert s['head'] == LEFT
    assert worst <= 0.3 + 1e-6


def test_head_turns_take_their_time(result):
    for s in expand(result.steps):
        if s['kind'] != 'transition':
            continue
        dt = s['delay'][0]
        assert dt >= abs(s['turn']) / math.radians(18.0) - 1e-6
        if s['to'] > s['from']:
            assert dt >= (s['to'] - s['from']) / s['?drive-speed'] - 1e-6


@pytest.mark.parametrize('length', [10.0, 60.0, 200.0])
def test_program_size_does_not_grow_with_the_hallway(doc, length):
    d = copy.deepcopy(doc)
    shift = length - 21.75
    look = d['tasks'][1]['repeat']
    look['until']['window'] = [round(19.3 + shift, 3), round(24.2 + shift, 3)]
    look['from'] = round(4.05 + max(0.0, shift), 3)
    r = solve(parse_problem(d))
    assert r.feasible, r.reason
    assert len(r.steps) <= 10
    assert r.stats['prefixes_expanded'] < 40


def test_without_loops_the_same_plan_unrolled(doc, result):
    r = solve(parse_problem(copy.deepcopy(doc)), loops=False)
    assert r.feasible
    a = [(s['task'], round(s['position'], 4)) for s in expand(r.steps) if s['kind'] == 'task']
    b = [(s['task'], round(s['position'], 4)) for s in expand(result.steps)
         if s['kind'] == 'task']
    assert a == b
    assert r.stats['prefixes_expanded'] > result.stats['prefixes_expanded']


def _bad(doc, path, value):
    d = copy.deepcopy(doc)
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ProblemError) as err:
        parse_problem(d, 'hall.yaml')
    return err.value


@pytest.mark.parametrize('path, value, entry, words', [
    (('tasks', 0, 'do'), 'follow', 'tasks[0] (check-right-wall).do', 'mapping'),
    (('tasks', 0, 'do'), {'action': {'a': {'b': {'c': {'d': {'e': 1}}}}}},
     'tasks[0] (check-right-wall).do.action.a.b.c.d', 'deeper'),
    (('tasks', 0, 'requires'), {'sonar': 1}, 'tasks[0] (check-right-wall).requires.sonar',
     'unknown resource'),
    (('tasks', 0, 'requires'), {'head': 4.0}, 'tasks[0] (check-right-wall).requires.head',
     'within'),
    (('tasks', 0, 'segment'), -1, 'tasks[0] (check-right-wall).segment', 'index'),
    (('tasks', 1, 'repeat', 'until', 'event'), 'door',
     'tasks[1] (look-left).repeat.until.event', 'unknown event'),
    (('tasks', 1, 'repeat', 'until', 'colour'), 'red',
     'tasks[1] (look-left).repeat.until.colour', 'unknown parameter'),
    (('tasks', 1, 'repeat', 'until', 'window'), [5, 1],
     'tasks[1] (look-left).repeat.until.window', 'lowest, highest'),
    (('tasks', 1, 'repeat', 'when', 'change', 'by'), -1.5,
     'tasks[1] (look-left).repeat.when.change.by', 'd > 0'),
    (('tasks', 0, 'repeat', 'when', 'change', 'by'), {'drift': 0},
     'tasks[0] (check-right-wall).repeat.when.change.by', 'drift'),
    (('tasks', 0, 'repeat', 'when', 'change', 'property'), 'head',
     'tasks[0] (check-right-wall).repeat.when.change.property', "'position'"),
    (('robot',), {'speeds': {'slow': 1}}, 'robot.speeds', 'slow, medium, fast'),
    (('robot',), {'turbo': 1}, 'robot.turbo', 'unknown key'),
    (('start', 'head'), 9.0, 'start.head', 'within'),
    (('route',), 'hallway', 'route', 'mapping'),
])
def test_robot_mistakes_name_the_entry(doc, path, value, entry, words):
    err = _bad(doc, path, value)
    assert err.entry == entry, str(err)
    assert words in err.reason
    assert str(err).startswith(f'hall.yaml: {entry}: ')


def test_speeds_and_rates_come_from_the_robot_file(doc):
    problem = parse_problem(copy.deepcopy(doc))
    d = problem.domain
    assert d.speeds == (0.0, SLOW, MEDIUM, FAST)
    assert d.bound[FAST] == 0.2 and d.bound[SLOW] == 0.1
    assert d.head_rate == pytest.approx(math.radians(18.0))
    faster = copy.deepcopy(doc)
    faster['robot'] = {'head_rate_deg': 90.0}
    r = solve(parse_problem(faster))
    assert r.feasible
    assert r.steps[1]['lower'] == pytest.approx(1.0 + 0.1, abs=1e-3)   # 90 deg in 1 s


def test_a_second_segment_with_its_own_fixed_loop(doc):
    # after the turn: a corridor with a wall check every 1 m from 25 to 31 m (a loop counted
    # from `to`), then the goal; the hallway's drift budget does not reach into segment 2
    d = copy.deepcopy(doc)
    d['tasks'] += [
        {'name': 'corridor-check', 'requires': {'head': RIGHT}, 'duration': 0.1,
         'after': ['turn-left'], 'segment': 2,
         'repeat': {'when': {'change': {'property': 'position', 'by': 1.0}},
                    'from': 25.0, 'to': 31.0},
         'do': {'action': 'follow_wall', 'side': 'right', 'distance': 0.8}},
        {'name': 'arrive', 'requires': {'position': 31.5, 'head': 0.0}, 'segment': 2,
         'after': ['corridor-check'], 'do': {'action': 'stop'}}]
    problem = parse_problem(d)
    r = solve(problem)
    assert r.feasible, r.reason
    flat = [s for s in expand(r.steps) if s['kind'] == 'task']
    checks = [s['position'] for s in flat if s['task'] == 'corridor-check']
    assert checks == pytest.approx([25.0 + k for k in range(7)])
    assert flat[-1]['task'] == 'arrive' and flat[-1]['position'] == 31.5
    assert any(s['kind'] == 'repeat' and s['repeat']['body'][-1]['task'] == 'corridor-check'
               for s in r.steps)
    assert all(s['segment'] == 2 for s in flat if s['task'] in ('corridor-check', 'arrive'))
