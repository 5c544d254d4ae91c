"""Drift budgets of the robot domain (seed 1.2.4, Figure 2.16): one per drift-spaced loop.

A loop spaced by ``{drift: e}`` (wall checks) bounds the lateral drift by its own ``e``, in
its own route segment, only while it runs: from its first check until its last iteration
(or the end of the loop it runs ``while``). Every schedule is unrolled and driven through
the domain's state objects again; the drift between checks is summed from Figure 2.16.
"""

import copy

import pytest
import yaml

from bumpers_ros.paths import share_dir
from bumpers_ros.schedule import parse_problem, solve
from bumpers_ros.schedule.loops import expand

FAST, MEDIUM, SLOW = 0.3048, 0.12192, 0.06096
BOUND = {FAST: 0.2, MEDIUM: 0.15, SLOW: 0.1, 0.0: 0.0}
RIGHT, LEFT = -1.5708, 1.5708


def _checks(name, e, segment=0, start=0.0, **repeat):
    rep = {'when': {'change': {'property': 'position', 'by': {'drift': e}}}, 'from': start}
    rep.update(repeat)
    return {'name': name, 'requires': {'head': RIGHT}, 'duration': 0.1, 'segment': segment,
            'repeat': rep, 'do': {'action': 'follow_wall', 'side': 'right'}}


def _looks(name, every, start, to, segment=0, **extra):
    return dict({'name': name, 'requires': {'head': LEFT}, 'duration': 0.1,
                 'segment': segment,
                 'repeat': {'when': {'change': {'property': 'position', 'by': every}},
                            'from': start, 'to': to},
                 'do': {'action': 'look', 'side': 'left'}}, **extra)


def _problem(tasks):
    return {'domain': 'robot', 'name': 'drift', 'start': {'time': 0, 'position': 0.0,
                                                          'head': 0.0},
            'tasks': tasks}


def _solve(doc):
    problem = parse_problem(copy.deepcopy(doc), 'drift.yaml')
    r = solve(problem)
    assert r.feasible, r.reason
    return problem, r


def _drifts(problem, steps):
    """Drive the unrolled steps through the state objects; return (task, position, drift)."""
    domain = problem.domain
    by_name = {t.name: t for t in problem.tasks}
    world, now, out = domain.initial_world, problem.start_time, []
    drift = {}
    for s in expand(steps):
        if s['kind'] != 'task':
            continue
        task = by_name[s['task']]
        tr = task.state.delay(world, now, domain)
        assert tr is not None, f'{s["task"]} at {s.get("position")}: no legal transition'
        assert tr.detail['to'] == pytest.approx(s['position'], abs=1e-5), s['task']
        d = tr.detail
        for k in drift:                     # Figure 2.16 at the speed of the stretch
            drift[k] += BOUND[d['?drive-speed']] * (d['to'] - d['from'])
        out.append((s['task'], s['position'], dict(drift)))
        if task.state.checks_drift:
            drift[s['task']] = 0.0
        now += tr.lower + task.duration.lower
        world = task.state.update(world, now - task.duration.lower, now, tr, domain)
    return out


def test_a_drift_loop_while_another_then_a_position_task():
    # the minimal reproduction: wall checks while looks every 1.5 m to 6 m, then a stop at
    # 12 m: 6 m without a check is past the 0.3 m budget, but the checks have ended
    doc = _problem([_checks('checks', 0.3, **{'while': {'loop': 'looks'}}),
                    _looks('looks', 1.5, 1.5, 6.0),
                    {'name': 'stop', 'requires': {'position': 12.0, 'head': 0.0},
                     'after': ['looks'], 'segment': 0, 'do': {'action': 'stop'}}])
    problem, r = _solve(doc)
    done = _drifts(problem, r.steps)
    assert [t for t, _, _ in done if t == 'looks'] == ['looks'] * 4
    assert done[-1][:2] == ('stop', 12.0)
    last_look = max(k for k, (t, _, _) in enumerate(done) if t == 'looks')
    for task, x, drift in done[:last_look + 1]:     # while the checks run: within 0.3 m
        assert drift.get('checks', 0.0) <= 0.3 + 1e-6, (task, x)
    assert done[-1][2]['checks'] > 0.3               # after them: no budget


def test_the_reference_hallway_then_on_to_a_position_in_the_same_segment():
    doc = yaml.safe_load((share_dir() / 'config' / 'problems' /
                          'second_left_hallway.yaml').read_text())
    ref = solve(parse_problem(copy.deepcopy(doc)))
    doc['tasks'].append({'name': 'arrive', 'requires': {'position': 30.0, 'head': 0.0},
                         'after': ['turn-left'], 'segment': 0, 'do': {'action': 'stop'}})
    problem, r = _solve(doc)
    flat = [(s['task'], s['position']) for s in expand(r.steps) if s['kind'] == 'task']
    before = [(s['task'], s['position']) for s in expand(ref.steps) if s['kind'] == 'task']
    assert flat == before + [('arrive', 30.0)]      # the hallway's schedule is unchanged


def test_each_loop_keeps_its_own_budget_in_its_own_segment():
    # segment 0: checks every 0.3 m of drift to 6 m; segment 1: every 0.6 m from 6 m to 18 m
    wide = dict(_checks('wide', 0.6, segment=1, start=6.0, times=5), after=['narrow'])
    doc = _problem([_checks('narrow', 0.3, times=5), wide,
                    {'name': 'end', 'requires': {'position': 20.0, 'head': 0.0},
                     'segment': 1, 'after': ['wide'], 'do': {'action': 'stop'}}])
    problem, r = _solve(doc)
    done = _drifts(problem, r.steps)
    narrow = [x for t, x, _ in done if t == 'narrow']
    wide = [x for t, x, _ in done if t == 'wide']
    assert narrow == pytest.approx([0.0, 1.5, 3.0, 4.5, 6.0])      # 0.3 / 0.2 at FAST
    assert wide == pytest.approx([6.0, 9.0, 12.0, 15.0, 18.0])     # 0.6 / 0.2: its own
    for task, x, drift in done:
        if task == 'wide' and x > 6.0:
            assert drift['wide'] <= 0.6 + 1e-6
            assert 'narrow' not in drift or drift['narrow'] > 0.3   # narrow no longer binds


def test_no_budget_before_a_loop_starts():
    # nothing checks the wall before 10 m: the first check comes at its `from`
    doc = _problem([_checks('late', 0.3, start=10.0, times=3)])
    problem, r = _solve(doc)
    assert [x for t, x, _ in _drifts(problem, r.steps)] == pytest.approx([10.0, 11.5, 13.0])


def test_two_loops_at_once_each_within_its_own_budget():
    # right-wall checks every 0.3 m of drift and left-wall checks every 0.6 m, both while
    # the looks run: each loop's checks are spaced by its own budget
    left = _checks('left', 0.6, **{'while': {'loop': 'looks'}})
    left['requires'] = {'head': LEFT}
    doc = _problem([_checks('right', 0.3, **{'while': {'loop': 'looks'}}), left,
                    _looks('looks', 3.0, 3.0, 12.0, requires={'head': 0.0})])
    problem, r = _solve(doc)
    done = _drifts(problem, r.steps)
    last_look = max(k for k, (t, _, _) in enumerate(done) if t == 'looks')
    for task, x, drift in done[:last_look + 1]:
        assert drift.get('right', 0.0) <= 0.3 + 1e-6, (task, x)
        assert drift.get('left', 0.0) <= 0.6 + 1e-6, (task, x)
    lefts = [x for t, x, _ in done if t == 'left']
    rights = [x for t, x, _ in done if t == 'right']
    assert len(lefts) >= 2 and len(rights) > len(lefts)
