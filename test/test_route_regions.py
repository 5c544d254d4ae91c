"""Regions and their typing (seed section 2.3), on small synthetic maps and the seed's maps."""

import math

import numpy as np
import pytest
from shapely.geometry import Point

from bumpers_ros.paths import config_path, map_path
from bumpers_ros.route.components import label_components
from bumpers_ros.route.outline import border_segments, label_boxes, label_polygons
from bumpers_ros.route.raster import straight_lines
from bumpers_ros.route.regions import RegionType, TypingRules
from bumpers_ros.route.settings import load_settings, SettingsError
from bumpers_ros.route.spatial import build_model, label_bounds
from bumpers_ros.world import load_map, load_robot, parse_map

ROBOT = load_robot(config_path('robot.yaml'))
R, D = ROBOT.radius, ROBOT.d_max
RES = 0.05


def model_of(walls, start=(0.5, 0.5), **extra):
    doc = {'name': 'synthetic', 'robot_start': list(start), 'walls': walls, **extra}
    return build_model(parse_map(doc), R, D, RES, min_v_region_area=0.02)


def type_at(model, x, y):
    j, i = model.cell(x, y)
    return model.regions[model.region_grid[j, i]].type


def test_a_long_straight_wall_is_2f_and_nothing_in_range_is_0f():
    m = model_of([{'id': 'w', 'points': [[0, 0], [20, 0]]},
                  {'id': 'far', 'points': [[0, 12], [20, 12]]}], start=(10, 1))
    assert type_at(m, 10, 1.0) is RegionType.F2
    assert type_at(m, 10, 6.0) is RegionType.F0


def test_collinear_pieces_that_touch_are_one_wall_a_door_too_but_a_wide_gap_is_a_landmark():
    far = {'id': 'far', 'points': [[0, 12], [20, 12]]}
    touching = model_of([{'id': 'a', 'points': [[0, 0], [10, 0]]},
                         {'id': 'b', 'points': [[10, 0], [20, 0]]}, far], start=(10, 1))
    assert len(straight_lines(touching.map)) == 2
    assert type_at(touching, 10, 1.0) is RegionType.F2
    # a 1 m gap is a door (narrower than door_gap 1.5 m): still one long wall, 2F, the door kept
    door = model_of([{'id': 'a', 'points': [[0, 0], [9.5, 0]]},
                     {'id': 'b', 'points': [[10.5, 0], [20, 0]]}, far], start=(10, 1))
    assert type_at(door, 10, 1.0) is RegionType.F2
    (line,) = [ln for ln in door.lines if ln.wall_id == 'a']
    assert line.doors == [((9.5, 0.0), (10.5, 0.0))] and line.length == pytest.approx(20.0)
    # a 2 m gap is an opening (a corridor's width): two lines, 3F where both are in range
    gap = model_of([{'id': 'a', 'points': [[0, 0], [9.0, 0]]},
                    {'id': 'b', 'points': [[11.0, 0], [20, 0]]}, far], start=(10, 1))
    assert type_at(gap, 10, 1.0) is RegionType.F3
    # a gap that another wall crosses is no door
    crossed = model_of([{'id': 'a', 'points': [[0, 0], [9.5, 0]]},
                        {'id': 'b', 'points': [[10.5, 0], [20, 0]]},
                        {'id': 'x', 'points': [[10.0, -3.0], [10.0, 0.5]]}, far], start=(5, 1))
    assert not any(ln.doors for ln in crossed.lines)


def test_duplicate_and_overlapping_collinear_walls_merge_into_one_line():
    far = {'id': 'far', 'points': [[0, 12], [20, 12]]}
    m = model_of([{'id': 'a', 'points': [[0, 0], [12, 0]]},
                  {'id': 'b', 'points': [[8, 0], [20, 0]]},
                  {'id': 'a_again', 'points': [[20, 0], [0, 0]]}, far], start=(10, 1))
    assert len(m.lines) == 2
    assert type_at(m, 10, 1.0) is RegionType.F2
    assert type_at(m, 10, 1.0) is type_at(model_of([{'id': 'a', 'points': [[0, 0], [20, 0]]},
                                                    far], start=(10, 1)), 10, 1.0)


def test_a_wall_hidden_behind_another_wall_does_not_count():
    # a hallway 2 m wide (1F); behind its north wall, 0.3 m away, a short partition the robot
    # cannot see: without visibility it would make the hallway 3F
    walls = [{'id': 'south', 'points': [[0, 0], [30, 0]]},
             {'id': 'north', 'points': [[0, 2.0], [30, 2.0]]},
             {'id': 'behind', 'points': [[14, 2.3], [16, 2.3]]},
             {'id': 'partition', 'points': [[15, 2.0], [15, 5.0]]}]
    seen = model_of(walls, start=(15, 1))
    assert type_at(seen, 15, 1.0) is RegionType.F1
    doc = {'name': 'synthetic', 'robot_start': [15, 1], 'walls': walls}
    blind = build_model(parse_map(doc), R, D, RES, TypingRules(visibility=False), 0.02)
    assert type_at(blind, 15, 1.0) is RegionType.F3


def test_a_corner_is_3f_and_a_hallway_narrower_than_d_max_is_1f():
    m = model_of([{'id': 'south', 'points': [[0, 0], [30, 0]]},
                  {'id': 'north', 'points': [[0, 2.0], [30, 2.0]]},
                  {'id': 'end', 'points': [[0, 0], [0, 2.0]]}], start=(15, 1))
    assert type_at(m, 15, 1.0) is RegionType.F1
    assert type_at(m, 1.0, 1.0) is RegionType.F3
    hall = next(r for r in m.regions if r.type is RegionType.F1)
    assert hall.width == pytest.approx(2.0)


def test_a_pillar_is_a_landmark_and_polygons_cover_the_cells():
    m = model_of([{'id': 'room', 'points': [[0, 0], [14, 0], [14, 14], [0, 14], [0, 0]]},
                  {'id': 'pillar', 'polygon': [[6.8, 6.8], [7.2, 6.8], [7.2, 7.2], [6.8, 7.2]]}],
                 start=(1, 1))
    assert type_at(m, 7.0, 6.0) is RegionType.F3
    j, i = m.cell(7.0, 7.0)
    assert not m.free[j, i]            # inside the pillar
    reg = m.regions[m.region_grid[m.cell(7.0, 6.0)]]
    assert m.region_polygon(reg.id).area == pytest.approx(reg.area, rel=1e-6)
    assert 'pillar' in reg.walls


def test_every_region_and_v_region_keeps_its_exact_outline():
    m = build_model(load_map(map_path('second_left')), R, D, RES, min_v_region_area=0.02)
    r = m.raster
    for reg in m.regions:
        assert reg.polygon.area == pytest.approx(reg.cells * RES * RES, rel=1e-9)
        assert reg.walls == tuple(dict.fromkeys(m.lines[k].wall_id for k in reg.lines))
    for vr in m.vregions:
        assert m.vregion_polygon(vr.id).area == pytest.approx(vr.cells * RES * RES, rel=1e-9)
    vr = m.vregions[m.vregion_at(16.0, 1.0)]
    assert m.vregion_polygon(vr.id).contains(Point(16.0, 1.0))
    # a cell centre lies in the polygon of its own region and of no other
    rng = np.random.default_rng(3)
    jj, ii = np.nonzero(m.free)
    for k in rng.choice(jj.size, 50, replace=False):
        x, y = r.centre(jj[k], ii[k])
        own = m.region_grid[jj[k], ii[k]]
        inside = [reg.id for reg in m.regions if reg.polygon.contains(Point(x, y))]
        assert inside == [own]


def test_outline_boxes_cover_the_labels_and_borders_separate_them():
    labels = np.array([[0, 0, 1],
                       [0, 0, 1],
                       [-1, 2, 2]])
    lab, boxes = label_boxes(labels)
    cover = np.full(labels.shape, -1)
    for k, (j0, j1, i0, i1) in zip(lab, boxes):
        assert (cover[j0:j1, i0:i1] == -1).all()           # boxes never overlap
        cover[j0:j1, i0:i1] = k
    assert (cover == labels).all() and len(boxes) == 3     # the 2x2 block is one box
    polys = label_polygons(labels, 3, (10.0, 20.0, 0.5))
    assert [p.area for p in polys] == [1.0, 0.5, 0.5]
    assert polys[0].bounds == (10.0, 20.0, 11.0, 21.0)
    segs = border_segments(labels, labels >= 0, (0.0, 0.0, 1.0))
    # the 0|1 border (x 2, y 0..2) and the 0/2 + 1/2 border (y 2, x 1..3) are one run each;
    # nothing is drawn against the background cell
    assert sorted(map(tuple, segs.tolist())) == [(1.0, 2.0, 3.0, 2.0), (2.0, 0.0, 2.0, 2.0)]


def test_free_space_is_the_walls_grown_by_r():
    m = model_of([{'id': 'w', 'points': [[0, 0], [10, 0]]},
                  {'id': 'v', 'points': [[0, 3], [10, 3]]}], start=(5, 1))
    free_y = m.raster.ys[m.free[:, 100]]
    assert free_y.min() >= R and free_y.min() < R + RES
    assert free_y.max() <= 3 - R and free_y.max() > 3 - R - RES


def test_the_seed_maps_type_as_their_figures():
    hall = build_model(load_map(map_path('hall_132')), R, D, RES)
    assert type_at(hall, 10.0, 1.8) is RegionType.F2        # along the south wall
    assert type_at(hall, 2.0, 2.0) is RegionType.F3         # the start corner
    assert type_at(hall, 18.0, 2.0) is RegionType.F3        # the far corner
    gym = build_model(load_map(map_path('gymnasium')), R, D, RES)
    assert type_at(gym, 12.0, 4.2) is RegionType.F0         # the middle, beside the table
    assert type_at(gym, 12.0, 2.0) is RegionType.F2
    second = build_model(load_map(map_path('second_left')), R, D, RES)
    assert type_at(second, 16.0, 1.0) is RegionType.F1      # hallway between the corridors
    assert type_at(second, 9.0, 1.0) is RegionType.F3       # passing the first opening


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_component_labelling_matches_a_flood_fill(seed):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 3, size=(40, 50))
    valid = rng.random((40, 50)) > 0.2
    got, n = label_components(labels, valid)
    # reference: BFS flood fill
    ref = np.full(labels.shape, -1)
    count = 0
    for j0 in range(40):
        for i0 in range(50):
            if not valid[j0, i0] or ref[j0, i0] >= 0:
                continue
            stack = [(j0, i0)]
            ref[j0, i0] = count
            while stack:
                j, i = stack.pop()
                for dj, di in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    a, b = j + dj, i + di
                    if (0 <= a < 40 and 0 <= b < 50 and valid[a, b] and ref[a, b] < 0
                            and labels[a, b] == labels[j, i]):
                        ref[a, b] = count
                        stack.append((a, b))
            count += 1
    assert n == count
    # same partition: a bijection between the two numberings
    pairs = {(int(a), int(b)) for a, b in zip(got[valid], ref[valid])}
    assert len(pairs) == count
    assert (got[~valid] == -1).all()


def test_settings_refuse_bad_values_naming_the_entry(tmp_path):
    good = load_settings()
    assert good.resolution > 0 and good.search.weight_0f > good.search.weight_3f
    text = config_path('route_planner.yaml').read_text()
    bad = tmp_path / 'route.yaml'
    bad.write_text(text.replace('weight_3f: 1.3', 'weight_3f: -1'))
    with pytest.raises(SettingsError, match=r'route\.yaml: search\.weight_3f: -1 must be'):
        load_settings(bad)
    bad.write_text(text.replace('turn_deg:', 'turn_degrees:'))
    with pytest.raises(SettingsError, match='route: unknown key'):
        load_settings(bad)
    assert math.isfinite(good.route.turn_deg)
    assert good.typing.visibility is True and good.typing.door_gap == 1.5
    for old, new, message in [('visibility: true', 'visibility: 1', r'regions\.visibility: 1 '
                                                                    r'is not true or false'),
                              ('door_gap: 1.5', 'door_gap: -0.5', r'regions\.door_gap: -0\.5 '
                                                                  r'must be non-negative'),
                              ('max_cells: 4000000', 'max_cells: 0', r'raster\.max_cells: 0 '
                                                                     r'must be positive'),
                              ('narrow_portal: 2.5', 'narrow_portal: .nan', 'narrow_portal')]:
        assert old in text, old
        bad.write_text(text.replace(old, new))
        with pytest.raises(SettingsError, match=message):
            load_settings(bad)


def test_label_bounds_are_each_labels_cell_bounding_box():
    rng = np.random.default_rng(1)
    grid = rng.integers(-1, 6, size=(30, 40))
    bounds = label_bounds(grid, 6)
    for k in range(6):
        jj, ii = np.nonzero(grid == k)
        assert tuple(bounds[k]) == (jj.min(), jj.max() + 1, ii.min(), ii.max() + 1)
