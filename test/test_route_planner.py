"""Routes on the seed's maps (sections 2.5, 2.7.10; Figures 1.9, 2.9, 2.11) and the office."""

import json
import random

import numpy as np
import pytest
from shapely.geometry import LineString, Point
import yaml

from bumpers_ros.paths import config_path, map_path
from bumpers_ros.payload import decode, encode
from bumpers_ros.route.conduit import _search
from bumpers_ros.route.planner import ROUTE_SCHEMA, RoutePlanner, RouteRefusal
from bumpers_ros.route.regions import RegionType
from bumpers_ros.world import load_map, load_robot, parse_map

ROBOT = load_robot(config_path('robot.yaml'))
R, D = ROBOT.radius, ROBOT.d_max
_planners = {}


def planner(name):
    if name not in _planners:
        _planners[name] = RoutePlanner(load_map(map_path(name)), R, D)
    return _planners[name]


def place(name, p):
    return planner(name).map.places[p][:2]


def fraction_within(m, points, dist, n=2000):
    line = LineString(points)
    obstacles = m.obstacles()
    pts = [line.interpolate(t, normalized=True) for t in np.linspace(0.0, 1.0, n)]
    return float(np.mean([obstacles.distance(p) <= dist for p in pts]))


def test_hall_132_is_one_wall_following_2f_stretch_between_3f_ends():
    pl = planner('hall_132')
    route = pl.plan(place('hall_132', 'start'), place('hall_132', 'end'))
    types = [pl.model.vregions[n].type for n in route.conduit.nodes]
    assert types == [RegionType.F3, RegionType.F2, RegionType.F3, RegionType.F3]  # vr1..vr4
    assert [s.type for s in route.segments] == [RegionType.F3, RegionType.F2, RegionType.F3]
    follow = route.segments[1]
    assert follow.feedback == 'follow_wall'
    assert follow.wall.wall_id == 'south' and follow.side == 'right'
    assert follow.landmark['kind'] == 'far_wall'
    assert follow.landmark['wall']['id'] == 'far_wall'
    group = pl.map.group('hall_length')
    lo, hi = group.range
    assert follow.min_length == pytest.approx(follow.length + lo)
    assert follow.max_length == pytest.approx(follow.length + hi)
    # the 2F stretch runs from D_max off the west wall to D_max before the far wall
    assert follow.length == pytest.approx(18.0 - 2 * D, abs=0.15)
    assert route.segments[-1].landmark['kind'] == 'goal'
    assert not route.crosses_0f


def test_second_left_follows_the_hallway_to_the_second_left_opening():
    pl = planner('second_left')
    route = pl.plan(place('second_left', 'start'), place('second_left', 'lab'))
    first = route.segments[0]               # the start lies in the hallway, past its corner
    assert first.feedback == 'follow_wall'
    assert first.wall.wall_id == 'hall_south' and first.side == 'right'
    # down the middle of the south V-area (R .. the hallway's centre line at 1.5 m)
    assert first.wall_distance == pytest.approx((R + 1.5) / 2, abs=0.15)
    lm = first.landmark
    assert lm['kind'] == 'opening' and lm['side'] == 'left' and lm['n'] == 2
    one, two = lm['openings']
    start_x = first.entry.x
    # the openings' centres (x 9 and 24.75) and their bounds from the uncertain groups
    assert one['distance'] + start_x == pytest.approx(9.0, abs=0.3)
    assert two['distance'] + start_x == pytest.approx(24.75, abs=0.3)
    assert one['bounds'][1] - one['bounds'][0] == pytest.approx(2.0, abs=0.01)
    assert two['bounds'][1] - two['bounds'][0] == pytest.approx(3.0, abs=0.01)
    assert one['width'] == pytest.approx(2.0, abs=0.3) and one['complete']
    # only the first opening lies along the segment itself; the second ends it
    assert [o.n for o in first.openings['left']] == [1]
    # then it enters that corridor (x 23.75..25.75) and stays in it to the goal
    after = route.segments[route.segments.index(first) + 1:]
    corridor = LineString([(23.75, 3.0), (23.75, 11.5), (25.75, 11.5), (25.75, 3.0)])
    end_path = [p for s in after[1:] for p in s.path]
    assert end_path and all(23.75 < x < 25.75 and y > 3.0 for x, y in end_path)
    assert corridor.distance(Point(route.points[-1])) > R


def test_gymnasium_goes_round_within_d_max_of_a_wall():
    pl = planner('gymnasium')
    a, b = place('gymnasium', 'west_door'), place('gymnasium', 'east_door')
    route = pl.plan(a, b)
    assert not route.crosses_0f
    assert fraction_within(pl.map, route.points, D) >= 0.95
    assert fraction_within(pl.map, [a, b], D) < 0.8          # the straight line crosses 0F
    band = [s for s in route.segments if s.type is RegionType.F2 and s.wall.wall_id == 'south']
    assert band
    # it runs down the middle of the 2F band (R..D_max off the wall), not along the 0F edge
    assert band[0].wall_distance == pytest.approx((R + D) / 2, abs=0.25)


def test_office_routes_are_collision_free_and_avoid_0f():
    pl = planner('office')
    names = sorted(pl.map.places)
    rng = random.Random(20)
    walls = pl.map.obstacles()
    for _ in range(20):
        a, b = rng.sample(names, 2)
        s, g = place('office', a), place('office', b)
        route = pl.plan(s, g)
        assert walls.distance(LineString(route.points)) >= R - 1e-6, (a, b)
        assert route.points[0] == s and route.points[-1] == g
        if route.crosses_0f:   # only allowed when no route without 0F exists
            nodes = pl.model.vregions
            assert _search(pl.model, s, g, route.conduit.nodes[0], route.conduit.nodes[-1],
                           pl.settings.search, allow_0f=False) is None, (a, b)
            assert nodes[route.conduit.nodes[0]].type is RegionType.F0 or \
                nodes[route.conduit.nodes[-1]].type is RegionType.F0


def test_0f_only_when_nothing_else_reaches_the_goal_and_then_flagged():
    doc = {'name': 'hall', 'robot_start': [1.0, 7.0],
           'walls': [{'id': 'room', 'points': [[0, 0], [14, 0], [14, 14], [0, 14], [0, 0]]}]}
    pl = RoutePlanner(parse_map(doc), R, D)
    around = pl.plan((1.0, 7.0), (13.0, 7.0))          # along the walls, not across the middle
    assert not around.crosses_0f
    assert fraction_within(pl.map, around.points, D) >= 0.95
    forced = pl.plan((1.0, 7.0), (7.0, 7.0))            # the goal is in the 0F middle
    assert forced.crosses_0f
    assert any(s.type is RegionType.F0 and s.as_dict()['zero_f'] for s in forced.segments)
    payload = forced.payload('g')
    assert payload['crosses_0f'] is True


@pytest.mark.parametrize('start,goal,kind', [
    ((1.0, 1.0), (float('nan'), 2.0), 'not_finite'),
    ((1.0, 1.0), (40.0, 2.0), 'outside_map'),
    ((1.0, 1.0), (5.0, 3.1), 'in_wall'),
    ((1.0, 1.0), (15.0, 8.0), 'outside_building'),     # between the corridors (issue 7.5)
    ((15.0, 8.0), (16.0, 9.0), 'outside_building'),    # both ends outside the building
    ((1.0, 1.0), (1.0, 1.01), 'already_there'),
    ((1.0, 1.0), ('12', 2.0), 'bad_point'),
    ((1.0, 1.0), (12.0,), 'bad_point'),
    ((1.0, 1.0), None, 'bad_point'),
    ([True, 1.0], (12.0, 2.0), 'bad_point'),
])
def test_refusals_name_the_reason(start, goal, kind):
    with pytest.raises(RouteRefusal) as err:
        planner('second_left').plan(start, goal)
    assert err.value.kind == kind


def test_payload_carries_every_field_the_instantiator_needs():
    route = planner('second_left').plan(place('second_left', 'start'),
                                        place('second_left', 'lab'))
    text = encode(ROUTE_SCHEMA, **route.payload('goal-1'))
    doc = decode(text, ROUTE_SCHEMA, ['goal_id', 'segments', 'path', 'conduit'])
    for seg in doc['segments']:
        for key in ('type', 'feedback', 'wall', 'width', 'length', 'min_length', 'max_length',
                    'entry', 'exit', 'landmark', 'openings', 'v_regions'):
            assert key in seg, key
        assert seg['min_length'] <= seg['length'] <= seg['max_length']
        assert seg['wall']['side'] in ('left', 'right')
        assert len(seg['wall']['geometry']) == 2
        assert seg['landmark']['kind'] in ('far_wall', 'opening', 'corner', 'region_change',
                                           'goal')
    chained = [(a['exit']['x'], a['exit']['y']) == (b['entry']['x'], b['entry']['y'])
               for a, b in zip(doc['segments'], doc['segments'][1:])]
    assert all(chained)
    assert json.loads(text)['schema'] == ROUTE_SCHEMA


def test_an_obstructed_goal_moves_within_the_tolerance():
    pl = planner('second_left')
    with pytest.raises(RouteRefusal):
        pl.plan((1.0, 1.0), (12.0, 0.1))                    # 0.1 m from the south wall
    route = pl.plan((1.0, 1.0), (12.0, 0.1), tolerance=0.3)
    end = route.points[-1]
    assert abs(end[0] - 12.0) < 0.05 and R <= end[1] <= 0.1 + 0.3
    with pytest.raises(RouteRefusal):
        pl.plan((1.0, 1.0), (12.0, 0.1), tolerance=0.05)


def mirrored_second_left():
    """second_left reflected in y = 0: the corridors branch off to the right."""
    doc = yaml.safe_load(map_path('second_left').read_text())
    for w in doc['walls']:
        w['points'] = [[x, -y] for x, y in w['points']]
    for g in doc['uncertain']:
        g['area'] = [[x, -y] for x, y in g['area']]
    doc['places'] = {k: [x, -y, -yaw] for k, (x, y, yaw) in doc['places'].items()}
    doc['robot_start'] = [3.0, -1.0, 0.0]
    return RoutePlanner(parse_map(doc), R, D)


def test_a_branch_on_the_right_ends_the_hallway_at_the_second_opening_on_the_right():
    route = mirrored_second_left().plan((3.0, -1.0), (24.75, -9.0))
    first = route.segments[0]
    assert first.wall.wall_id == 'hall_south' and first.side == 'left'
    lm = first.landmark
    assert lm['kind'] == 'opening' and lm['side'] == 'right' and lm['n'] == 2
    assert [o['side'] for o in lm['openings']] == ['right', 'right']
    # its position bounds are the second corridor's uncertainty (+-1.5 m)
    assert lm['bounds'][1] - lm['bounds'][0] == pytest.approx(3.0, abs=0.01)
    assert first.max_length - first.min_length == pytest.approx(3.0, abs=0.01)


def test_a_turn_against_a_wall_ahead_is_a_corner_landmark():
    doc = {'name': 'ell', 'robot_start': [3.0, 1.0],
           'walls': [{'id': 'outer', 'points': [[0, 0], [20, 0], [20, 20]]},
                     {'id': 'inner', 'points': [[0, 3], [17, 3], [17, 20]]},
                     {'id': 'west', 'points': [[0, 0], [0, 3]]},
                     {'id': 'top', 'points': [[17, 20], [20, 20]]}]}
    route = RoutePlanner(parse_map(doc), R, D).plan((3.0, 1.0), (18.5, 17.0))
    corners = [s.landmark for s in route.segments if s.landmark['kind'] == 'corner']
    assert corners and corners[0]['side'] == 'left'
    ahead = corners[0]['wall']
    assert ahead['id'] == 'outer' and ahead['geometry'] == [[20.0, 0.0], [20.0, 20.0]]
    # no uncertain groups: every bound is the nominal value
    for s in route.segments:
        assert s.min_length == pytest.approx(s.length) == pytest.approx(s.max_length)


def test_the_payload_is_plain_json_with_every_documented_field():
    route = planner('hall_132').plan(place('hall_132', 'start'), place('hall_132', 'end'))
    doc = json.loads(encode(ROUTE_SCHEMA, **route.payload('g')))

    def numbers_are_plain(v):
        if isinstance(v, dict):
            return all(numbers_are_plain(x) for x in v.values())
        if isinstance(v, list):
            return all(numbers_are_plain(x) for x in v)
        return v is None or isinstance(v, (bool, int, float, str))
    assert numbers_are_plain(route.payload('g'))
    for key in ('goal_id', 'frame_id', 'map', 'radius', 'd_max', 'start', 'goal', 'length',
                'crosses_0f', 'conduit', 'path', 'segments'):
        assert key in doc, key
    follow = doc['segments'][1]
    for key in ('index', 'type', 'feedback', 'zero_f', 'v_regions', 'regions', 'wall', 'width',
                'min_width', 'length', 'min_length', 'max_length', 'entry', 'exit', 'landmark',
                'openings', 'v_areas', 'path'):
        assert key in follow, key
    assert set(follow['wall']) >= {'id', 'line', 'edges', 'geometry', 'side', 'distance'}
    assert set(follow['entry']) == {'x', 'y', 'yaw'} == set(follow['exit'])
    assert follow['landmark']['kind'] == 'far_wall' and 'bounds' in follow['landmark']
    lo, hi = follow['landmark']['bounds']
    assert hi - lo == pytest.approx(5.0, abs=0.01)             # the far wall's +-2.5 m


def test_the_robots_start_heading_goes_with_the_route_to_the_problem():
    # the first leg steps off the start to the wall-following line (south); the robot faces
    # east: the interpreter's belief must start from the heading the robot has
    from bumpers_ros.instantiate import instantiate, load_library
    m = planner('rooms_hall_l_turn').map
    s = m.robot_start
    route = planner('rooms_hall_l_turn').plan(s[:2], place('rooms_hall_l_turn', 'leg_end'),
                                              start_yaw=s[2] + 2 * np.pi)
    doc = decode(encode(ROUTE_SCHEMA, **route.payload('g')), ROUTE_SCHEMA)
    assert doc['start_yaw'] == pytest.approx(s[2])                  # wrapped
    assert abs(doc['segments'][0]['entry']['yaw'] - s[2]) > 1.0
    plans = instantiate(doc, load_library(config_path('plan_library.yaml')), ROBOT)
    assert plans.problem['route']['start']['yaw'] == pytest.approx(s[2])
    unknown = planner('rooms_hall_l_turn').plan(s[:2], place('rooms_hall_l_turn', 'leg_end'))
    assert unknown.payload('g')['start_yaw'] is None
