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

from bumpers_ros.route.visibility import lines_in_range, lines_in_sight
from bumpers_ros.world.map import Edge, Map, MapError

Point2 = Tuple[float, float]
COLLINEAR_SIN = 1e-3       # sin of the angle under which two touching edges are one straight line
COLLINEAR_OFFSET = 1e-3    # m: and the second edge's far end lies this close to the first's line


@dataclass(frozen=True)
class Line:
    """A straight wall: collinear edges joined up, with the door gaps it spans (seed 2.3).

    ``pieces`` are the solid stretches (duplicates and overlaps merged); between consecutive
    pieces lie the ``doors``, gaps narrower than ``door_gap`` that the sonar passes over
    without losing the wall: for typing the line is one long wall from ``a`` to ``b``.
    """

    index: int
    wall_id: str
    edges: Tuple[Edge, ...]
    a: Point2
    b: Point2
    pieces: Tuple[Tuple[Point2, Point2], ...] = ()

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)

    @property
    def direction(self) -> Point2:
        n = self.length
        return ((self.b[0] - self.a[0]) / n, (self.b[1] - self.a[1]) / n)

    @property
    def solid(self) -> Tuple[Tuple[Point2, Point2], ...]:
        """The solid stretches of the line (one, from a to b, when it has no door)."""
        return self.pieces or ((self.a, self.b),)

    @property
    def doors(self) -> List[Tuple[Point2, Point2]]:
        """The door gaps between consecutive pieces, as (end of one, start of the next)."""
        p = self.solid
        return [(p[k][1], p[k + 1][0]) for k in range(len(p) - 1)]

    @property
    def edge_ids(self) -> List[str]:
        return [e.id for e in self.edges]

    def distance(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Distance from points to the solid pieces of the line."""
        return np.min([segment_distance(px, py, a, b) for a, b in self.solid], axis=0)

    def as_dict(self) -> dict:
        """Return the payload form: wall id, edge ids and geometry (docs/route.md).

        A line with doors also lists them (``doors``: [[x, y], [x, y]] gap ends, in order
        from ``geometry[0]``).
        """
        out = {'id': self.wall_id, 'line': self.index, 'edges': self.edge_ids,
               'geometry': [[round(self.a[0], 4), round(self.a[1], 4)],
                            [round(self.b[0], 4), round(self.b[1], 4)]]}
        if len(self.solid) > 1:
            out['doors'] = [[[round(p[0], 4), round(p[1], 4)], [round(q[0], 4), round(q[1], 4)]]
                            for p, q in self.doors]
        return out


def straight_lines(m: Map, door_gap: float = 0.0) -> List[Line]:
    """Join collinear edges into straight lines (the units of typing, seed section 2.3).

    The sonar cannot see where one straight wall piece ends and the next begins, so
    consecutive collinear edges of a wall, and collinear walls that touch end to end, are one
    line ("a single-sided large wall"). Collinear walls that overlap or repeat each other are
    merged into one line too, and collinear pieces separated by a gap narrower than
    ``door_gap`` are one line with a door (:attr:`Line.doors`).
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
    closed = {w.id for w in m.walls if w.closed}
    edges_all = m.edges()
    tree = shapely.STRtree([e.line for e in edges_all]) if edges_all else None

    def is_door(p: Point2, q: Point2, group) -> bool:
        """Tell whether a gap is a door: open walls frame it and no other wall crosses it."""
        if any(r[0] in closed for r in group) or tree is None:
            return False
        n = math.dist(p, q)
        if n < 1e-9:
            return True
        e = 0.01 / n
        gap = shapely.linestrings([[p[0] + e * (q[0] - p[0]), p[1] + e * (q[1] - p[1])],
                                   [q[0] - e * (q[0] - p[0]), q[1] - e * (q[1] - p[1])]])
        return len(tree.query(gap, predicate='intersects')) == 0

    out: List[Line] = []
    for group in _collinear_groups(runs):
        for wid, edges, a, b, pieces in _merge_group([runs[k] for k in group], door_gap,
                                                     is_door):
            out.append(Line(len(out), wid, tuple(edges), a, b,
                            tuple(pieces) if len(pieces) > 1 else ()))
    return out


def _collinear_groups(runs) -> List[List[int]]:
    """Group the runs that lie on one supporting line (COLLINEAR_SIN, COLLINEAR_OFFSET)."""
    parent = list(range(len(runs)))

    def find(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    buckets: dict = {}
    keys = []
    for k, (_, _, a, b) in enumerate(runs):
        ang = math.atan2(b[1] - a[1], b[0] - a[0]) % math.pi
        if ang > math.pi - COLLINEAR_SIN:
            ang -= math.pi
        off = -math.sin(ang) * a[0] + math.cos(ang) * a[1]
        key = (int(math.floor(ang / COLLINEAR_SIN)), int(math.floor(off / COLLINEAR_OFFSET)))
        keys.append(key)
        buckets.setdefault(key, []).append(k)
    for k, (ka, ko) in enumerate(keys):
        for da in (-1, 0, 1):
            for do in (-1, 0, 1):
                for other in buckets.get((ka + da, ko + do), ()):
                    if other > k and find(other) != find(k) and _collinear(runs[k], runs[other]):
                        parent[find(other)] = find(k)
    groups: dict = {}
    for k in range(len(runs)):
        groups.setdefault(find(k), []).append(k)
    return sorted(groups.values(), key=lambda g: g[0])


def _collinear(r1, r2) -> bool:
    """Tell whether two runs lie on one straight line."""
    a, b = r1[2], r1[3]
    ux, uy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(ux, uy)
    for p in (r2[2], r2[3]):
        if abs(ux * (p[1] - a[1]) - uy * (p[0] - a[0])) / n > COLLINEAR_OFFSET:
            return False
    return True


def _merge_group(group, door_gap: float, is_door):
    """Merge one supporting line's runs: overlaps join, gaps under ``door_gap`` are doors."""
    if len(group) == 1:
        wid, edges, a, b = group[0]
        return [(wid, edges, a, b, [(a, b)])]
    a0, b0 = group[0][2], group[0][3]
    n = math.dist(a0, b0)
    u = ((b0[0] - a0[0]) / n, (b0[1] - a0[1]) / n)

    def t(p):
        return (p[0] - a0[0]) * u[0] + (p[1] - a0[1]) * u[1]

    def at(s):
        return (a0[0] + s * u[0], a0[1] + s * u[1])

    spans = sorted((min(t(r[2]), t(r[3])), max(t(r[2]), t(r[3])), k) for k, r in enumerate(group))
    clusters: List[list] = []     # [lo, hi, [member run], [[lo, hi] solid pieces]]
    for lo, hi, k in spans:
        if clusters and lo <= clusters[-1][1] + 1e-6:            # overlap or touch: one piece
            c = clusters[-1]
            c[1] = max(c[1], hi)
            c[2].append(k)
            c[3][-1][1] = max(c[3][-1][1], hi)
        elif (clusters and lo - clusters[-1][1] < door_gap         # a door between pieces
              and is_door(at(clusters[-1][1]), at(lo),
                          [group[j] for j in clusters[-1][2]] + [group[k]])):
            c = clusters[-1]
            c[1] = hi
            c[2].append(k)
            c[3].append([lo, hi])
        else:
            clusters.append([lo, hi, [k], [[lo, hi]]])
    out = []
    for lo, hi, members, pieces in clusters:
        members = sorted(members)
        edges = [e for k in members for e in group[k][1]]
        first = group[members[0]]
        forward = t(first[3]) >= t(first[2])        # keep the first run's orientation
        ends = (at(lo), at(hi)) if forward else (at(hi), at(lo))
        solid = [(at(p), at(q)) for p, q in pieces]
        if not forward:
            solid = [(q, p) for p, q in reversed(solid)]
        if len(members) == 1:
            ends = (first[2], first[3])
            solid = [ends]
        out.append((first[0], edges, ends[0], ends[1], solid))
    return out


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
    pairs: Tuple[np.ndarray, np.ndarray] = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    # (flat cell, line) of every line each cell sees within D_max, sorted by cell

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


def build_raster(m: Map, lines: Sequence[Line], d_max: float, res: float,
                 visibility: bool = True, max_cells: float = math.inf) -> Raster:
    """Fill the grid's fields, pruning each line to its bounding box grown by D_max.

    ``dist`` and ``nearest`` come from the lines' solid pieces; ``key`` and ``count`` from
    the lines each cell *sees* within D_max (:mod:`visibility`), or, with ``visibility``
    off, every line within D_max. A grid of more than ``max_cells`` cells is refused.
    """
    bx0, by0, bx1, by1 = m.bounds()
    nx = max(1, int(math.ceil((bx1 - bx0) / res)))
    ny = max(1, int(math.ceil((by1 - by0) / res)))
    if nx * ny > max_cells:
        raise MapError(m.source, 'walls', f'the walls span {bx1 - bx0:.1f} m x {by1 - by0:.1f} m, '
                       f'a raster of {nx * ny:,} cells at {res:g} m, more than the route '
                       f"planner's budget of {int(max_cells):,} cells (raster.max_cells)")
    xs = bx0 + (np.arange(nx) + 0.5) * res
    ys = by0 + (np.arange(ny) + 0.5) * res
    dist = np.full((ny, nx), np.inf, dtype=np.float32)
    nearest = np.full((ny, nx), -1, dtype=np.int32)
    pieces = [(line.index, a, b) for line in lines for a, b in line.solid]

    def window(a: Point2, b: Point2, reach: float):
        lo_x, hi_x = min(a[0], b[0]) - reach, max(a[0], b[0]) + reach
        lo_y, hi_y = min(a[1], b[1]) - reach, max(a[1], b[1]) + reach
        i0, i1 = max(0, int((lo_x - bx0) / res)), min(nx, int((hi_x - bx0) / res) + 2)
        j0, j1 = max(0, int((lo_y - by0) / res)), min(ny, int((hi_y - by0) / res) + 2)
        return j0, j1, i0, i1

    for index, a, b in pieces:
        j0, j1, i0, i1 = window(a, b, d_max)
        if j0 >= j1 or i0 >= i1:
            continue
        d = segment_distance(xs[None, i0:i1], ys[j0:j1, None], a, b).astype(np.float32)
        sub = dist[j0:j1, i0:i1]
        better = d < sub
        sub[better] = d[better]
        nearest[j0:j1, i0:i1][better] = index

    # Cells with no wall within D_max (0F): widen the search until each has a nearest line.
    reach = d_max
    while np.isinf(dist).any() and pieces:
        reach *= 2.0
        todo = np.isinf(dist)
        for index, a, b in pieces:
            j0, j1, i0, i1 = window(a, b, reach)
            if j0 >= j1 or i0 >= i1 or not todo[j0:j1, i0:i1].any():
                continue
            d = segment_distance(xs[None, i0:i1], ys[j0:j1, None], a, b)
            d = d.astype(np.float32)
            sub = dist[j0:j1, i0:i1]
            better = (d < sub) & (d < reach)
            sub[better] = d[better]
            nearest[j0:j1, i0:i1][better] = index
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
    key = np.zeros((ny, nx), dtype=np.uint64)
    count = np.zeros((ny, nx), dtype=np.int16)
    r = Raster(bx0, by0, res, nx, ny, dist, nearest, key, count, inside)
    cells, which = (lines_in_sight if visibility else lines_in_range)(r, lines, d_max)
    # The label is the set of (line, side of it) pairs: cells that see the same lines from
    # opposite sides (a room behind a door and the hallway in front) are different regions.
    hashes = line_hashes(2 * len(lines))
    if cells.size:
        order = np.argsort(cells, kind='stable')
        cells, which = cells[order], which[order]
        first = np.r_[0, np.nonzero(cells[1:] != cells[:-1])[0] + 1]
        ends = np.array([(ln.a[0], ln.a[1], ln.b[0], ln.b[1]) for ln in lines])[which]
        jj, ii = np.divmod(cells, nx)
        side = ((ends[:, 2] - ends[:, 0]) * (ys[jj] - ends[:, 1])
                - (ends[:, 3] - ends[:, 1]) * (xs[ii] - ends[:, 0])) > 0
        key.ravel()[cells[first]] = np.bitwise_xor.reduceat(hashes[2 * which + side], first)
        count.ravel()[cells[first]] = np.diff(np.r_[first, cells.size]).astype(np.int16)
    r.pairs = (cells, which)
    return r


def line_hashes(n: int) -> np.ndarray:
    """One fixed random 64-bit number per line (Zobrist hashing of the label sets)."""
    rng = np.random.default_rng(20250101)
    return rng.integers(1, np.iinfo(np.int64).max, size=n, dtype=np.int64).astype(np.uint64)
