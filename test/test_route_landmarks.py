"""Segments as a robot with one sonar would be told them (issue 8): visibility, doors, landmarks.

Each hallway map's route is checked against the segment list a person would write down: the
hallway followed to its corner or to the n-th opening, the turn, the next stretch to the wall
ahead, the goal. The office's routes are short follow-wall stretches between turns.
"""

import math
import random

import pytest

from bumpers_ros.paths import config_path, map_path
from bumpers_ros.route.planner import RoutePlanner, RouteRefusal
from bumpers_ros.route.regions import TypingRules
from bumpers_ros.route.settings import load_settings
from bumpers_ros.world import load_map, load_robot, MapError, parse_map

ROBOT = load_robot(config_path('robot.yaml'))
R, D = ROBOT.radius, ROBOT.d_max
SLACK = 0.1          # m: a landmark ahead is seen within D_max of the segment's end (2 cells)
_planners = {}


def planner(name):
    if name not in _planners:
        _planners[name] = RoutePlanner(load_map(map_path(name)), R, D)
    return _planners[name]


def route_between(name, a, b):
    pl = planner(name)
    return pl.plan(pl.map.places[a][:2], pl.map.places[b][:2])


def summary(route):
    """(type, feedback, followed wall, side, landmark kind, side, n, wall ahead) per segment."""
    out = []
    for s in route.segments:
        lm = s.landmark
        wall = s.wall.wall_id if s.feedback == 'follow_wall' else None
        out.append((s.type.value, s.feedback, wall, s.side if wall else None, lm['kind'],
                    lm.get('side'), lm.get('n'), (lm.get('wall') or {}).get('id')))
    return out


def test_l_turn_after_a_hall_lined_with_rooms_follows_the_hall_to_the_corner():
    route = route_between('rooms_hall_l_turn', 'start', 'leg_end')
    assert summary(route) == [
        ('1F', 'follow_wall', 'hall_south', 'right', 'corner', 'left', None, 'east'),
        ('3F', 'track_landmark', None, None, 'region_change', None, None, None),
        ('1F', 'follow_wall', 'east', 'right', 'far_wall', None, None, 'leg_end'),
        ('3F', 'track_landmark', None, None, 'goal', None, None, None)]
    hall = route.segments[0].as_dict()
    # the three room doors on the left, each a landmark with its place along the segment
    doors = hall['doors']['left']
    assert [d['n'] for d in doors] == [1, 2, 3] and hall['doors']['right'] == []
    assert [round(d['centre'][0] * 2) / 2 for d in doors] == [3.0, 9.0, 15.0]
    assert all(d['wall'] == 'hall_north_1' and d['gap'] == pytest.approx(1.0) for d in doors)
    # the door-studded wall is one long wall: the hallway is 1F all along, and no landmark
    # names a wall the sonar cannot see from the hallway (partitions, the cabinet, the rooms)
    hidden = {'partition_1', 'partition_2', 'rooms_back', 'cabinet', 'leg_west'}
    for s in route.segments[:2]:
        lm = s.as_dict()['landmark']
        named = [w['id'] for w in lm.get('gained', []) + lm.get('lost', [])]
        named += [(lm.get('wall') or {}).get('id')]
        assert not hidden & set(named), (s.index, named)
    assert route.segments[0].length > 14.0


def test_without_visibility_the_hall_lined_with_rooms_is_not_one_stretch():
    settings = load_settings(config_path('route_planner.yaml'))
    blind = RoutePlanner(load_map(map_path('rooms_hall_l_turn')), R, D,
                         type(settings)(settings.resolution, settings.min_v_region_area,
                                        TypingRules(visibility=False, door_gap=0.0),
                                        settings.search, settings.route, settings.max_cells))
    m = blind.map
    route = blind.plan(m.places['start'][:2], m.places['leg_end'][:2])
    first = route.segments[0]
    assert first.type.value == '3F' or first.length < 10.0


def test_third_branch_on_the_right_counts_three_openings():
    route = route_between('three_branches_right', 'start', 'third')
    assert summary(route) == [
        ('1F', 'follow_wall', 'hall_north', 'left', 'opening', 'right', 3, None),
        ('3F', 'track_landmark', None, None, 'region_change', None, None, None),
        ('1F', 'follow_wall', 'b3_east', 'left', 'far_wall', None, None, 'b3_end'),
        ('3F', 'track_landmark', None, None, 'goal', None, None, None)]
    first = route.segments[0]
    lm = first.landmark
    assert [o['n'] for o in lm['openings']] == [1, 2, 3]
    assert [o['centre'][0] for o in lm['openings']] == pytest.approx([7.0, 14.0, 21.0], abs=0.3)
    # the third corridor moves +-1 m: its opening's bounds and the segment's length with it
    assert lm['bounds'][1] - lm['bounds'][0] == pytest.approx(2.0, abs=0.02)
    assert first.max_length - first.min_length == pytest.approx(2.0, abs=0.02)
    assert all(not o['door'] for o in lm['openings'])       # 2 m corridors are no doors


def test_office_route_is_short_follow_wall_stretches_ended_by_corners_openings_doors():
    route = route_between('office', 'lobby', 'room_404')
    kinds = summary(route)
    assert [k[0] for k in kinds] == ['3F', '1F', '3F', '1F', '3F']
    assert kinds[1][:4] == ('1F', 'follow_wall', 'wall_v0000', 'left')     # the spine
    assert kinds[1][4:7] == ('opening', 'right', 2)                         # corridor 2
    assert kinds[3][4:7] == ('door', 'left', 4)                             # room 404's door
    door = route.segments[3].landmark['door']
    assert door['geometry'] == [[20.15, 23.5], [21.15, 23.5]]
    assert route.segments[-1].landmark['kind'] == 'goal'
    assert all(s.length <= 20.0 for s in route.segments)       # no longer than a corridor


def test_office_routes_follow_walls_with_short_3f_stretches():
    pl = planner('office')
    names = sorted(pl.map.places)
    rng = random.Random(3)
    follow = 0
    for _ in range(12):
        a, b = rng.sample(names, 2)
        route = pl.plan(pl.map.places[a][:2], pl.map.places[b][:2])
        for s in route.segments:
            assert s.length <= 20.5, (a, b, s.index, s.length)
            if s.feedback == 'track_landmark':
                assert s.length < 9.0, (a, b, s.index, s.length)
            follow += s.feedback == 'follow_wall'
    assert follow >= 12


@pytest.mark.parametrize('name,a,b', [('rooms_hall_l_turn', 'start', 'leg_end'),
                                      ('three_branches_right', 'start', 'third'),
                                      ('office', 'lobby', 'room_404'),
                                      ('second_left', 'start', 'lab'),
                                      ('hall_132', 'start', 'end')])
def test_every_wall_ahead_that_ends_a_segment_is_within_sonar_range(name, a, b):
    route = route_between(name, a, b)
    for s in route.segments:
        lm = s.landmark
        if lm['kind'] in ('far_wall', 'corner'):
            assert lm['range'] <= D + SLACK, (s.index, lm)
            # ahead: along the direction of travel at the segment's end, not along its chord
            hit = (s.exit.x + math.cos(s.exit.yaw) * lm['range'],
                   s.exit.y + math.sin(s.exit.yaw) * lm['range'])
            if s.feedback == 'track_landmark':
                (x0, y0), (x1, y1) = lm['wall']['geometry']
                cross = abs((x1 - x0) * (hit[1] - y0) - (y1 - y0) * (hit[0] - x0))
                assert cross / math.hypot(x1 - x0, y1 - y0) < 0.1, (s.index, hit, lm)


def test_degenerate_maps_are_refused_with_a_reason():
    cramped = {'name': 'cramped', 'robot_start': [1.5, 0.15],      # 0.3 m: narrower than 2R
               'walls': [{'id': 'a', 'points': [[0, 0], [3, 0]]},
                         {'id': 'b', 'points': [[0, 0.3], [3, 0.3]]}]}
    with pytest.raises(MapError, match='span 3 m x 0.3 m: no room for a robot 0.457 m'):
        RoutePlanner(parse_map(cramped), R, D)
    solid = {'name': 'solid', 'robot_start': [-1.0, -1.0],          # one block, nothing else
             'walls': [{'id': 'block', 'polygon': [[0, 0], [3, 0], [3, 3], [0, 3]]}]}
    with pytest.raises(MapError, match='no free space'):
        RoutePlanner(parse_map(solid), R, D)
    one_line = {'name': 'one_line', 'robot_start': [1.0, 1.0],      # all walls on one line
                'walls': [{'id': 'a', 'points': [[0, 0], [5, 0]]},
                          {'id': 'b', 'points': [[6, 0], [9, 0]]}]}
    with pytest.raises(MapError, match=r'span 9 m x 0 m: no room'):
        RoutePlanner(parse_map(one_line), R, D)
    far_apart = {'name': 'far_apart', 'robot_start': [0.5, 0.5],
                 'walls': [{'id': 'a', 'points': [[0, 0], [1, 0]]},
                           {'id': 'b', 'points': [[100, 100], [101, 100]]}]}
    with pytest.raises(MapError, match=r'4,0\d\d,\d\d\d cells.*max_cells'):
        RoutePlanner(parse_map(far_apart), R, D)


def test_region_polygons_are_built_on_first_request():
    pl = RoutePlanner(load_map(map_path('hall_132')), R, D)
    regions = pl.model.regions
    assert all(reg._polygon is None for reg in regions)
    area = regions[0].polygon.area
    assert area == pytest.approx(regions[0].area)
    assert all(reg._polygon is not None for reg in regions)        # built all at once


def test_tolerance_is_the_distance_to_the_nearest_free_point():
    pl = planner('second_left')
    goal = (15.0, 3.0 - (R - 0.2))           # 0.2 m short of the walls grown by R
    route = pl.plan((3.0, 1.0), goal, tolerance=0.5)
    moved = math.dist(route.points[-1], goal)
    assert moved == pytest.approx(0.2, abs=0.005)
    assert pl.plan((3.0, 1.0), goal, tolerance=math.inf).points[-1] == route.points[-1]
    with pytest.raises(RouteRefusal) as err:
        pl.plan((3.0, 1.0), goal, tolerance=0.15)
    assert err.value.kind == 'in_wall'
    for bad in (-0.1, math.nan, 'far', True):
        with pytest.raises(RouteRefusal) as err:
            pl.plan((3.0, 1.0), goal, tolerance=bad)
        assert err.value.kind == 'bad_tolerance'


def test_start_equal_to_goal_is_refused_as_already_there():
    with pytest.raises(RouteRefusal) as err:
        planner('second_left').plan((3.0, 1.0), (3.0, 1.0))
    assert err.value.kind == 'already_there'


@pytest.mark.parametrize('specular', [False, True])
def test_a_glancing_specular_wall_ahead_is_no_landmark(specular):
    # an L-turn: the 3F corner stretch ends facing the outer wall at 68.5 deg from its
    # normal. Plain, it echoes and is the corner; glass (echoes only up to 30 deg) is not
    doc = {'name': 'ell', 'robot_start': [3.0, 1.0],
           'walls': [{'id': 'outer', 'points': [[0, 0], [20, 0], [20, 20]],
                      'specular': specular},
                     {'id': 'inner', 'points': [[0, 3], [17, 3], [17, 20]]},
                     {'id': 'west', 'points': [[0, 0], [0, 3]]},
                     {'id': 'top', 'points': [[17, 20], [20, 20]]}]}
    pl = RoutePlanner(parse_map(doc), R, D, specular_max_incidence=math.radians(30.0))
    route = pl.plan((3.0, 1.0), (18.5, 17.0))
    turn = next(s for s in route.segments if s.feedback == 'track_landmark')
    lm = turn.landmark
    if specular:
        assert lm['kind'] == 'region_change'
    else:
        assert lm['kind'] == 'corner' and lm['side'] == 'left' and lm['wall']['id'] == 'outer'
        assert lm['incidence_deg'] > 30.0
