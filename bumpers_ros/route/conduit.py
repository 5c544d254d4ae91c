"""The conduit: a chain of adjacent V-regions from start to goal (seed section 2.5.1, step 2).

A best-first search (weighted A*: the straight-line distance to the goal times the cheapest
rate times ``heuristic_weight``) over the V-region adjacency graph. A search label is a V-region
entered at a portal point; its cost encodes the five rules of section 2.5.1:

1. orient early: each metre of 0F/1F travel before the first 2F/3F V-region costs
   ``unoriented`` extra (a 1F region is ambiguous until the robot knows its orientation);
2. fewest regions: each region entered costs ``region_change`` (and each V-region
   ``v_region_change``, which keeps the route in one V-area when it can);
3. prefer 1F/2F: distance costs ``weight_1f``/``weight_2f`` per metre, ``weight_3f`` in 3F;
4. no 0F: 0F V-regions are left out of the first search; only when it finds nothing is the
   search repeated with them (``weight_0f`` per metre) and the conduit flagged;
5. end in 3F: each metre between the last 3F V-region and the goal costs ``end_not_3f``.

A V-region narrower than ``narrow_width`` (its inscribed diameter) costs ``narrow_weight``
extra per metre: a sliver along a wall cannot be followed by a robot that drifts (2.6.1).

Rule 5 makes a label's cost depend on its history (the distance since the last 3F), so the
labels reaching a V-region are kept unless another is at least as good in cost, tail and
orientation (Pareto labels); the first completed route popped is returned.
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


@dataclass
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
                       + (w.region_change if model.vregions[nb].region != v.region else 0.0))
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
    dist, hypot = math.dist, math.hypot

    def traverse(lab: _Label, q: Point2) -> Tuple[float, float, bool]:
        """Cost of crossing ``lab.node`` from its entry to q; new tail and orientation."""
        n = lab.node
        d = dist(lab.point, q)
        cost = d * rate[n]
        if not lab.oriented and not orienting[n]:
            cost += unoriented * d
        tail = 0.0 if is3f[n] else lab.tail + d
        return lab.g + cost, tail, lab.oriented or orienting[n]

    tie = itertools.count()
    heap: List[tuple] = []
    kept: Dict[int, List[_Label]] = {}

    def push(lab: _Label) -> None:
        bucket = kept.get(lab.node)
        if bucket is None:
            kept[lab.node] = [lab]
        else:
            for old in bucket:
                if (old.g <= lab.g + 1e-9 and old.tail <= lab.tail + 1e-9
                        and (old.oriented or not lab.oriented)):
                    return
            for old in bucket:
                if lab.g <= old.g and lab.tail <= old.tail and (lab.oriented
                                                                or not old.oriented):
                    old.dead = True
            bucket[:] = [old for old in bucket if not old.dead]
            bucket.append(lab)
        px, py = lab.point
        f = lab.g + end_rate * lab.tail + h_rate * hypot(px - gx, py - gy)
        heapq.heappush(heap, (f, next(tie), lab, False))

    push(_Label(start_node, start, 0.0, 0.0, False, None))
    expansions = 0
    while heap:
        f, _, lab, final = heapq.heappop(heap)
        if final:
            return _conduit(lab, goal, f, expansions)
        if lab.dead:
            continue
        expansions += 1
        if expansions > w.max_expansions:
            return None
        if lab.node == goal_node:
            g, tail, _ = traverse(lab, goal)
            heapq.heappush(heap, (g + end_rate * tail, next(tie), lab, True))
        for nb, point, enter in links[lab.node]:
            if is0f[nb] and not allow_0f and nb != goal_node:
                continue
            g, tail, oriented = traverse(lab, point)
            push(_Label(nb, point, g + enter, tail, oriented, lab))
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
