"""The shipped maps and the office generator: loadable, reachable, built as their figures say.

Every place must be at least the robot radius R from every wall and reachable from the start
through free space with the walls grown by R (seed section 2.5), at the nominal map and at
every end of every uncertain range. The region properties the route planner relies on (which
walls are within D_max where) are checked on the geometry itself.
"""

from itertools import product
import math
from pathlib import Path

import pytest
from shapely.geometry import LineString, Point
from shapely.ops import unary_union
import yaml

from bumpers_ros.paths import config_path
from bumpers_ros.world import load_map, load_robot, MapError, parse_map
from bumpers_ros.world.generate import (BENCHMARK_SIZES, office_floor, office_size_for_segments,
                                        OfficeLayout, placement_problems, segment_count)

ROOT = Path(__file__).resolve().parents[1]
MAPS = sorted((ROOT / 'maps').glob('*.yaml'))
ROBOT = load_robot(config_path('robot.yaml'))
R, D_MAX = ROBOT.radius, ROBOT.d_max


def walls_within(m, x, y, distance=D_MAX):
    """Return the ids of the walls within ``distance`` of a point."""
    p = Point(x, y)
    return {w.id for w in m.walls if w.geometry.distance(p) <= distance}


def extreme_worlds(m):
    """Yield the nominal map and the world at every combination of range ends."""
    yield m
    ends = [[(g.name, lo), (g.name, hi)] for g in m.uncertain for lo, hi in [g.range]]
    for combo in product(*ends):
        if combo:
            yield m.with_amounts(dict(combo))


def test_the_four_maps_ship():
    assert {p.stem for p in MAPS} >= {'hall_132', 'second_left', 'gymnasium', 'office'}
    assert (ROOT / 'maps' / 'second_left.yaml').is_file()   # the default map (paths.py)


@pytest.mark.parametrize('path', MAPS, ids=lambda p: p.stem)
def test_map_loads_and_documents_itself(path):
    m = load_map(path)
    assert m.name == path.stem
    assert m.description
    assert 'start' in m.places and m.places['start'] == m.robot_start
    first = path.read_text().splitlines()[0]
    assert first.startswith(f'# {path.stem}:'), 'each map opens with a comment saying what it is'
    x0, y0, _, _ = m.bounds()
    assert x0 >= 0 and y0 >= 0, 'coordinates stay positive'
    assert all(p.x >= 0 and p.y >= 0 for p in m.places.values())


@pytest.mark.parametrize('path', MAPS, ids=lambda p: p.stem)
def test_places_clear_of_walls_and_connected(path):
    for world in extreme_worlds(load_map(path)):
        assert placement_problems(world, R) == [], world.amounts


def test_placement_check_finds_unreachable_and_crowded_places():
    doc = {'robot_start': [1, 1], 'places': {'start': [1, 1], 'near': [3.0, 1.9],
                                             'shut': [7.0, 1.0]},
           'walls': [{'id': 'box', 'points': [[0, 0], [10, 0], [10, 2], [0, 2], [0, 0.5]]},
                     {'id': 'closet', 'points': [[6, 0], [6, 2]]}]}
    problems = placement_problems(parse_map(doc, 'probe'), R)
    assert any(p.startswith('place near (3, 1.9) is 0.100 m from a wall') for p in problems)
    assert any(p.startswith('place shut is not connected') for p in problems)
    assert not any(p.startswith('place start') for p in problems)
    doc['walls'].append({'id': 'closet_again', 'points': [[6, 2], [6, 0]]})    # a duplicate
    problems = placement_problems(parse_map(doc, 'probe'), R)
    assert any('walls closet and closet_again' in p and 'overlap by 2.000 m' in p
               for p in problems)


# hall_132 (Figure 2.22, section 2.7.10): 3F start corner, a 2F wall-following stretch, 3F end.

def test_hall_132_is_wider_than_d_max_and_2f_along_the_south_wall():
    m = load_map(ROOT / 'maps' / 'hall_132.yaml')
    south, north = m.wall('south').geometry, m.wall('north').geometry
    assert south.distance(north) > D_MAX
    start, end, middle = m.places['start'], m.places['end'], m.places['hall_middle']
    assert walls_within(m, start.x, start.y) == {'south', 'west_end'}        # 3F corner
    assert walls_within(m, middle.x, middle.y) == {'south'}                  # 2F
    assert walls_within(m, end.x, end.y) == {'south', 'far_wall'}            # 3F corner
    assert start.y == end.y, 'start and goal lie on one wall-following line'


def test_hall_132_length_known_within_bounds():
    m = load_map(ROOT / 'maps' / 'hall_132.yaml')
    (group,) = m.uncertain
    assert group.shift == (1.0, 0.0)
    lo, hi = group.range
    for amount in (lo, hi):
        world = m.with_amounts({group.name: amount})
        far = world.wall('far_wall').points[0][0]
        assert far == pytest.approx(19.0 + amount)
        assert world.places['end'].x == pytest.approx(far - 1.0)
        assert world.wall('south').points == ((1.0, 1.0), (far, 1.0))
        assert world.wall('west_end').points == m.wall('west_end').points
    # The 2F stretch (one wall in range) is 12.8 m nominal, with the group's bounds.
    stretch = 18.0 - 2 * D_MAX
    assert 10.0 < stretch + lo < stretch < stretch + hi < 16.0


# second_left (Figures 1.9, 1.13, 5.13): two left corridors, the goal down the second.

def test_second_left_has_two_left_corridors_at_uncertain_positions():
    m = load_map(ROOT / 'maps' / 'second_left.yaml')
    assert {'start', 'first_corridor', 'lab'} <= set(m.places)
    north_wall = unary_union([m.wall(w).geometry for w in
                              ('hall_north_a', 'hall_north_b', 'hall_north_c')])
    north_line = LineString([(0, 3), (30, 3)])
    openings = sorted(north_line.difference(north_wall).geoms, key=lambda g: g.bounds[0])
    assert [(g.bounds[0], g.bounds[2]) for g in openings] == [(8.0, 10.0), (23.75, 25.75)]
    groups = {g.name: g for g in m.uncertain}
    assert set(groups) == {'first_corridor', 'second_corridor'}
    lab = m.places['lab']
    assert groups['second_corridor'].contains(lab) and not groups['first_corridor'].contains(lab)
    assert not any(g.contains(m.robot_start) for g in m.uncertain)
    lo, hi = groups['second_corridor'].range
    for amount in (lo, hi):
        world = m.with_amounts({'second_corridor': amount})
        assert world.wall('corr2_west').points[0] == (23.75 + amount, 3.0)
        assert world.places['lab'].x == pytest.approx(24.75 + amount)
        assert world.wall('hall_north_b').points == ((10.0, 3.0), (23.75 + amount, 3.0))
    start = m.places['start']          # in the hallway, 1 m off the followed wall, past the
    assert walls_within(m, start.x, start.y, 1.01) == {'hall_south'}   # west end's D_max
    assert 'hall_west' not in walls_within(m, start.x, start.y, 2.6)


def test_second_left_lab_is_down_the_second_corridor():
    m = load_map(ROOT / 'maps' / 'second_left.yaml')
    lab = m.places['lab']
    west, east = m.wall('corr2_west').points[0][0], m.wall('corr2_east').points[0][0]
    assert west < lab.x < east and lab.y > 3.0 + D_MAX
    assert 1.8 <= east - west <= 2.5, 'corridors about 2 m wide'


# gymnasium (Figure 2.9): the middle is 0F; the straight line between the doors crosses it.

def test_gymnasium_middle_is_0f_and_the_straight_line_crosses_it():
    m = load_map(ROOT / 'maps' / 'gymnasium.yaml')
    a, b = m.places['west_door'], m.places['east_door']
    assert walls_within(m, (a.x + b.x) / 2, (a.y + b.y) / 2) == set()
    line = LineString([(a.x, a.y), (b.x, b.y)])
    zero_f = line.difference(m.obstacles().buffer(D_MAX))
    assert zero_f.length > 14.0
    table = m.wall('table')
    assert table.closed and table.geometry.centroid.distance(Point(12.0, 8.0)) < 1e-9
    south, north = m.wall('south'), m.wall('north')
    assert south.geometry.length == 20.0 and north.geometry.distance(south.geometry) == 14.0
    assert m.surface_at(12.0, 13.5) == 'carpet' and m.surface_at(a.x, a.y) == 'tile'


# office: generated, realistic, several hundred segments.

def test_office_is_a_realistic_floor():
    m = load_map(ROOT / 'maps' / 'office.yaml')
    assert len(m.edges()) >= 300
    rooms = [p for p in m.places if p.startswith('room_')]
    assert len(rooms) >= 12 and len(m.places) >= 12
    assert {'lobby', 'corridor_1', 'start'} <= set(m.places)
    assert any(w.id.startswith('lobby_pillar') for w in m.walls)
    assert sum(1 for w in m.walls if w.closed) >= len(rooms)     # furniture in every room


def test_office_yaml_is_what_the_script_generates():
    shipped = yaml.safe_load((ROOT / 'maps' / 'office.yaml').read_text())
    generated = office_floor(4, 4, seed=7, name='office')
    for key in ('walls', 'places', 'floors', 'robot_start'):
        assert shipped[key] == generated[key], key


@pytest.mark.parametrize('target', sorted(BENCHMARK_SIZES))
def test_generator_benchmark_sizes(target):
    rooms_x, rooms_y = BENCHMARK_SIZES[target]
    doc = office_floor(rooms_x, rooms_y, seed=0)
    assert abs(segment_count(doc) - target) <= 0.1 * target
    m = parse_map(doc, f'office {rooms_x}x{rooms_y}')
    assert len(m.edges()) == segment_count(doc)
    assert placement_problems(m, R) == []


def test_generator_size_search_matches_the_table():
    for target in (50, 200):
        assert office_size_for_segments(target) == BENCHMARK_SIZES[target]
    counts = [segment_count(office_floor(n, n)) for n in (1, 2, 4)]
    assert counts == sorted(counts) and counts[-1] > 5 * counts[0]


def test_generator_is_deterministic_and_seeded():
    assert office_floor(3, 2, seed=5) == office_floor(3, 2, seed=5)
    a, b = office_floor(3, 2, seed=5), office_floor(3, 2, seed=6)
    assert a['walls'] != b['walls'] and a['places'] != b['places']


@pytest.mark.parametrize('rooms_x, rooms_y, seed', [(1, 1, 0), (2, 3, 1), (3, 2, 2), (1, 4, 3)])
def test_generated_floors_are_valid_and_connected(rooms_x, rooms_y, seed):
    doc = office_floor(rooms_x, rooms_y, seed)
    m = parse_map(doc, 'generated')
    assert placement_problems(m, R) == []
    assert len([p for p in m.places if p.startswith('room_')]) == rooms_x * rooms_y
    assert all(len(w.points) == 2 for w in m.walls if not w.closed)


def test_generated_doors_fit_the_robot():
    doc = office_floor(2, 2, seed=4)
    walls = unary_union([LineString(w['points']) for w in doc['walls'] if 'points' in w])
    # A room's place stands 1.2 m inside its door, facing in (yaw +-pi/2): the door is the
    # gap in the wall 1.2 m behind it, and must be at least 0.9 m wide.
    for name, (x, y, yaw) in doc['places'].items():
        if name.startswith('room_'):
            door_y = y - 1.2 * math.copysign(1.0, yaw)
            probe = LineString([(x - 2.0, door_y), (x + 2.0, door_y)])
            rest = probe.difference(walls)
            gap = [g for g in getattr(rest, 'geoms', [rest])
                   if g.distance(Point(x, door_y)) < 1e-6]
            assert gap and gap[0].length >= 0.9, name


@pytest.mark.parametrize('kwargs, message', [
    ({'door_width': 0.8}, 'door_width'),
    ({'corridor_width': 1.5}, 'corridor_width'),
    ({'room_width': 3.0}, 'rooms must be'),
])
def test_generator_refuses_layouts_the_robot_cannot_use(kwargs, message):
    with pytest.raises(ValueError, match=message):
        office_floor(2, 2, layout=OfficeLayout(**kwargs))
    with pytest.raises(ValueError, match='positive integers'):
        office_floor(0, 2)


def test_bad_generated_document_is_refused_by_the_loader():
    doc = office_floor(1, 1)
    doc['places']['lost'] = doc['walls'][0]['points'][0]
    with pytest.raises(MapError, match=r'places.lost: .* lies inside a wall'):
        parse_map(doc, 'generated')
