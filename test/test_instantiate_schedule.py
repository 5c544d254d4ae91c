"""Instantiated problems handed to the real scheduler (robot domain, loops): feasible schedules.

second_left's hallway segment gives the blocks of config/problems/second_left_hallway.yaml;
hall_132, second_left, the two hallway maps of the route planner's tests and seeded office
routes: every segment gets a plan and the whole route's problem is solved.
"""

import copy
import json
import random

import pytest

from bumpers_ros.instantiate import instantiate, load_library
from bumpers_ros.instantiate.cli import main as instantiate_main
from bumpers_ros.paths import config_path, map_path
from bumpers_ros.payload import decode, encode
from bumpers_ros.route.planner import RoutePlanner
from bumpers_ros.schedule import load_problem, parse_problem, solve
from bumpers_ros.world import load_map, load_robot

ROBOT = load_robot(config_path('robot.yaml'))
LIBRARY = load_library(config_path('plan_library.yaml'))
_planners = {}


def planner(name):
    if name not in _planners:
        _planners[name] = RoutePlanner(load_map(map_path(name)), ROBOT.radius, ROBOT.d_max)
    return _planners[name]


def route(name, a, b):
    pl = planner(name)
    r = pl.plan(pl.map.places[a][:2], pl.map.places[b][:2])
    return decode(encode('bumpers/route/1', **r.payload('g1')), 'bumpers/route/1')


def blocks(steps):
    """Return the schedule's form: tasks by op; repeats with event, body, contingency."""
    out = []
    for s in steps:
        if s.get('kind') == 'repeat':
            r = s['repeat']
            out.append(('repeat', (r.get('until') or {}).get('event'),
                        tuple(blocks(r['body'])), bool(r.get('contingency'))))
        elif s.get('kind') == 'task':
            do = s.get('do') or {}
            out.append(do.get('op') or do.get('action'))
    return out


def speeds(steps):
    """Return the ?drive-speed of every transition inside repeat blocks, per block."""
    return [sorted({b['?drive-speed'] for b in s['repeat']['body']
                    if b.get('kind') == 'transition'})
            for s in steps if s.get('kind') == 'repeat']


OPS = {'follow_wall': 'wall-check', 'look': 'look', 'turn': 'turn', 'stop': 'fail'}


def test_second_left_hallway_schedules_like_the_reference_problem():
    r = route('second_left', 'start', 'lab')
    hallway = copy.deepcopy(r)            # the reference covers the hallway segment only
    hallway['segments'] = r['segments'][:1]
    end = r['segments'][0]['exit']
    hallway.update(goal=[end['x'], end['y']], length=r['segments'][0]['length'])
    plans = instantiate(hallway, LIBRARY, ROBOT)
    mine = solve(parse_problem(plans.problem, 'instantiated'))
    ref = solve(load_problem(config_path('problems/second_left_hallway.yaml')))
    assert mine.feasible and ref.feasible, mine.reason
    got, want = blocks(mine.to_json()['steps']), blocks(ref.to_json()['steps'])

    def renamed(form):
        out = []
        for b in form:
            if isinstance(b, tuple):
                out.append((b[0], b[1], tuple(renamed(b[2])), b[3]))
            else:
                out.append(OPS.get(b, b))
        return out
    want = renamed(want)
    repeats = [b for b in got if isinstance(b, tuple)]
    ref_repeats = [b for b in want if isinstance(b, tuple)]
    # the same blocks: the wall checks alone, the loop of looks and checks until the
    # opening, the last looks with the contingency; then the turn (and our goal step after
    # it). The reference looks once per wall check every 1.5 m, wider than the stretch over
    # which the sonar cone reads a 1.9 m opening open (about 1 m): ours look twice per
    # check, 0.57 m apart (Figure 1.14's two measurements per head swing)
    assert [(b[1], b[3]) for b in repeats] == [(b[1], b[3]) for b in ref_repeats], (got, want)
    assert repeats[0][2] == ref_repeats[0][2] == ('wall-check',)
    assert sorted(repeats[1][2]) == ['look', 'look', 'wall-check'] and repeats[-1][3] is True
    assert sorted(ref_repeats[1][2]) == ['look', 'wall-check']
    assert got[:2] == ['orient', 'wall-check'] and want[0] == 'wall-check'
    assert got[-2:] == ['follow', 'goal'] and want[-1] == 'turn'
    # FAST while only the wall is checked; the look loop is driven slower, with SLOW among
    # its speeds for the head's swings, as the reference's
    sp, ref_sp = speeds(mine.to_json()['steps']), speeds(ref.to_json()['steps'])
    assert sp[0] == ref_sp[0] == [0.3048]
    assert 0.06096 in sp[1] and set(ref_sp[1]) == {0.06096, 0.3048}


@pytest.mark.parametrize('name, a, b', [('second_left', 'start', 'lab'),
                                        ('hall_132', 'start', 'end'),
                                        ('rooms_hall_l_turn', 'start', 'leg_end'),
                                        ('three_branches_right', 'start', 'third')])
def test_the_hallway_routes_are_planned_and_scheduled_whole(name, a, b):
    r = route(name, a, b)
    plans = instantiate(r, LIBRARY, ROBOT)
    assert [s['segment'] for s in plans.specs] == ['start'] + [
        s['index'] for s in r['segments']] + ['goal']
    result = solve(parse_problem(plans.problem, 'instantiated'))
    assert result.feasible, result.reason
    doc = result.to_json()
    assert doc['route']['goal_id'] == 'g1'
    flat = json.dumps(doc['steps'])
    for s in r['segments']:
        assert f'"segment": {s["index"]}' in flat
    assert blocks(doc['steps'])[-1] == 'goal'


def test_office_routes_every_segment_planned_and_scheduled():
    pl = planner('office')
    rng = random.Random(3)
    names = sorted(pl.map.places)
    kinds = set()
    for _ in range(4):
        a, b = rng.sample(names, 2)
        r = route('office', a, b)
        kinds |= {(s['feedback'], s['landmark']['kind']) for s in r['segments']}
        plans = instantiate(r, LIBRARY, ROBOT)
        assert len(plans.specs) == len(r['segments']) + 2      # + orient at start, goal
        result = solve(parse_problem(plans.problem, 'instantiated'))
        assert result.feasible, f'{a} -> {b}: {result.reason}'
    assert ('follow_wall', 'door') in kinds


def test_the_offline_command_prints_plans_and_the_schedule(tmp_path, capsys):
    r = route('hall_132', 'start', 'end')
    path = tmp_path / 'route.json'
    path.write_text(json.dumps(r))
    assert instantiate_main([str(path), '--schedule', '--problem', str(tmp_path / 'p.yaml')]) \
        == 0
    out = capsys.readouterr().out
    assert 'end-1f-perpendicular-wall' in out and 'finish:' in out
    assert load_problem(tmp_path / 'p.yaml').name.startswith('hall_132')
    assert instantiate_main([str(path), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['schema'] == 'bumpers/plans/1' and doc['problem']['domain'] == 'robot'
    assert instantiate_main([str(tmp_path / 'missing.json')]) == 2
    bad = copy.deepcopy(r)
    bad['segments'][1]['feedback'] = 'teleport'
    path.write_text(json.dumps(bad))
    assert instantiate_main([str(path)]) == 1
    assert 'no plan: segment 1' in capsys.readouterr().err


def test_every_landmark_kind_and_0f_schedule_feasibly():
    from test_instantiate_plans import edit, hall
    gap = {'n': 2, 'side': 'left', 'start': 9.0, 'end': 10.0, 'distance': 9.5, 'width': 1.0,
           'centre': [13.0, 4.0], 'bounds': [9.0, 10.0], 'complete': True}
    first = dict(gap, n=1, start=4.0, end=5.0, distance=4.5, bounds=[4.0, 5.0])
    door = dict(gap, door=True)
    cases = {
        'corner': edit('corner', side='left', distance=15.4, range=2.5, bounds=[12.9, 17.9]),
        'region_change': edit('region_change', distance=12.85, bounds=[10.35, 15.35]),
        'opening': edit('opening', side='left', n=2, distance=9.5, width=1.0,
                        openings=[first, gap], bounds=[9.0, 10.0]),
        'door': edit('door', side='left', n=1, opening_n=2, distance=9.5, width=1.0,
                     openings=[first, door], doors=[dict(door, n=1)], bounds=[9.0, 10.0]),
    }
    goal = edit('goal', distance=12.85, point=[16.4, 2.0], bounds=[12.35, 13.35])
    goal['segments'] = goal['segments'][:2]
    cases['goal'] = goal
    zero = hall()
    zero['segments'][1].update(feedback='dead_reckoning', type='0F', zero_f=True)
    cases['0F'] = zero
    for kind, r in cases.items():
        plans = instantiate(r, LIBRARY, ROBOT)
        result = solve(parse_problem(plans.problem, kind))
        schema = next(s['schema'] for s in plans.specs if s['segment'] == 1)
        assert result.feasible, f'{kind} ({schema}): {result.reason}'
