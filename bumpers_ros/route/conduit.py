"""The conduit: a chain of adjacent V-regions from start to goal (seed section 2.5.1, step 2).

A best-first search (weighted A*: the straight-line distance to the goal times the cheapest
rate times ``heuristic_weight``) over the V-region adjacency graph. A search label is a V-region
entered at a portal point; its cost encodes the five rules of section 2.5.1:

1. orient early: each metre of 0F/1F travel before the first 2F/3F V-region costs
   ``unoriented`` extra (a 1F region is ambiguous until the robot knows its orientation);
2. fewest regions: each region entered costs ``region_change``, each V-region
   ``v_region_change``, and each change of V-area ``wall_change`` (the robot keeps track of
   one wall as long as it can instead of crossing to another);
3. prefer 1F/2F: distance costs ``weight_1f``/``weight_2f`` per metre, ``weight_3f`` in 3F;
4. no 0F: 0F V-regions are left out of the first search; only when it finds nothing is the
   search repeated with them (``weight_0f`` per metre) and the conduit flagged;
5. end in 3F: each metre between the last 3F V-region and the goal costs ``end_not_3f``.

A V-region narrower than ``narrow_width`` (its inscribed diameter) costs ``narrow_weight``
extra per metre: a sliver along a wall cannot be followed by a robot that drifts (2.6.1).

Rule 5 makes a label's cost depend on its history (the distance since the last 3F), so the
labels reaching a V-region are kept unless another is at least as good in cost, tail and
orientation (Pareto labels). Labels are ordered by cost plus the heuristic (the tail's cost
is only charged when a route completes, since a later 3F V-region may still reset it); with
``heuristic_weight`` 1 the heuristic is a lower bound and the first completed route popped
is the cheapest.
"""

from dataclasses import dataclass
import heapq
import itertools
import math
from typing import Dict, List, Optional, Tuple

from bumpers_ros.route.regions import RegionType
from bumpers_ros.route.settings import SearchWeights
from bumpers_ros.route.spatial import SpatialModel

Point2 = Tuple[float, float]
ORIENTING = (RegionType.F2, RegionType.F3)


@dataclass
class Conduit:
    """The V-regions a route traverses, with the points it enters each one at."""

    nodes: List[int]
    points: List[Point2]      # start, the portal into nodes[1], ..., the goal
    cost: float
    crosses_0f: bool
    expansions: int


@dataclass(slots=True)
class _Label:
    node: int
    point: Point2
    g: float
    tail: float
    oriented: bool
    parent: Optional['_Label']
    dead: bool = False


def find_conduit(model: SpatialModel, start: Point2, goal: Point2, start_node: int,
                 goal_node: int, w: SearchWeights) -> Optional[Conduit]:
    """Find the conduit by the rules of section 2.5.1; 0F only if nothing else works."""
    found = _search(model, start, goal, start_node, goal_node, w, allow_0f=False)
    if found is None:
        found = _search(model, start, goal, start_node, goal_node, w, allow_0f=True)
    if found is not None:
        found.crosses_0f = any(model.vregions[n].type is RegionType.F0 for n in found.nodes)
    return found


def _graph(model: SpatialModel, w: SearchWeights):
    """Per V-region constants of the search (cached on the model for these weights)."""
    cache = getattr(model, '_search_graph', None)
    if cache is not None and cache[0] == w:
        return cache[1]
    per_metre = {RegionType.F0: w.weight_0f, RegionType.F1: w.weight_1f,
                 RegionType.F2: w.weight_2f, RegionType.F3: w.weight_3f}
    rate, orienting, is3f, is0f, links = [], [], [], [], []
    for v in model.vregions:
        rate.append(per_metre[v.type] + (w.narrow_weight if v.width < w.narrow_width else 0.0))
        orienting.append(v.type in ORIENTING)
        is3f.append(v.type is RegionType.F3)
        is0f.append(v.type is RegionType.F0)
    for v in model.vregions:
        links.append([(nb, p.point, w.v_region_change
                       + (w.region_change if model.vregions[nb].region != v.region else 0.0)
                       + (w.wall_change if model.vregions[nb].line != v.line else 0.0))
                      for nb, p in v.neighbours.items()])
    graph = (rate, orienting, is3f, is0f, links)
    model._search_graph = (w, graph)
    return graph


def _search(model: SpatialModel, start: Point2, goal: Point2, start_node: int, goal_node: int,
            w: SearchWeights, allow_0f: bool) -> Optional[Conduit]:
    rate, orienting, is3f, is0f, links = _graph(model, w)
    h_rate = min(w.weight_1f, w.weight_2f, w.weight_3f) * w.heuristic_weight
    unoriented, end_rate = w.unoriented, w.end_not_3f
    gx, gy = goal
    hypot, heappush, heappop = math.hypot, heapq.heappush, heapq.heappop
    tie = itertools.count()
    heap: List[tuple] = []
    kept: Dict[int, List[_Label]] = {}
    best_final = math.inf

    def add(lab: _Label) -> None:
        """Keep a label unless another at its V-region is as good in cost, tail, orientation."""
        bucket = kept.get(lab.node)
        if bucket is None:
            kept[lab.node] = [lab]
        else:
            g, tail, oriented = lab.g, lab.tail, lab.oriented
            for old in bucket:
                if (old.g <= g + 1e-9 and old.tail <= tail + 1e-9
                        and (old.oriented or not oriented)):
                    return
            alive = []
            for old in bucket:
                if g <= old.g and tail <= old.tail and (oriented or not old.oriented):
                    old.dead = True
                else:
                    alive.append(old)
            alive.append(lab)
            kept[lab.node] = alive
        px, py = lab.point
        # the tail may still be reset by a later 3F V-region: it is not part of f
        heappush(heap, (lab.g + h_rate * hypot(px - gx, py - gy), next(tie), lab, False))

    add(_Label(start_node, start, 0.0, 0.0, False, None))
    expansions = 0
    while heap:
        f, _, lab, final = heappop(heap)
        if final:
            return _conduit(lab, goal, f, expansions)
        if lab.dead or f >= best_final:
            continue
        expansions += 1
        if expansions > w.max_expansions:
            return None
        n = lab.node
        px, py = lab.point
        per_metre = rate[n] + (0.0 if lab.oriented or orienting[n] else unoriented)
        reset = is3f[n]
        oriented = lab.oriented or orienting[n]
        if n == goal_node:
            d = hypot(gx - px, gy - py)
            g = lab.g + d * per_metre
            tail = 0.0 if reset else lab.tail + d
            total = g + end_rate * tail
            if total < best_final:
                best_final = total
                heappush(heap, (total, next(tie), lab, True))
        for nb, point, enter in links[n]:
            if is0f[nb] and not allow_0f and nb != goal_node:
                continue
            d = hypot(point[0] - px, point[1] - py)
            g = lab.g + d * per_metre + enter
            if g >= best_final:
                continue
            add(_Label(nb, point, g, 0.0 if reset else lab.tail + d, oriented, lab))
    return None


def _conduit(lab: _Label, goal: Point2, cost: float, expansions: int) -> Conduit:
    chain = []
    while lab is not None:
        chain.append(lab)
        lab = lab.parent
    chain.reverse()
    nodes = [c.node for c in chain]
    points = [c.point for c in chain] + [goal]
    return Conduit(nodes, points, cost, False, expansions)
