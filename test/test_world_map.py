"""The map loader (docs/maps.md): every refusal names the file, the entry and the reason.

Also the true world of an uncertain map (``with_amounts``), floor surfaces and goal parsing.
"""

import math
import textwrap

import pytest

from bumpers_ros.world import load_map, MapError, parse_map, Pose2D

GOOD = """\
name: tiny
robot_start: [1.0, 1.0, 0.0]
places: {start: [1.0, 1.0, 0.0], lab: [8.0, 1.5, 1.5708]}
walls:
  - {id: south, points: [[0, 0], [10, 0]]}
  - {id: north, points: [[0, 3], [10, 3]]}
  - {id: pillar, polygon: [[5, 1], [5.5, 1], [5.5, 1.5], [5, 1.5]]}
floors:
  - {surface: carpet, polygon: [[0, 0], [4, 0], [4, 3], [0, 3]]}
  - {surface: rug, polygon: [[2, 0], [3, 0], [3, 3], [2, 3]]}
uncertain:
  - name: east
    area: [[7, -1], [11, -1], [11, 4], [7, 4]]
    shift: [1.0, 0.0]
    range: [-1.0, 2.0]
"""


def write(tmp_path, text, name='map.yaml'):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def refusal(tmp_path, text) -> MapError:
    """Load a map that must be refused; return the error."""
    path = write(tmp_path, text)
    with pytest.raises(MapError) as info:
        load_map(path)
    assert info.value.source == str(path)
    assert str(info.value).startswith(f'{path}: {info.value.entry}: ')
    return info.value


def replace(old, new):
    assert old in GOOD
    return GOOD.replace(old, new)


def test_good_map_loads_with_every_part(tmp_path):
    m = load_map(write(tmp_path, GOOD))
    assert m.name == 'tiny'
    assert m.robot_start == Pose2D(1.0, 1.0, 0.0)
    assert set(m.places) == {'start', 'lab'}
    assert [w.id for w in m.walls] == ['south', 'north', 'pillar']
    assert m.wall('pillar').closed and not m.wall('south').closed
    assert [e.id for e in m.wall('pillar').edges()] == ['pillar:0', 'pillar:1', 'pillar:2',
                                                        'pillar:3']
    assert len(m.edges()) == 6
    assert m.bounds() == (0.0, 0.0, 10.0, 3.0)
    assert m.group('east').range == (-1.0, 2.0)


@pytest.mark.parametrize('old, new, entry, reason', [
    ('name: tiny', 'name: tiny\ncolour: red', 'map', 'unknown key(s) colour'),
    ('{id: south, points', '{id: south, thickness: 0.1, points', 'walls[0] (south)',
     'unknown key(s) thickness'),
    ('{surface: carpet, polygon', '{surface: carpet, texture: soft, polygon', 'floors[0]',
     'unknown key(s) texture'),
    ('    shift: [1.0, 0.0]', '    shift: [1.0, 0.0]\n    direction: east', 'uncertain[0] (east)',
     'unknown key(s) direction'),
])
def test_unknown_keys_are_named(tmp_path, old, new, entry, reason):
    err = refusal(tmp_path, replace(old, new))
    assert err.entry == entry
    assert reason in err.reason
    assert 'allowed:' in err.reason


def test_polygon_that_crosses_itself(tmp_path):
    err = refusal(tmp_path, replace('[[5, 1], [5.5, 1], [5.5, 1.5], [5, 1.5]]',
                                    '[[5, 1], [5.5, 1.5], [5.5, 1], [5, 1.5]]'))
    assert err.entry == 'walls[2] (pillar).polygon'
    assert err.reason == 'polygon crosses itself'


def test_polyline_that_crosses_itself(tmp_path):
    err = refusal(tmp_path, replace('[[0, 3], [10, 3]]', '[[0, 3], [4, 3], [4, 4], [2, 2]]'))
    assert err.entry == 'walls[1] (north).points'
    assert 'crosses itself' in err.reason


def test_start_inside_a_wall(tmp_path):
    err = refusal(tmp_path, replace('robot_start: [1.0, 1.0, 0.0]', 'robot_start: [5.2, 1.2]'))
    assert err.entry == 'robot_start'
    assert 'lies inside a wall' in err.reason


def test_place_inside_or_on_a_wall(tmp_path):
    err = refusal(tmp_path, replace('lab: [8.0, 1.5, 1.5708]', 'lab: [8.0, 3.0]'))
    assert err.entry == 'places.lab'
    assert '(8, 3) lies inside a wall' in err.reason


def test_empty_file(tmp_path):
    err = refusal(tmp_path, '')
    assert err.entry == 'file'
    assert 'walls' in err.reason


@pytest.mark.parametrize('walls', ['walls: []', 'walls:', ''])
def test_map_without_walls(tmp_path, walls):
    err = refusal(tmp_path, f'name: bare\nrobot_start: [1, 1]\n{walls}\n')
    assert err.entry == 'walls'
    assert err.reason == 'the map has no walls'


def test_uncertain_area_not_a_simple_polygon(tmp_path):
    err = refusal(tmp_path, replace('[[7, -1], [11, -1], [11, 4], [7, 4]]',
                                    '[[7, -1], [11, 4], [11, -1], [7, 4]]'))
    assert err.entry == 'uncertain[0] (east).area'
    assert err.reason == 'polygon crosses itself'


def test_uncertain_area_without_area(tmp_path):
    err = refusal(tmp_path, replace('[[7, -1], [11, -1], [11, 4], [7, 4]]',
                                    '[[7, -1], [9, -1], [11, -1]]'))
    assert err.entry == 'uncertain[0] (east).area'
    assert err.reason == 'polygon has no area'


@pytest.mark.parametrize('shift', ['[1.0, 1.0]', '[0, 0]', '[2, 0]'])
def test_shift_not_a_unit_vector(tmp_path, shift):
    err = refusal(tmp_path, replace('shift: [1.0, 0.0]', f'shift: {shift}'))
    assert err.entry == 'uncertain[0] (east).shift'
    assert 'is not a unit vector' in err.reason


def test_range_inverted(tmp_path):
    err = refusal(tmp_path, replace('range: [-1.0, 2.0]', 'range: [2.0, -1.0]'))
    assert err.entry == 'uncertain[0] (east).range'
    assert err.reason == '[2, -1] is inverted (min > max)'


@pytest.mark.parametrize('old, new, entry', [
    ('[[0, 0], [10, 0]]', '[[0, 0], [ten, 0]]', 'walls[0] (south).points[1]'),
    ('[[0, 0], [10, 0]]', '[[0, 0], [.nan, 0]]', 'walls[0] (south).points[1]'),
    ('[[0, 0], [10, 0]]', '[[0, 0], [true, 0]]', 'walls[0] (south).points[1]'),
    ('robot_start: [1.0, 1.0, 0.0]', 'robot_start: [1.0, .inf]', 'robot_start'),
    ('lab: [8.0, 1.5, 1.5708]', 'lab: [8.0, 1.5, north]', 'places.lab'),
    ('range: [-1.0, 2.0]', 'range: [-1.0, .nan]', 'uncertain[0] (east).range'),
    ('shift: [1.0, 0.0]', 'shift: [one, 0.0]', 'uncertain[0] (east).shift'),
])
def test_non_numbers_and_nan_are_refused(tmp_path, old, new, entry):
    err = refusal(tmp_path, replace(old, new))
    assert err.entry == entry
    assert 'is not a finite number' in err.reason


@pytest.mark.parametrize('old, new, entry, reason', [
    ('[[0, 0], [10, 0]]', '[[0, 0], [10, 0, 1]]', 'walls[0] (south).points[1]',
     'is not an [x, y] point'),
    ('[[0, 0], [10, 0]]', '[[0, 0], [0, 0]]', 'walls[0] (south).points[1]',
     'repeats the point before it'),
    ('{id: north, points', '{id: south, points', 'walls[1] (south)', 'duplicate wall id'),
    ('{id: north, points: [[0, 3], [10, 3]]}', '{id: north}', 'walls[1] (north)',
     'exactly one of'),
    ('lab: [8.0, 1.5, 1.5708]', 'lab: 8.0', 'places.lab', 'is not [x, y] or [x, y, yaw]'),
    ('{id: pillar, polygon', '{id: pillar, specular: maybe, polygon',
     'walls[2] (pillar).specular', 'must be true or false'),
])
def test_malformed_entries_are_named(tmp_path, old, new, entry, reason):
    err = refusal(tmp_path, replace(old, new))
    assert err.entry == entry
    assert reason in err.reason


@pytest.mark.parametrize('key, value', [('floors', 'carpet'), ('uncertain', 'east')])
def test_sections_that_are_not_lists(tmp_path, key, value):
    text = f'robot_start: [1, 1]\nwalls:\n  - {{points: [[0, 0], [5, 0]]}}\n{key}: {value}\n'
    err = refusal(tmp_path, text)
    assert err.entry == key
    assert 'must be a list' in err.reason


def test_missing_file(tmp_path):
    path = tmp_path / 'nowhere.yaml'
    with pytest.raises(MapError) as info:
        load_map(path)
    assert str(info.value).startswith(f'{path}: file: cannot be read')


def test_bad_yaml(tmp_path):
    err = refusal(tmp_path, 'walls: [[0, 0], [1, 1]\nplaces: {a: [1, 2]')
    assert err.entry == 'file'
    assert 'is not valid YAML' in err.reason


def test_parse_map_names_its_source():
    with pytest.raises(MapError, match=r'^generated: walls: the map has no walls$'):
        parse_map({'robot_start': [1, 1], 'walls': []}, 'generated')


# The true world of an uncertain map.

def test_with_amounts_stretches_translates_and_moves_places(tmp_path):
    text = replace('{id: pillar,', '{id: box, polygon: [[8, 2], [8.5, 2], [8.5, 2.5], [8, 2.5]]}\n'
                   '  - {id: pillar,')
    m = load_map(write(tmp_path, text))
    world = m.with_amounts({'east': 1.5})
    # South and north cross the area's border: the east end moves, the west end stays.
    assert world.wall('south').points == ((0.0, 0.0), (11.5, 0.0))
    assert world.wall('north').points == ((0.0, 3.0), (11.5, 3.0))
    # The box lies inside the area: it translates whole.
    assert world.wall('box').points == ((9.5, 2.0), (10.0, 2.0), (10.0, 2.5), (9.5, 2.5))
    # The pillar and the start lie outside: unchanged.
    assert world.wall('pillar').points == m.wall('pillar').points
    assert world.robot_start == m.robot_start
    assert world.places['lab'] == Pose2D(9.5, 1.5, 1.5708)
    assert world.places['start'] == m.places['start']
    assert world.amounts == {'east': 1.5}
    # The nominal map is untouched (frozen dataclasses, new tuples).
    assert m.wall('south').points == ((0.0, 0.0), (10.0, 0.0))
    assert m.places['lab'] == Pose2D(8.0, 1.5, 1.5708)


def test_with_amounts_at_the_range_ends_and_through_load_map(tmp_path):
    path = write(tmp_path, GOOD)
    low = load_map(path, amounts={'east': -1.0})
    assert low.places['lab'].x == pytest.approx(7.0)
    assert low.wall('south').points[1] == (9.0, 0.0)
    high = load_map(path).with_amounts({'east': 2.0})
    assert high.places['lab'].x == pytest.approx(10.0)


@pytest.mark.parametrize('amount', [-1.01, 2.5, math.inf])
def test_with_amounts_refuses_amounts_out_of_range(tmp_path, amount):
    m = load_map(write(tmp_path, GOOD))
    with pytest.raises(MapError) as info:
        m.with_amounts({'east': amount})
    assert info.value.entry == 'uncertain east'
    assert 'outside its range [-1.0, 2.0]' in info.value.reason


def test_with_amounts_refuses_an_unknown_group(tmp_path):
    m = load_map(write(tmp_path, GOOD))
    with pytest.raises(MapError) as info:
        m.with_amounts({'west': 0.5})
    assert info.value.entry == 'uncertain west'
    assert 'no such group' in info.value.reason and 'east' in info.value.reason


def test_surface_at(tmp_path):
    m = load_map(write(tmp_path, GOOD))
    assert m.surface_at(1.0, 1.0) == 'carpet'
    assert m.surface_at(2.5, 1.0) == 'rug'      # the later patch wins where they overlap
    assert m.surface_at(4.0, 1.0) == 'carpet'   # a patch's border belongs to it
    assert m.surface_at(6.0, 1.0) == 'tile'     # the default surface
    other = load_map(write(tmp_path, 'default_surface: concrete\n' + GOOD, 'other.yaml'))
    assert other.surface_at(6.0, 1.0) == 'concrete'


def test_resolve_place(tmp_path):
    m = load_map(write(tmp_path, GOOD))
    assert m.resolve_place('lab') == Pose2D(8.0, 1.5, 1.5708)
    assert m.resolve_place(' start ') == Pose2D(1.0, 1.0, 0.0)
    assert m.resolve_place('2.5,1') == Pose2D(2.5, 1.0, 0.0)
    assert m.resolve_place('2.5, 1, 3.14') == Pose2D(2.5, 1.0, 3.14)
    for bad in ['kitchen', '1', '1,2,3,4', '1,nan', 'x,y']:
        with pytest.raises(MapError) as info:
            m.resolve_place(bad)
        assert 'known: lab, start' in info.value.reason


def test_point_in_wall(tmp_path):
    m = load_map(write(tmp_path, GOOD))
    assert m.point_in_wall(5.2, 1.2)                   # inside the pillar
    assert m.point_in_wall(3.0, 0.1, clearance=0.2)    # too near the south wall
    assert not m.point_in_wall(3.0, 1.5, clearance=0.2)


def test_duplicate_and_overlapping_collinear_walls_are_warned_about(tmp_path):
    assert load_map(write(tmp_path, GOOD)).warnings == ()
    doc = {'robot_start': [1, 1], 'walls': [
        {'id': 'south', 'points': [[0, 0], [10, 0]]},
        {'id': 'south_copy', 'points': [[10, 0], [4, 0]]},       # overlaps 6 m, reversed
        {'id': 'touching', 'points': [[10, 0], [12, 0]]},        # meets end to end: fine
        {'id': 'parallel', 'points': [[0, 0.5], [10, 0.5]]},     # not collinear: fine
        {'id': 'box', 'polygon': [[5, 2], [6, 2], [6, 3], [5, 3]]}]}
    m = parse_map(doc, 'dup.yaml')
    assert len(m.warnings) == 1
    (text,) = m.warnings
    assert text.startswith('dup.yaml: walls south and south_copy') and 'overlap by 6.000 m' in text
