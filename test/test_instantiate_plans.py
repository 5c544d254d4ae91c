"""The plan instantiator (seed 1.4, 2.6.1, 2.7.10) on real routes and on edited segments."""

import copy
import math
from pathlib import Path

import pytest

from bumpers_ros.instantiate import (instantiate, InstantiationError, LibraryError,
                                     load_library, NoPlan, plan_variables, robot_figures)
from bumpers_ros.paths import config_path, map_path
from bumpers_ros.payload import decode, encode
from bumpers_ros.route.planner import RoutePlanner
from bumpers_ros.tsl import parse_spec
from bumpers_ros.world import load_map, load_robot

ROOT = Path(__file__).resolve().parents[1]
ROBOT = load_robot(config_path('robot.yaml'))
LIBRARY = load_library(config_path('plan_library.yaml'))
D_MAX = ROBOT.d_max
_routes = {}


def route(name, start='start', goal=None):
    """Plan a route on a seed map with the route planner's Python API (cached)."""
    key = (name, start, goal)
    if key not in _routes:
        m = load_map(map_path(name))
        planner = RoutePlanner(m, ROBOT.radius, D_MAX)
        a = m.places[start][:2]
        b = m.places[goal][:2]
        _routes[key] = decode(encode('bumpers/route/1', **planner.plan(a, b).payload('g1')),
                              'bumpers/route/1')
    return copy.deepcopy(_routes[key])


def hall():
    return route('hall_132', 'start', 'end')


def second_left():
    return route('second_left', 'start', 'lab')


def spec_of(plans, segment):
    """Return the instantiated specification of one segment (or 'start', 'goal')."""
    return next(s for s in plans.specs if s['segment'] == segment)


def by_name(plans):
    return {t['name']: t for t in plans.problem['tasks']}


def test_hall_132_vr2_instantiates_figure_2_23_with_its_values():
    r = hall()
    assert [s['type'] for s in r['segments']] == ['3F', '2F', '3F']
    plans = instantiate(r, LIBRARY, ROBOT)
    spec = spec_of(plans, 1)
    assert (spec['index'], spec['schema']) == ('traverse-1f-to-3f-region',
                                               'end-1f-perpendicular-wall')
    p = spec['parameters']
    assert p['obs_dir'] == 0.0 and p['side'] == 'right' and p['wall'] == 'south'
    assert p['wall_angle'] == pytest.approx(-math.pi / 4, abs=1e-4)     # 45 deg, Fig 2.12
    assert p['region']['width'] == pytest.approx(1.2)
    # the region's length runs to the far wall (Figure 2.23): the landmark's bounds, the
    # segment's own length ending where the wall reads D_max (10.35 .. 15.35 m)
    lm = r['segments'][1]['landmark']
    assert (p['region']['min_length'], p['region']['max_length']) == (10.35, 15.35)
    assert (p['min_region_length'], p['max_region_length']) == tuple(lm['bounds'])
    assert p['optimal_dist'] == pytest.approx(0.6)                      # max(2R, width / 2)
    assert p['d_max'] == pytest.approx(2.5914, abs=1e-4)
    assert p['initial_position'] == pytest.approx(1.575)                # after vr1
    assert p['hold_dist'] == pytest.approx(1.0)
    tasks = by_name(plans)
    r11, r12 = tasks['s1-r11'], tasks['s1-r12']
    assert r11['requires'] == {'head': -0.7854} and r12['requires'] == {'head': 0.0}
    # (WHEN (CHANGE 'lateral-drift (/ optimal-dist 2))): 0.3 m; the robot domain holds one
    # drift budget per problem, the smallest of the route's (the 3F scans' here)
    budget = plans.problem['route']['drift_budget']
    assert budget == min(0.3, *[s['parameters']['drift_allowed'] for s in plans.specs
                                if 'drift_allowed' in s['parameters']])
    assert r11['repeat']['when'] == {'change': {'property': 'position',
                                                'by': {'drift': budget}}}
    assert r11['repeat']['while'] == {'loop': 's1-r12'}                 # MAKE-FINISHED
    rep = r12['repeat']
    # a look ahead every stop band, so the wall is seen soon after it comes within D_max
    assert rep['when']['change']['by'] == pytest.approx(LIBRARY.settings['stop_band'])
    # the far wall comes within D_max from its earliest place - d_max on, at its latest
    # place - d_max at the latest: the looks cover that window, half D_max more each side
    lo, hi = (1.575 + b - D_MAX for b in lm['bounds'])
    assert rep['from'] == pytest.approx(lo - D_MAX / 2, abs=1e-3)
    assert rep['to'] == pytest.approx(hi + D_MAX / 2, abs=1e-3)
    # the far wall is expected within the loop's range: the length bounds reach the scheduler
    assert rep['until'] == {'event': 'far_wall', 'distance': round(D_MAX, 4),
                            'window': [rep['from'], rep['to']]}
    assert r11['do'] == {'op': 'wall-check', 'side': 'right', 'angle': -0.7854,
                         'distance': 1.0, 'wall': 'south', 'gaps': []}
    assert r11['deadline'] == r12['deadline'] == pytest.approx(p['dl'])
    assert 'end-1f-perpendicular-wall' in spec['text'] and 'obs_dir = 0' in spec['text']
    assert parse_spec(spec['text']) == LIBRARY.spec('end-1f-perpendicular-wall')


def test_second_left_gets_figure_1_10_with_spacings_from_drift_and_width():
    r = second_left()
    seg = r['segments'][0]
    assert seg['landmark']['kind'] == 'opening' and seg['landmark']['n'] == 2
    plans = instantiate(r, LIBRARY, ROBOT)
    assert spec_of(plans, 0)['schema'] == 'follow-wall-to-nth-opening'
    tasks = by_name(plans)
    follow, spot, turn = tasks['s0-follow-wall'], tasks['s0-spot-corridor'], tasks['s0-turn']
    # a wall check each time the drift may have reached a quarter of the region's width
    p = spec_of(plans, 0)['parameters']
    assert p['drift_allowed'] == round(seg['width'] / 4, 4)
    budget = plans.problem['route']['drift_budget']
    assert 0 < budget <= p['drift_allowed']          # one budget per problem (the smallest)
    assert follow['repeat']['when']['change']['by'] == {'drift': budget}
    assert follow['requires'] == {'head': -1.5708}                    # right wall, Fig 1.14
    assert follow['repeat']['while'] == {'loop': 's0-spot-corridor'}
    # a look to the left at most every stretch over which the cone reads a corridor open: no
    # corridor is missed; aligned with the wall-check spacing at FAST (with the route's
    # shared budget), so the pattern repeats and the scheduler condenses it
    by = spot['repeat']['when']['change']['by']
    check = budget / 0.2
    assert p['check_every'] == pytest.approx(check, abs=1e-4)
    # the stretch over which a look abeam reads the opening open: its width less the sonar
    # cone's footprint out to the wall across and the depth the event asks (Figure 1.13)
    # (the followed wall is y = 0: an opening's wall lies its centre's y - the offset across)
    footprint = min(o['width'] - 2 * (o['centre'][1] - seg['wall']['distance'] +
                                      p['opening_depth']) * math.tan(math.radians(10.0))
                    for o in seg['landmark']['openings'])
    assert p['look_spacing'] == pytest.approx(footprint - LIBRARY.settings['look_margin'],
                                              abs=1e-3)
    assert by <= p['look_spacing'] < 2 * by
    # several looks per wall check (Figure 1.14): a whole number of looks per check spacing
    assert check / by == pytest.approx(round(check / by), abs=1e-3) and check / by >= 2
    assert spot['requires'] == {'head': 1.5708}
    # the looks start look_lead before the second corridor's window: the first, whose
    # window ends 11 m before, is counted by position
    first, second = seg['landmark']['openings']
    assert spot['repeat']['from'] == pytest.approx(
        second['bounds'][0] - second['width'] / 2 - LIBRARY.settings['look_lead'], abs=1e-3)
    until = spot['repeat']['until']
    assert until['event'] == 'opening' and until['side'] == 'left' and until['n'] == 2
    assert until['window'] == pytest.approx([second['bounds'][0] - 0.95,
                                             second['bounds'][1] + 0.95], abs=1e-3)
    # the wall across: the corridors open in it, 3 m from the followed wall
    followed = seg['wall']['distance']
    assert until['depth'] == 0.5 and until['wall_distance'] == pytest.approx(
        second['centre'][1] - followed, abs=0.02)
    assert spot['repeat']['contingency'] == 's0-corridor-missed'
    assert tasks['s0-corridor-missed']['do']['op'] == 'fail'
    # the turn: onto the next segment's path (moved by the opening seen) at SLOW, so the
    # next segment's looks go on while it turns
    assert turn['do'] == {'op': 'follow', 'segment': 1, 'speed': 0.061}
    assert p['turn_angle'] == pytest.approx(math.pi / 2, abs=1e-3)
    assert {'precedes': ['s0-spot-corridor', 's0-turn']} in plans.problem['constraints']
    # the next segment waits for the turn
    assert tasks['s1-scan']['after'] == ['s0-turn']


def test_the_looks_for_the_nth_opening_start_at_the_first_one_that_must_be_seen():
    lead = LIBRARY.settings['look_lead']
    # three_branches_right: the first two corridors (certain places) end 4.1 m and more
    # before the third's window: counted by position, the looks start before the third's
    r = route('three_branches_right', 'start', 'third')
    ops = r['segments'][0]['landmark']['openings']
    spot = by_name(instantiate(r, LIBRARY, ROBOT))['s0-spot-corridor']
    assert spot['repeat']['from'] == pytest.approx(
        ops[2]['bounds'][0] - ops[2]['width'] / 2 - lead, abs=1e-3)
    assert spot['repeat']['until']['n'] == 3
    # second_left with its first corridor moved to within 2 look_lead of the second's
    # window: the looks must count it, and start at its window (no lead, nothing skipped)
    r = second_left()
    first, second = r['segments'][0]['landmark']['openings']
    near = second['bounds'][0] - second['width'] / 2 - 2 * lead + 0.1 - first['width'] / 2
    first['distance'], first['bounds'] = near, [near - 1.0, near]
    spot = by_name(instantiate(r, LIBRARY, ROBOT))['s0-spot-corridor']
    assert spot['repeat']['from'] == pytest.approx(near - 1.0 - first['width'] / 2, abs=1e-3)
    # ... and 0.2 m further back it is counted by position: the looks start at the second's
    first['distance'], first['bounds'] = near - 0.2, [near - 1.2, near - 0.2]
    spot = by_name(instantiate(r, LIBRARY, ROBOT))['s0-spot-corridor']
    assert spot['repeat']['from'] == pytest.approx(
        second['bounds'][0] - second['width'] / 2 - lead, abs=1e-3)


def test_wall_checks_read_the_wall_across_when_its_gaps_meet_the_cone_briefly():
    # second_left: 1.9 m corridors in a wall 1.96 m across meet the cone over 2.59 m, more
    # than across_gap_max: the checks stay abeam of the followed wall (Figure 1.14)
    plans = instantiate(second_left(), LIBRARY, ROBOT)
    p = spec_of(plans, 0)['parameters']
    assert 1.9 + 2 * p['look_wall_distance'] * math.tan(math.radians(10.0)) > \
        LIBRARY.settings['across_gap_max'] and not p['check_across']
    assert by_name(plans)['s0-follow-wall']['requires'] == {'head': -1.5708}
    # office lobby -> room_404: the corridor's openings 1.33 m across (2.37 m) and the
    # doors 2.09 m across (1.64 m) are read by the checks where the looks go: no swings
    plans = instantiate(route('office', 'lobby', 'room_404'), LIBRARY, ROBOT)
    tasks = by_name(plans)
    for k, follow, look in ((1, 's1-follow-wall', 's1-spot-corridor'),
                            (3, 's3-follow', 's3-doors')):
        p = spec_of(plans, k)['parameters']
        assert p['check_across'] and p['landmark_side'] != p['side'], (k, p['across_gap'])
        assert tasks[follow]['requires'] == tasks[look]['requires'], k
        assert tasks[follow]['do']['side'] == p['landmark_side'], k


def test_the_mirrored_hallway_follows_the_left_wall_and_turns_right():
    r = second_left()
    seg = r['segments'][0]
    seg['wall']['side'] = 'left'
    seg['landmark']['side'] = 'right'
    for o in seg['landmark']['openings']:
        o['side'] = 'right'
    seg['openings'] = {'left': [], 'right': seg['openings']['left']}
    plans = instantiate(r, LIBRARY, ROBOT)
    tasks = by_name(plans)
    assert tasks['s0-follow-wall']['requires'] == {'head': 1.5708}
    assert tasks['s0-spot-corridor']['requires'] == {'head': -1.5708}
    assert tasks['s0-spot-corridor']['repeat']['until']['side'] == 'right'
    assert spec_of(plans, 0)['parameters']['turn_angle'] == pytest.approx(-math.pi / 2,
                                                                          abs=1e-3)


def test_two_specs_of_one_index_each_chosen_in_its_case():
    """Figure 2.23 for a wall ahead, the corner spec when the route turns there (2.7.10)."""
    h = instantiate(hall(), LIBRARY, ROBOT)
    assert spec_of(h, 1)['schema'] == 'end-1f-perpendicular-wall'
    # both have TRUE (= 0 obs-dir); the corner's extra TRUE makes it more specific
    corner = LIBRARY.spec('follow-wall-to-corner')
    fig = LIBRARY.spec('end-1f-perpendicular-wall')
    assert corner.index == fig.index
    assert len(corner.preconditions()) > len(fig.preconditions())
    edited = hall()
    edited['segments'][1]['landmark']['kind'] = 'corner'
    edited['segments'][1]['landmark']['side'] = 'left'
    assert spec_of(instantiate(edited, LIBRARY, ROBOT), 1)['schema'] == 'follow-wall-to-corner'


def edit(kind, **fields):
    r = hall()
    seg = r['segments'][1]
    seg['landmark'] = {'kind': kind, **fields}
    return r


def test_every_segment_and_landmark_kind_gets_its_schema():
    cases = {
        'far_wall': edit('far_wall', distance=15.4, range=2.5, bounds=[12.9, 17.9]),
        'corner': edit('corner', side='left', distance=15.4, range=2.5, bounds=[12.9, 17.9]),
        'region_change': edit('region_change', distance=12.85, bounds=[10.35, 15.35]),
        'goal': edit('goal', distance=12.85, point=[16.4, 2.0], bounds=[12.85, 12.85]),
    }
    opening = {'n': 2, 'side': 'left', 'start': 9.0, 'end': 10.0, 'distance': 9.5,
               'width': 1.0, 'centre': [13.0, 4.0], 'bounds': [9.0, 10.0], 'complete': True}
    first = dict(opening, n=1, start=4.0, end=5.0, distance=4.5, bounds=[4.0, 5.0])
    cases['opening'] = edit('opening', side='left', n=2, distance=9.5, width=1.0,
                            openings=[first, opening], bounds=[9.0, 10.0])
    cases['door'] = edit('opening', side='left', n=2, distance=9.5, width=1.0,
                         openings=[dict(first, door=True), dict(opening, door=True)],
                         bounds=[9.0, 10.0])
    expected = {'far_wall': 'end-1f-perpendicular-wall', 'corner': 'follow-wall-to-corner',
                'region_change': 'follow-wall-to-region-change', 'goal': 'follow-wall-to-goal',
                'opening': 'follow-wall-to-nth-opening', 'door': 'follow-wall-to-nth-door'}
    for kind, r in cases.items():
        assert spec_of(instantiate(r, LIBRARY, ROBOT), 1)['schema'] == expected[kind], kind
    zero = hall()
    zero['segments'][1].update(feedback='dead_reckoning', type='0F', zero_f=True)
    plans = instantiate(zero, LIBRARY, ROBOT)
    assert spec_of(plans, 1)['schema'] == 'dead-reckoning'
    ops = [t['do']['op'] for t in plans.problem['tasks'] if t['segment'] == 1]
    assert ops == ['course', 'look', 'orient']              # activity 5 after open floor
    assert [s['schema'] for s in instantiate(hall(), LIBRARY, ROBOT).specs] == [
        'orient-on-wall', 'track-landmark', 'end-1f-perpendicular-wall', 'track-landmark-to-goal',
        'stop-at-goal']


def test_a_wall_check_in_a_door_gap_is_not_drift():
    r = hall()
    seg = r['segments'][1]
    door = {'n': 1, 'side': 'right', 'start': 4.0, 'end': 5.0, 'distance': 4.5, 'width': 1.0,
            'centre': [8.0, 1.0], 'bounds': [4.0, 5.5], 'complete': True, 'kind': 'door'}
    seg['openings']['right'] = [door]
    plans = instantiate(r, LIBRARY, ROBOT)
    gaps = by_name(plans)['s1-r11']['do']['gaps']
    margin = LIBRARY.settings['gap_margin']
    start = r['segments'][0]['length']
    assert gaps == [[pytest.approx(start + 4.0 - 0.5 - margin),
                     pytest.approx(start + 5.5 + 0.5 + margin)]]


def test_plan_variables_from_segment_and_robot():
    figures = robot_figures(ROBOT)
    v = plan_variables(second_left(), 0, figures, LIBRARY.settings)
    assert v['side'] == 'right' and v['landmark_side'] == 'left' and v['landmark_n'] == 2
    assert v['wall_abeam'] == pytest.approx(-math.pi / 2) and v['look_angle'] == pytest.approx(
        math.pi / 2)
    assert v['drift'] == {'slow': 0.1, 'medium': 0.15, 'fast': 0.2}       # Figure 2.16
    assert v['dl'] == pytest.approx(2.0 * second_left()['length'] / 0.06096)
    assert [o['n'] for o in v['expected']] == [1, 2]
    # S_max = D_max sin(theta2): a landmark on the path gives D_max (Figure 2.13)
    from bumpers_ros.instantiate.variables import scan_spacing
    assert scan_spacing(D_MAX, 0.0) == pytest.approx(D_MAX)
    assert scan_spacing(D_MAX, 1.0) == pytest.approx(math.sqrt(D_MAX ** 2 - 1.0))
    assert scan_spacing(D_MAX, 5.0) == 0.0


def test_the_payload_is_plain_json_with_the_documented_fields():
    plans = instantiate(second_left(), LIBRARY, ROBOT)
    doc = decode(encode('bumpers/plans/1', **plans.payload()), 'bumpers/plans/1')
    assert doc['goal_id'] == 'g1'
    for s in doc['specs']:
        assert set(s) == {'segment', 'schema', 'index', 'parameters', 'text'}
    prob = doc['problem']
    assert prob['domain'] == 'robot'
    assert prob['start'] == {'time': 0, 'position': 0.0, 'head': 0.0}
    names = [t['name'] for t in prob['tasks']]
    assert len(names) == len(set(names))
    seg0 = prob['route']['segments'][0]
    for key in ('index', 'feedback', 'type', 'side', 'wall_distance', 'width', 'start',
                'length', 'entry', 'exit', 'landmark', 'openings'):
        assert key in seg0
    seg = second_left()['segments'][0]
    assert seg0['length'] == [round(seg['min_length'], 4), round(seg['max_length'], 4)]
    assert prob['route']['segments'][1]['start'] == pytest.approx(seg['length'], abs=1e-4)
    for t in prob['tasks']:
        assert set(t) <= {'name', 'segment', 'duration', 'do', 'repeat', 'requires', 'after',
                          'deadline', 'may_start', 'utility'}


def test_a_segment_no_schema_covers_raises_no_plan_naming_it():
    lib = load_library(config_path('plan_library.yaml'))
    lib.specs = [s for s in lib.specs if s.name != 'follow-wall-to-nth-opening']
    with pytest.raises(NoPlan) as exc:
        instantiate(second_left(), lib, ROBOT)
    assert exc.value.segment == 0
    assert "TRUE (landmark_kind == 'opening') is false" not in exc.value.reason
    assert 'end-1f-perpendicular-wall: TRUE (obs_dir == 0) is false' in exc.value.reason
    bad = hall()
    bad['segments'][1]['feedback'] = 'teleport'
    with pytest.raises(NoPlan, match="segment 1: no task index for feedback 'teleport'"):
        instantiate(bad, LIBRARY, ROBOT)
    for broken in ({'segments': []}, {'segments': [{'index': 0}]}, []):
        with pytest.raises(NoPlan):
            instantiate(broken, LIBRARY, ROBOT)
    for value in (float('nan'), 1e9, -1.0, 'long'):
        bad = hall()
        bad['segments'][1]['length'] = value
        with pytest.raises(NoPlan, match='segment 1: length'):
            instantiate(bad, LIBRARY, ROBOT)


def write(tmp_path, name, text):
    (tmp_path / name).write_text(text)
    return tmp_path / name


LIB = """files: [a.yaml]
index: {follow_wall: t, track_landmark: t, dead_reckoning: t, goal: t}
"""


def test_a_parameter_no_plan_variable_gives_is_refused_at_instantiation(tmp_path):
    write(tmp_path, 'a.yaml', 'index: t\nname: x\nparameters: [side, bogus]\n'
                              'schema:\n  - {step: s, do: {op: look, side: side}}\n')
    lib = load_library(write(tmp_path, 'lib.yaml', LIB))
    with pytest.raises(InstantiationError, match=r"a.yaml:1: x.parameters: 'bogus' is never"):
        instantiate(hall(), lib, ROBOT)


def test_bad_libraries_name_file_line_and_reason(tmp_path):
    write(tmp_path, 'a.yaml', 'index: t\nname: x\nschema:\n  - {step: s}\n  - {step: s}\n')
    with pytest.raises(LibraryError, match=r"a.yaml:5: x.schema: step key 's' is used twice"):
        load_library(write(tmp_path, 'lib.yaml', LIB))
    write(tmp_path, 'a.yaml', 'index: t\nname: x\nschema:\n  - {step: s}\n')
    with pytest.raises(LibraryError, match=r'lib.yaml: index.goal: missing'):
        load_library(write(tmp_path, 'lib.yaml', LIB.replace(', goal: t', '')))
    with pytest.raises(LibraryError, match=r'lib.yaml: bogus: unknown entry'):
        load_library(write(tmp_path, 'lib.yaml', LIB + 'bogus: 1\n'))
    with pytest.raises(LibraryError, match=r"no specification has index 'u'"):
        load_library(write(tmp_path, 'lib.yaml', LIB.replace('goal: t', 'goal: u')))
    with pytest.raises(LibraryError, match=r'settings.gap_margin: a number'):
        load_library(write(tmp_path, 'lib.yaml', LIB + 'settings: {gap_margin: -1}\n'))
    with pytest.raises(LibraryError, match=r'missing.yaml:0: file: cannot read'):
        load_library(write(tmp_path, 'lib.yaml', LIB.replace('a.yaml', 'missing.yaml')))


def test_the_robot_domain_refuses_what_it_cannot_schedule(tmp_path):
    write(tmp_path, 'a.yaml', 'index: t\nname: x\nparameters: [side]\nconstraints:\n'
                              "  - {tt: s, fact: STATE('drive') == 'on'}\n"
                              'schema:\n  - {step: s}\n')
    lib = load_library(write(tmp_path, 'lib.yaml', LIB))
    with pytest.raises(InstantiationError, match=r'a.yaml:5: x.constraints \(tt\): tt is not'):
        instantiate(hall(), lib, ROBOT)
