"""The conduit search's five rules (seed section 2.5.1) on small hand-made V-region graphs."""

from dataclasses import replace
from types import SimpleNamespace

from bumpers_ros.route.conduit import _search, entering_bound, find_conduit
from bumpers_ros.route.regions import RegionType
from bumpers_ros.route.settings import load_settings
from bumpers_ros.route.spatial import Portal, VRegion

F0, F1, F2, F3 = RegionType.F0, RegionType.F1, RegionType.F2, RegionType.F3
WEIGHTS = load_settings().search


def graph(nodes, links):
    """Build a model stub: nodes {id: (type, region, line, centroid)}, links [(a, b, point)]."""
    vrs = [VRegion(k, region, t, line, 100, c, 1.0) for k, (t, region, line, c) in
           sorted(nodes.items())]
    for a, b, p in links:
        vrs[a].neighbours[b] = Portal(a, b, p, 1.0)
        vrs[b].neighbours[a] = Portal(b, a, p, 1.0)
    return SimpleNamespace(vregions=vrs)


def diamond(upper, lower, start_type=F1, goal_type=F3, upper_y=1.0, lower_y=-1.0):
    """Start 0 at (0, 0) and goal 3 at (10, 0), joined through node 1 (upper) or 2 (lower)."""
    return graph({0: (start_type, 0, 0, (0.0, 0.0)), 1: (upper, 1, 1, (5.0, upper_y)),
                  2: (lower, 2, 2, (5.0, lower_y)), 3: (goal_type, 3, 3, (10.0, 0.0))},
                 [(0, 1, (2.0, upper_y)), (1, 3, (8.0, upper_y)),
                  (0, 2, (2.0, lower_y)), (2, 3, (8.0, lower_y))])


def route(model, w=WEIGHTS):
    return find_conduit(model, (0.0, 0.0), (10.0, 0.0), 0, len(model.vregions) - 1, w)


def test_rule_3_prefers_1f_2f_over_3f():
    model = diamond(F3, F2, upper_y=0.5, lower_y=-0.8)      # the 3F way is shorter
    c = route(model)
    assert c.nodes == [0, 2, 3] and not c.crosses_0f
    # without rule 3 (3F as cheap as 2F) the shorter 3F way wins: the rule decides
    assert route(model, replace(WEIGHTS, weight_3f=WEIGHTS.weight_2f)).nodes == [0, 1, 3]


def test_rule_4_avoids_0f_even_when_it_is_shorter_and_flags_it_when_forced():
    model = diamond(F0, F3, start_type=F2, upper_y=0.1, lower_y=-3.0)
    c = route(model)
    assert c.nodes == [0, 2, 3] and not c.crosses_0f
    # the 0F way is the cheaper one once 0F is allowed at an ordinary rate: only rule 4 stops it
    cheap = replace(WEIGHTS, weight_0f=WEIGHTS.weight_3f)
    assert _search(model, (0.0, 0.0), (10.0, 0.0), 0, 3, cheap, allow_0f=True).nodes == [0, 1, 3]
    only = graph({0: (F2, 0, 0, (0.0, 0.0)), 1: (F0, 1, 1, (5.0, 0.0)),
                  2: (F3, 2, 2, (10.0, 0.0))}, [(0, 1, (2.0, 0.0)), (1, 2, (8.0, 0.0))])
    forced = route(only)
    assert forced.nodes == [0, 1, 2] and forced.crosses_0f


def test_rule_1_orients_in_2f_before_a_long_1f_stretch():
    # from a 1F start: through a 1F node, or a little farther through a 2F node
    model = diamond(F1, F2, upper_y=0.5, lower_y=-0.8)
    assert route(model).nodes == [0, 2, 3]
    assert route(model, replace(WEIGHTS, unoriented=0.0)).nodes == [0, 1, 3]


def test_rule_2_fewest_regions_and_wall_changes():
    # upper: two V-regions of one region and one wall; lower (shorter): two regions, two walls
    model = graph({0: (F2, 0, 0, (0.0, 0.0)), 1: (F2, 1, 0, (3.0, 0.5)),
                   2: (F2, 1, 0, (7.0, 0.5)), 3: (F2, 2, 1, (3.0, -0.3)),
                   4: (F2, 3, 2, (7.0, -0.3)), 5: (F3, 4, 0, (10.0, 0.0))},
                  [(0, 1, (1.5, 0.5)), (1, 2, (5.0, 0.5)), (2, 5, (8.5, 0.5)),
                   (0, 3, (1.5, -0.3)), (3, 4, (5.0, -0.3)), (4, 5, (8.5, -0.3))])
    assert route(model).nodes == [0, 1, 2, 5]
    free = replace(WEIGHTS, region_change=0.0, wall_change=0.0)
    assert route(model, free).nodes == [0, 3, 4, 5]


def test_rule_5_ends_through_3f():
    # the goal lies in a 2F V-region; passing a 3F V-region just before it is preferred
    model = diamond(F2, F3, goal_type=F2, upper_y=0.5, lower_y=-0.6)
    assert route(model).nodes == [0, 2, 3]
    assert route(model, replace(WEIGHTS, end_not_3f=0.0)).nodes == [0, 1, 3]


def test_the_heuristic_bound_is_the_least_entering_cost_and_proves_unreachability():
    model = diamond(F2, F0, goal_type=F3)
    links = [[(nb, p.point, 1.0) for nb, p in v.neighbours.items()] for v in model.vregions]
    is0f = [v.type is F0 for v in model.vregions]
    bound, _ = entering_bound(links, is0f, 3, 0, allow_0f=True)
    assert bound == [2.0, 1.0, 1.0, 0.0]
    cut = graph({0: (F2, 0, 0, (0.0, 0.0)), 1: (F0, 1, 1, (5.0, 0.0)),
                 2: (F3, 2, 2, (10.0, 0.0))}, [(0, 1, (2.0, 0.0)), (1, 2, (8.0, 0.0))])
    assert _search(cut, (0.0, 0.0), (10.0, 0.0), 0, 2, WEIGHTS, allow_0f=False) is None
