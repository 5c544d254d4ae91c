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

Rule 5 makes a route's cost depend on where its last 3F V-region lies. The search splits it
into two phases (the classic trick for "cost of the final stretch"): in the *free* phase no
end cost is charged; a route switches to the *tail* phase when it leaves a 3F V-region (or at
the start) and from then on pays ``end_not_3f`` per metre. A route may reach the goal in the
free phase only if the goal's V-region is 3F. The cheapest of all switch choices is exactly
the rule-5 cost, so the search is a plain label-setting A* over states (V-region, oriented,
phase), four per V-region, with no Pareto sets. As in any V-region graph search, a state's
entry point is the portal of its best label. With ``heuristic_weight`` 1 the heuristic
(straight-line distance times the cheapest rate) is a lower bound and the first completed
route popped is the cheapest.
"""

from dataclasses import dataclass
import heapq
import itertools
import math
from typing import List, Optional, Tuple

from bumpers_ros.route.regions import RegionType
from bumpers_ros.route.settings import SearchWeights
from bumpers_ros.route.spatial import SpatialModel

Point2 = Tuple[float, float]
ORIENTING = (RegionType.F2, RegionType.F3)
ENTERING_MARGIN = 12.0   # entering-cost units settled past the start's (heuristic)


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
    state: int                 # node * 4 + oriented * 2 + tail phase
    parent: Optional['_Label']


def find_conduit(model: SpatialModel, start: Point2, goal: Point2, start_node: int,
                 goal_node: int, w: SearchWeights) -> Optional[Conduit]:
    """Find the conduit by the rules of section 2.5.1; 0F only if nothing else works."""
    found = _search(model, start, goal, start_node, goal_node, w, allow_0f=False)
    if found is None:
        found = _search(model, start, goal, start_node, goal_node, w, allow_0f=True)
    if found is not None:
        found.crosses_0f = any(model.vregions[n].type is RegionType.F0 for n in found.nodes)
    return found


def search_graph(model: SpatialModel, w: SearchWeights):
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
                       + (w.wall_change if model.vregions[nb].line != v.line else 0.0)
                       + (w.narrow_portal if p.length < w.narrow_width else 0.0))
                      for nb, p in v.neighbours.items()])
    graph = (rate, orienting, is3f, is0f, links)
    model._search_graph = (w, graph)
    return graph


def _search(model: SpatialModel, start: Point2, goal: Point2, start_node: int, goal_node: int,
            w: SearchWeights, allow_0f: bool) -> Optional[Conduit]:
    """Run A* over (V-region, oriented, phase) states; None if the goal cannot be reached."""
    rate, orienting, is3f, is0f, links = search_graph(model, w)
    h_rate = min(w.weight_1f, w.weight_2f, w.weight_3f) * w.heuristic_weight
    unoriented, end_rate = w.unoriented, w.end_not_3f
    gx, gy = goal
    hypot, heappush, heappop = math.hypot, heapq.heappush, heapq.heappop
    tie = itertools.count()
    heap: List[tuple] = []
    inf = math.inf
    best = [inf] * (4 * len(links))       # least cost per state
    best_final = inf
    goal_3f = is3f[goal_node]
    entering, beyond = entering_bound(links, is0f, goal_node, start_node, allow_0f)
    if beyond is None:
        return None                # no chain of V-regions (of the allowed types) joins them
    e_weight = w.heuristic_weight

    def push(node: int, point: Point2, g: float, oriented: int, tail: int, parent) -> None:
        state = node * 4 + oriented * 2 + tail
        if g >= best[state]:
            return
        if not oriented and g >= best[state + 2]:
            return                 # the oriented twin is as cheap: it dominates
        if tail and is3f[node] and g >= best[state - 1]:
            return                 # in 3F the free twin can still do all the tail one can
        best[state] = g
        e = entering[node]
        h = h_rate * hypot(point[0] - gx, point[1] - gy) + e_weight * (beyond if e < 0 else e)
        heappush(heap, (g + h, next(tie), _Label(node, point, g, state, parent), False))

    push(start_node, start, 0.0, 0, 0, None)
    push(start_node, start, 0.0, 0, 1, None)
    expansions = 0
    while heap:
        f, _, lab, final = heappop(heap)
        if final:
            return _conduit(lab, goal, f, expansions)
        if f >= best_final or lab.g > best[lab.state]:
            continue
        if lab.state & 1 and is3f[lab.node] and lab.g >= best[lab.state - 1]:
            continue
        expansions += 1
        if expansions > w.max_expansions:
            return None
        n = lab.node
        px, py = lab.point
        was_oriented, tail = (lab.state >> 1) & 1, lab.state & 1
        per_metre = rate[n] + (0.0 if was_oriented or orienting[n] else unoriented)
        oriented = 1 if (was_oriented or orienting[n]) else 0
        # the leg inside a 3F V-region is never part of the final stretch (rule 5 resets)
        leg_rate = per_metre + (end_rate if tail and not is3f[n] else 0.0)
        if n == goal_node and (tail or goal_3f):
            d = hypot(gx - px, gy - py)
            total = lab.g + d * (per_metre if goal_3f else leg_rate)
            if total < best_final:
                best_final = total
                heappush(heap, (total, next(tie), lab, True))
        switch = not tail and is3f[n]          # leaving a 3F V-region: the tail may begin
        for nb, point, enter in links[n]:
            if is0f[nb] and not allow_0f and nb != goal_node:
                continue
            d = hypot(point[0] - px, point[1] - py)
            g = lab.g + d * leg_rate + enter
            if g >= best_final:
                continue
            push(nb, point, g, oriented, tail, lab)
            if switch:
                push(nb, point, g, oriented, 1, lab)
    return None


def entering_bound(links, is0f, goal_node: int, start_node: int, allow_0f: bool,
                   margin: float = ENTERING_MARGIN) -> Tuple[List[float], Optional[float]]:
    """Least sum of V-region entering costs from V-regions to the goal's (Dijkstra).

    Every route pays its distance (at least the straight line times the cheapest rate) plus
    the entering costs of rule 2, so the two lower bounds add up to an admissible heuristic
    that is far tighter than distance alone where V-regions are small (crowded 3F floors).
    The Dijkstra stops ``margin`` past the start's value; V-regions it did not settle (-1 in
    the list) cost at least the returned ``beyond`` (None: the start cannot be reached at
    all, which the V-regions the search may not enter make known before any search).
    """
    inf = math.inf
    done = [-1.0] * len(links)
    dist = [inf] * len(links)
    dist[goal_node] = 0.0
    heap = [(0.0, goal_node)]
    heappush, heappop = heapq.heappush, heapq.heappop
    stop = inf
    while heap:
        d, n = heappop(heap)
        if done[n] >= 0.0:
            continue
        if d > stop:
            return done, d
        done[n] = d
        if n == start_node:
            stop = d + margin
        if is0f[n] and not allow_0f and n != goal_node:
            continue               # not entered by the search: nothing is reached through it
        for nb, _, enter in links[n]:
            nd = d + enter         # entering n from nb costs the same as entering nb from n
            if nd < dist[nb]:
                dist[nb] = nd
                heappush(heap, (nd, nb))
    return done, (inf if done[start_node] >= 0.0 else None)


def _conduit(lab: _Label, goal: Point2, cost: float, expansions: int) -> Conduit:
    chain = []
    while lab is not None:
        chain.append(lab)
        lab = lab.parent
    chain.reverse()
    nodes = [c.node for c in chain]
    points = [c.point for c in chain] + [goal]
    return Conduit(nodes, points, cost, False, expansions)
