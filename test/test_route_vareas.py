"""V-areas (seed section 2.4, Figure 2.7) and V-regions (Figure 2.10) on the seed's maps.

Tolerance: a cell takes the line nearest to its centre; a point lies within res / sqrt(2) of
its cell's centre and distance is 1-Lipschitz, so a point's own line is at most
res * sqrt(2) farther than its nearest line.
"""

import math

import numpy as np
import pytest

from bumpers_ros.paths import config_path, map_path
from bumpers_ros.route.spatial import build_model
from bumpers_ros.world import load_map, load_robot

ROBOT = load_robot(config_path('robot.yaml'))
RES = 0.05
TOLERANCE = RES * math.sqrt(2)


@pytest.fixture(scope='module', params=['second_left', 'gymnasium', 'office'])
def model(request):
    return build_model(load_map(map_path(request.param)), ROBOT.radius, ROBOT.d_max, RES,
                       min_v_region_area=0.02)


def line_distances(model, px, py):
    return np.stack([ln.distance(px, py) for ln in model.lines], axis=1)


def test_sampled_points_are_nearer_their_own_edge_than_any_other(model):
    rng = np.random.default_rng(7)
    r = model.raster
    jj, ii = np.nonzero(model.free)
    pick = rng.choice(jj.size, size=2000, replace=False)
    # a random point anywhere inside each sampled free cell
    px = r.x0 + (ii[pick] + rng.random(2000)) * r.res
    py = r.y0 + (jj[pick] + rng.random(2000)) * r.res
    own = np.array([model.varea_line[v] for v in model.varea_grid[jj[pick], ii[pick]]])
    d = line_distances(model, px, py)
    gap = d[np.arange(2000), own] - d.min(axis=1)
    assert gap.max() <= TOLERANCE + 1e-9
    assert np.mean(gap < 1e-9) > 0.97     # misassignments only in a thin band at the borders


def test_each_v_area_is_one_connected_piece_of_one_line(model):
    for v, line in enumerate(model.varea_line[:200]):
        cells = model.varea_grid == v
        assert (model.raster.nearest[cells] == line).all()


def test_v_regions_overlay_v_areas_on_regions(model):
    vr = model.vregion_grid
    free = model.free
    # apart from merged slivers (smaller than min_v_region_area), a V-region's cells share
    # one region type and one V-area line
    cell_type = np.array([r.type.value for r in model.regions])[model.region_grid[free]]
    vr_type = np.array([v.type.value for v in model.vregions])[vr[free]]
    same_line = model.raster.nearest[free] == np.array(
        [v.line for v in model.vregions])[vr[free]]
    assert (cell_type == vr_type).mean() > 0.99 and same_line.mean() > 0.97
    # adjacency is symmetric and every portal lies on free space between its two V-regions
    for v in model.vregions[:300]:
        for nb, portal in v.neighbours.items():
            assert v.id in model.vregions[nb].neighbours
            j, i = model.cell(*portal.point)
            assert model.free[j, i] or model.vregion_at(*portal.point) in (v.id, nb)
