"""The route through a conduit: centerline and direct legs (seed 2.5.1 steps 3-4, Figure 2.11).

The centerline joins the portals of the conduit's V-regions (each the middle of a shared
border), so it runs down the middle of each V-region rather than along the V-area borders the
seed warns against. From the start a direct leg goes to the nearest point of the centerline,
and from the centerline's nearest point to the goal. Every straight piece is checked twice:
on the raster (it stays in the conduit and off 0F unless the conduit is flagged) and exactly
(shapely: clearance to every wall at least R). A piece that fails is replaced by a grid A*
inside the conduit's cells (with clearance R + res), shortened by line of sight.
"""

import heapq
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
from shapely.geometry import LineString, Point
from shapely.strtree import STRtree

from bumpers_ros.route.spatial import SpatialModel

Point2 = Tuple[float, float]
CLEARANCE_SLACK = 1e-6     # m: float slack on the exact clearance test
STRAIGHTEN_DEVIATION = 0.3  # m: portal zigzags smaller than this are straightened out


class Checker:
    """Checks straight pieces against the conduit's cells and the walls' exact geometry."""

    def __init__(self, model: SpatialModel, allowed: np.ndarray):
        self.model = model
        self.allowed = allowed                     # bool per V-region id
        self._tree = wall_tree(model)

    def clear(self, p: Point2, q: Point2) -> bool:
        """Tell whether the segment p-q keeps at least R from every wall."""
        geom = LineString([p, q]) if math.dist(p, q) > 1e-12 else Point(p)
        hits = self._tree.query(geom, predicate='dwithin',
                                distance=self.model.radius - CLEARANCE_SLACK)
        return len(hits) == 0

    def in_conduit(self, p: Point2, q: Point2) -> bool:
        """Tell whether every raster sample of p-q lies on a free cell of an allowed V-region."""
        r = self.model.raster
        n = max(2, int(math.ceil(math.dist(p, q) / (r.res * 0.5))) + 1)
        t = np.linspace(0.0, 1.0, n)
        xs = p[0] + t * (q[0] - p[0])
        ys = p[1] + t * (q[1] - p[1])
        j, i = r.cell_of(xs, ys)
        if (j < 0).any():
            return False
        vr = self.model.vregion_grid[j, i]
        inner = vr[1:-1] if n > 2 else vr
        return bool((inner >= 0).all() and self.allowed[inner].all())

    def ok(self, p: Point2, q: Point2) -> bool:
        return self.in_conduit(p, q) and self.clear(p, q)


def wall_tree(model: SpatialModel) -> STRtree:
    """Return an STRtree of the walls (cached on the model)."""
    tree = getattr(model, '_wall_tree', None)
    if tree is None:
        tree = STRtree([w.geometry for w in model.map.walls])
        model._wall_tree = tree
    return tree


def route_through(model: SpatialModel, nodes: Sequence[int], points: Sequence[Point2],
                  allow_0f: bool) -> List[Point2]:
    """Build the route polyline from ``points[0]`` (start) to ``points[-1]`` (goal)."""
    zero_f = model.vregion_is_0f()
    allowed = np.zeros(len(model.vregions), dtype=bool)
    allowed[list(nodes)] = True
    if not allow_0f:
        allowed &= ~zero_f
        allowed[[nodes[0], nodes[-1]]] = True
    check = Checker(model, allowed)
    # relaxed: any V-region of a type the conduit allows (a corner of a neighbouring V-region)
    loose = np.ones(len(model.vregions), dtype=bool) if allow_0f else ~zero_f
    relaxed = Checker(model, loose | allowed)
    start, goal = points[0], points[-1]
    centre = list(points[1:-1])
    centre = _through_ridges(model, check, nodes, [start] + centre + [goal])[1:-1]
    route = [start] + _legs(check, start, goal, centre)
    out = [route[0]]
    for q in route[1:]:
        p = out[-1]
        if math.dist(p, q) < 1e-9:
            continue
        if check.ok(p, q) or relaxed.ok(p, q):
            out.append(q)
            continue
        detour = grid_path(model, p, q, allowed)
        if detour is None:
            detour = grid_path(model, p, q, loose | allowed)
        if detour is None:
            return []
        out.extend(shorten(relaxed, detour)[1:])
    return straighten(check, _drop_collinear(out), STRAIGHTEN_DEVIATION)


def _through_ridges(model: SpatialModel, check: 'Checker', nodes: Sequence[int],
                    pts: List[Point2]) -> List[Point2]:
    """Add, inside each V-region crossed for more than D_max, its deepest points near entry/exit.

    Portals only fix where the route crosses borders; a long V-region (a 2F band along a
    wall) is crossed along its ridge, the middle of the strip (section 2.5.1: "a route that
    travels down the centers of the appropriate V-areas").
    """
    out = [pts[0]]
    for k, node in enumerate(nodes):
        p, q = pts[k], pts[k + 1]
        ridge = model.ridges.get(node)
        if ridge is not None and math.dist(p, q) > model.d_max and len(ridge):
            a = tuple(ridge[int(np.argmin(np.hypot(ridge[:, 0] - p[0], ridge[:, 1] - p[1])))])
            b = tuple(ridge[int(np.argmin(np.hypot(ridge[:, 0] - q[0], ridge[:, 1] - q[1])))])
            ux, uy = q[0] - p[0], q[1] - p[1]
            sa = (a[0] - p[0]) * ux + (a[1] - p[1]) * uy
            sb = (b[0] - p[0]) * ux + (b[1] - p[1]) * uy
            ll = ux * ux + uy * uy
            if 0.0 <= sa <= sb <= ll and check.ok(p, a) and check.ok(a, b) and check.ok(b, q):
                out.extend([(float(a[0]), float(a[1])), (float(b[0]), float(b[1]))])
        out.append(q)
    return out


def _legs(check: Checker, start: Point2, goal: Point2, centre: List[Point2]) -> List[Point2]:
    """Figure 2.11: direct legs to and from the nearest points of the centerline."""
    if not centre:
        return [goal]
    if len(centre) == 1:
        return [centre[0], goal]
    line = LineString(centre)
    s_start = line.project(Point(start))
    s_goal = line.project(Point(goal))
    if s_goal < s_start:          # the centerline doubles back: keep every portal
        return centre + [goal]
    a = line.interpolate(s_start)
    b = line.interpolate(s_goal)
    a = (a.x, a.y)
    b = (b.x, b.y)
    if not check.ok(start, a):
        a, s_start = centre[0], 0.0
    if not check.ok(b, goal):
        b, s_goal = centre[-1], line.length
    cum = np.concatenate([[0.0], np.cumsum([math.dist(centre[k], centre[k + 1])
                                            for k in range(len(centre) - 1)])])
    inner = [centre[k] for k in range(len(centre)) if s_start < cum[k] < s_goal]
    return [a] + inner + [b, goal]


def shorten(check: Checker, path: List[Point2]) -> List[Point2]:
    """Greedy line-of-sight shortening: from each kept point, jump to the farthest visible."""
    out = [path[0]]
    k = 0
    while k < len(path) - 1:
        nxt = k + 1
        lo, hi = k + 1, len(path) - 1
        while lo <= hi:                       # binary search the farthest reachable point
            mid = (lo + hi) // 2
            if check.ok(path[k], path[mid]):
                nxt, lo = mid, mid + 1
            else:
                hi = mid - 1
        out.append(path[nxt])
        k = nxt
    return out


def grid_path(model: SpatialModel, p: Point2, q: Point2,
              allowed: Optional[np.ndarray]) -> Optional[List[Point2]]:
    """8-connected A* over safe cells (of the allowed V-regions) from p to q."""
    r = model.raster
    a = model.nearest_free_cell(p[0], p[1], 4 * r.res)
    b = model.nearest_free_cell(q[0], q[1], 4 * r.res)
    if a is None or b is None:
        return None
    if allowed is not None:           # the window: the allowed V-regions' cell bounding boxes
        boxes = model.vregion_boxes()[allowed]
        j0 = int(min(boxes[:, 0].min(initial=a[0]), a[0], b[0]))
        j1 = int(max(boxes[:, 1].max(initial=a[0] + 1), a[0] + 1, b[0] + 1))
        i0 = int(min(boxes[:, 2].min(initial=a[1]), a[1], b[1]))
        i1 = int(max(boxes[:, 3].max(initial=a[1] + 1), a[1] + 1, b[1] + 1))
    else:
        j0, j1, i0, i1 = 0, r.ny, 0, r.nx
    mask = model.safe[j0:j1, i0:i1].copy()
    if allowed is not None:
        sub = model.vregion_grid[j0:j1, i0:i1]
        mask &= (sub >= 0) & allowed[np.maximum(sub, 0)]
    a = (a[0] - j0, a[1] - i0)
    b = (b[0] - j0, b[1] - i0)
    mask[a] = mask[b] = True
    ny, nx = mask.shape
    start, goal = a[0] * nx + a[1], b[0] * nx + b[1]
    flat = mask.ravel()
    steps = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
             (-1, -1, math.sqrt(2)), (-1, 1, math.sqrt(2)), (1, -1, math.sqrt(2)),
             (1, 1, math.sqrt(2))]
    gj, gi = b
    best = {start: 0.0}
    came = {}
    heap = [(0.0, start)]
    while heap:
        f, c = heapq.heappop(heap)
        if c == goal:
            break
        cj, ci = divmod(c, nx)
        g = best[c]
        if f > g + math.hypot(cj - gj, ci - gi) + 1e-9:
            continue
        for dj, di, cost in steps:
            j, i = cj + dj, ci + di
            if not (0 <= j < ny and 0 <= i < nx):
                continue
            n = j * nx + i
            if not flat[n]:
                continue
            if dj and di and not (flat[cj * nx + i] and flat[j * nx + ci]):
                continue
            ng = g + cost
            if ng < best.get(n, math.inf):
                best[n] = ng
                came[n] = c
                heapq.heappush(heap, (ng + math.hypot(j - gj, i - gi), n))
    if goal not in best:
        return None
    cells = [goal]
    while cells[-1] != start:
        cells.append(came[cells[-1]])
    cells.reverse()
    pts = [r.centre(c // nx + j0, c % nx + i0) for c in cells]
    return [p] + pts[1:-1] + [q] if len(pts) > 2 else [p, q]


def straighten(check: Checker, pts: List[Point2], max_dev: float) -> List[Point2]:
    """Drop vertices less than ``max_dev`` off the line joining their neighbours, if it is ok.

    Portals of small V-regions make small zigzags; the big bends (the route's structure)
    stay, so the route keeps to the middle of each V-region.
    """
    out = list(pts)
    changed = True
    while changed and len(out) > 2:
        changed = False
        k = 1
        while k < len(out) - 1:
            a, b, c = out[k - 1], out[k], out[k + 1]
            if _deviation(a, b, c) < max_dev and check.ok(a, c):
                del out[k]
                changed = True
            else:
                k += 1
    return out


def _deviation(a: Point2, b: Point2, c: Point2) -> float:
    """Distance from b to the segment a-c."""
    dx, dy = c[0] - a[0], c[1] - a[1]
    ll = dx * dx + dy * dy
    if ll < 1e-18:
        return math.dist(a, b)
    t = max(0.0, min(1.0, ((b[0] - a[0]) * dx + (b[1] - a[1]) * dy) / ll))
    return math.hypot(b[0] - a[0] - t * dx, b[1] - a[1] - t * dy)


def _drop_collinear(pts: List[Point2]) -> List[Point2]:
    """Remove vertices that do not change the direction (cosmetic)."""
    if len(pts) < 3:
        return pts
    out = [pts[0]]
    for k in range(1, len(pts) - 1):
        a, b, c = out[-1], pts[k], pts[k + 1]
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        if abs(cross) > 1e-9 * max(1.0, math.dist(a, b) * math.dist(b, c)):
            out.append(b)
    out.append(pts[-1])
    return out
