"""A raster of the map: per-cell distance to the walls, walls in range, nearest wall line.

The route planner works on a grid of cell centres over the map's bounds (seed section 2.5.1,
step 1: the walls grown by R make the robot a point). Every cell gets, in one vectorised pass
per wall line pruned to that line's bounding box grown by D_max:

* ``dist``: the distance to the nearest wall (free cells have ``dist >= R``);
* ``nearest``: the index of the nearest wall line (the V-area label, seed section 2.4);
* ``key`` and ``count``: a Zobrist hash and the number of the lines within D_max (the region
  label of seed section 2.3: equal hashes mean equal sets of walls in range).
"""

from dataclasses import dataclass
import math
from typing import List, Sequence, Tuple

import numpy as np
import shapely

from bumpers_ros.world.map import Edge, Map

Point2 = Tuple[float, float]
COLLINEAR_SIN = 1e-3       # sin of the angle under which two touching edges are one straight line
COLLINEAR_OFFSET = 1e-3    # m: and the second edge's far end lies this close to the first's line


@dataclass(frozen=True)
class Line:
    """A straight wall: one edge, or consecutive collinear edges of one wall joined up."""

    index: int
    wall_id: str
    edges: Tuple[Edge, ...]
    a: Point2
    b: Point2

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)

    @property
    def direction(self) -> Point2:
        n = self.length
        return ((self.b[0] - self.a[0]) / n, (self.b[1] - self.a[1]) / n)

    @property
    def edge_ids(self) -> List[str]:
        return [e.id for e in self.edges]

    def as_dict(self) -> dict:
        """Return the payload form: wall id, edge ids and geometry (DESIGN.md section 6)."""
        return {'id': self.wall_id, 'line': self.index, 'edges': self.edge_ids,
                'geometry': [[round(self.a[0], 4), round(self.a[1], 4)],
                             [round(self.b[0], 4), round(self.b[1], 4)]]}


def straight_lines(m: Map) -> List[Line]:
    """Join collinear edges that meet end to end into straight lines (the units of typing).

    The sonar cannot see where one straight wall piece ends and the next begins, so
    consecutive collinear edges of a wall, and collinear walls that touch end to end, are one
    line (seed section 2.3: "a single-sided large wall").
    """
    runs: List[Tuple[str, List[Edge], Point2, Point2]] = []
    for wall in m.walls:
        run: List[Edge] = []
        for e in wall.edges():
            if run and _continues(run[0].a, run[-1].b, e):
                run.append(e)
                continue
            if run:
                runs.append((wall.id, run, run[0].a, run[-1].b))
            run = [e]
        if run:
            runs.append((wall.id, run, run[0].a, run[-1].b))
    runs = _join_touching(runs)
    return [Line(k, wid, tuple(edges), a, b) for k, (wid, edges, a, b) in enumerate(runs)]


def _join_touching(runs):
    """Merge pairs of collinear runs of different walls that share an end point."""
    def key(p):
        return (round(p[0], 6), round(p[1], 6))

    live = {k: (k, r) for k, r in enumerate(runs)}       # id -> (first original index, run)
    ends: dict = {}
    for k, (_, _, a, b) in enumerate(runs):
        ends.setdefault(key(a), set()).add(k)
        ends.setdefault(key(b), set()).add(k)
    todo = list(ends)
    next_id = len(runs)
    while todo:
        point = todo.pop()
        members = sorted(ends.get(point, ()))
        joined = None
        for x in range(len(members)):
            for y in range(x + 1, len(members)):
                i, j = members[x], members[y]
                joined = _join(live[i][1], live[j][1])
                if joined is not None:
                    break
            if joined is not None:
                break
        if joined is None:
            continue
        order = min(live[i][0], live[j][0])
        for k in (i, j):
            _, (_, _, a, b) = live.pop(k)
            ends[key(a)].discard(k)
            ends[key(b)].discard(k)
        live[next_id] = (order, joined)
        for p in (joined[2], joined[3]):
            ends.setdefault(key(p), set()).add(next_id)
            todo.append(key(p))
        todo.append(point)
        next_id += 1
    return [r for _, r in sorted(live.values(), key=lambda item: item[0])]


def _join(r1, r2):
    """Join r1 and r2 if they are collinear and meet end to end; None otherwise."""
    for p1, q1 in ((r1[2], r1[3]), (r1[3], r1[2])):      # q1: the shared end of r1
        for p2, q2 in ((r2[2], r2[3]), (r2[3], r2[2])):  # q2: the shared end of r2
            if math.dist(q1, q2) > 1e-6:
                continue
            ux, uy = q1[0] - p1[0], q1[1] - p1[1]
            vx, vy = p2[0] - q2[0], p2[1] - q2[1]
            nu, nv = math.hypot(ux, uy), math.hypot(vx, vy)
            if abs(ux * vy - uy * vx) / (nu * nv) < COLLINEAR_SIN and ux * vx + uy * vy > 0:
                return (r1[0], list(r1[1]) + list(r2[1]), p1, p2)
    return None


def _continues(a: Point2, b: Point2, e: Edge) -> bool:
    """Tell whether edge ``e`` starts at ``b`` and goes on straight along the line a->b."""
    if math.dist(b, e.a) > 1e-9:
        return False
    ux, uy = b[0] - a[0], b[1] - a[1]
    vx, vy = e.b[0] - e.a[0], e.b[1] - e.a[1]
    nu, nv = math.hypot(ux, uy), math.hypot(vx, vy)
    cross = (ux * vy - uy * vx) / (nu * nv)
    return abs(cross) < COLLINEAR_SIN and ux * vx + uy * vy > 0


@dataclass
class Raster:
    """The grid and its per-cell fields (row j is y, column i is x; cell centres)."""

    x0: float
    y0: float
    res: float
    nx: int
    ny: int
    dist: np.ndarray          # float32 (ny, nx): distance to the nearest wall (m)
    nearest: np.ndarray       # int32 (ny, nx): index of the nearest wall line
    key: np.ndarray           # uint64 (ny, nx): hash of the set of lines within D_max
    count: np.ndarray         # int16 (ny, nx): how many lines lie within D_max
    inside: np.ndarray        # bool (ny, nx): inside a closed wall (an obstacle's interior)

    @property
    def xs(self) -> np.ndarray:
        return self.x0 + (np.arange(self.nx) + 0.5) * self.res

    @property
    def ys(self) -> np.ndarray:
        return self.y0 + (np.arange(self.ny) + 0.5) * self.res

    def cell_of(self, x, y):
        """(row, column) arrays of the cells holding the points; -1 where outside the grid."""
        i = np.floor((np.asarray(x, dtype=float) - self.x0) / self.res).astype(np.int64)
        j = np.floor((np.asarray(y, dtype=float) - self.y0) / self.res).astype(np.int64)
        out = (i < 0) | (i >= self.nx) | (j < 0) | (j >= self.ny)
        return np.where(out, -1, j), np.where(out, -1, i)

    def centre(self, j: int, i: int) -> Point2:
        return (self.x0 + (i + 0.5) * self.res, self.y0 + (j + 0.5) * self.res)

    def contains(self, x: float, y: float) -> bool:
        return (self.x0 <= x <= self.x0 + self.nx * self.res
                and self.y0 <= y <= self.y0 + self.ny * self.res)


def segment_distance(px: np.ndarray, py: np.ndarray, a: Point2, b: Point2) -> np.ndarray:
    """Distance from points (broadcast arrays) to the segment a-b."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    ll = dx * dx + dy * dy
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / ll, 0.0, 1.0)
    return np.hypot(px - ax - t * dx, py - ay - t * dy)


def build_raster(m: Map, lines: Sequence[Line], d_max: float, res: float) -> Raster:
    """Fill the grid's fields, pruning each line to its bounding box grown by D_max."""
    bx0, by0, bx1, by1 = m.bounds()
    nx = max(1, int(math.ceil((bx1 - bx0) / res)))
    ny = max(1, int(math.ceil((by1 - by0) / res)))
    xs = bx0 + (np.arange(nx) + 0.5) * res
    ys = by0 + (np.arange(ny) + 0.5) * res
    dist = np.full((ny, nx), np.inf, dtype=np.float32)
    nearest = np.full((ny, nx), -1, dtype=np.int32)
    key = np.zeros((ny, nx), dtype=np.uint64)
    count = np.zeros((ny, nx), dtype=np.int16)
    hashes = line_hashes(len(lines))

    def window(line: Line, reach: float):
        lo_x, hi_x = min(line.a[0], line.b[0]) - reach, max(line.a[0], line.b[0]) + reach
        lo_y, hi_y = min(line.a[1], line.b[1]) - reach, max(line.a[1], line.b[1]) + reach
        i0, i1 = max(0, int((lo_x - bx0) / res)), min(nx, int((hi_x - bx0) / res) + 2)
        j0, j1 = max(0, int((lo_y - by0) / res)), min(ny, int((hi_y - by0) / res) + 2)
        return j0, j1, i0, i1

    for line in lines:
        j0, j1, i0, i1 = window(line, d_max)
        if j0 >= j1 or i0 >= i1:
            continue
        d = segment_distance(xs[None, i0:i1], ys[j0:j1, None], line.a, line.b).astype(np.float32)
        sub = dist[j0:j1, i0:i1]
        better = d < sub
        sub[better] = d[better]
        nearest[j0:j1, i0:i1][better] = line.index
        near = d < d_max
        key[j0:j1, i0:i1][near] ^= hashes[line.index]
        count[j0:j1, i0:i1][near] += 1

    # Cells with no wall within D_max (0F): widen the search until each has a nearest line.
    reach = d_max
    while np.isinf(dist).any() and lines:
        reach *= 2.0
        todo = np.isinf(dist)
        for line in lines:
            j0, j1, i0, i1 = window(line, reach)
            if j0 >= j1 or i0 >= i1 or not todo[j0:j1, i0:i1].any():
                continue
            d = segment_distance(xs[None, i0:i1], ys[j0:j1, None], line.a, line.b)
            d = d.astype(np.float32)
            sub = dist[j0:j1, i0:i1]
            better = (d < sub) & (d < reach)
            sub[better] = d[better]
            nearest[j0:j1, i0:i1][better] = line.index
        if reach > 1e6:
            break

    inside = np.zeros((ny, nx), dtype=bool)
    for wall in m.walls:
        if not wall.closed:
            continue
        poly = wall.geometry
        px0, py0, px1, py1 = poly.bounds
        i0, i1 = max(0, int((px0 - bx0) / res)), min(nx, int((px1 - bx0) / res) + 2)
        j0, j1 = max(0, int((py0 - by0) / res)), min(ny, int((py1 - by0) / res) + 2)
        if j0 >= j1 or i0 >= i1:
            continue
        gx, gy = np.meshgrid(xs[i0:i1], ys[j0:j1])
        inside[j0:j1, i0:i1] |= shapely.contains_xy(poly, gx, gy)
    return Raster(bx0, by0, res, nx, ny, dist, nearest, key, count, inside)


def line_hashes(n: int) -> np.ndarray:
    """One fixed random 64-bit number per line (Zobrist hashing of the label sets)."""
    rng = np.random.default_rng(20250101)
    return rng.integers(1, np.iinfo(np.int64).max, size=n, dtype=np.int64).astype(np.uint64)
