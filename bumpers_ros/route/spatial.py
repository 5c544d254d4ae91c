"""The preprocessed spatial model: regions, V-areas and V-regions of a map (seed 2.3-2.5).

Built once per map (the route planner node does it at start-up):

1. walls grown by R: a cell is *free* when its centre is at least R from every wall (2.5.1);
2. regions: connected free cells with the same set of lines within D_max, typed (2.3),
   each kept with its walls, width and exact polygon (:mod:`outline`);
3. V-areas: connected free cells with the same nearest line (2.4, Figure 2.7), exact to the
   raster: a cell's line is the nearest to its centre, so a point is misassigned only when it
   lies within ``res / sqrt(2)`` (half a cell diagonal) of the equidistance border;
4. V-regions: connected free cells with the same (region, V-area) pair (Figure 2.10), and the
   adjacency graph between them, each shared border with a portal point the route passes.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from shapely.geometry.base import BaseGeometry

from bumpers_ros.route.components import label_components, neighbour_pairs
from bumpers_ros.route.outline import label_polygons
from bumpers_ros.route.raster import build_raster, Line, Raster, straight_lines
from bumpers_ros.route.regions import classify, Region, RegionType, TypingRules
from bumpers_ros.world.map import Map, MapError

Point2 = Tuple[float, float]


@dataclass
class Portal:
    """The border shared by two adjacent V-regions and the point a route crosses it at."""

    a: int
    b: int
    point: Point2
    length: float


@dataclass
class VRegion:
    """A V-area overlaid on a region (Figure 2.10): one region type, one nearest wall line."""

    id: int
    region: int
    type: RegionType
    line: int
    cells: int
    centroid: Point2
    width: float = 0.0
    neighbours: Dict[int, Portal] = field(default_factory=dict)


@dataclass
class SpatialModel:
    """Everything the conduit search and the segmenter need about one map."""

    map: Map
    radius: float
    d_max: float
    lines: List[Line]
    raster: Raster
    free: np.ndarray           # bool grid: centre at least R from every wall
    safe: np.ndarray           # bool grid: at least R + res (a straight step keeps R)
    region_grid: np.ndarray    # int32 grid: region id, -1 off free space
    varea_grid: np.ndarray     # int32 grid: V-area id, -1 off free space
    vregion_grid: np.ndarray   # int32 grid: V-region id, -1 off free space
    regions: List[Region]
    varea_line: List[int]      # V-area id -> its line
    vregions: List[VRegion]
    component: np.ndarray      # int32 grid: connected component of free space
    depth: Optional[np.ndarray] = None        # int16 grid: middle_depth (cells)
    ridges: Dict[int, np.ndarray] = field(default_factory=dict)  # V-region -> (k, 2) points
    specular_max_incidence: float = math.pi / 2  # rad: specular walls echo only below this

    def cell(self, x: float, y: float) -> Tuple[int, int]:
        j, i = self.raster.cell_of(x, y)
        return int(j), int(i)

    def nearest_free_cell(self, x: float, y: float, reach: float) -> Optional[Tuple[int, int]]:
        """Return the free cell nearest to a point within ``reach`` metres, or None."""
        r = self.raster
        j, i = self.cell(x, y)
        if j >= 0 and self.free[j, i]:
            return j, i
        k = int(math.ceil(reach / r.res)) + 1
        jc = min(max(int((y - r.y0) / r.res), 0), r.ny - 1)
        ic = min(max(int((x - r.x0) / r.res), 0), r.nx - 1)
        j0, j1 = max(0, jc - k), min(r.ny, jc + k + 1)
        i0, i1 = max(0, ic - k), min(r.nx, ic + k + 1)
        sub = self.free[j0:j1, i0:i1]
        if not sub.any():
            return None
        jj, ii = np.nonzero(sub)
        cx = r.x0 + (ii + i0 + 0.5) * r.res
        cy = r.y0 + (jj + j0 + 0.5) * r.res
        d = np.hypot(cx - x, cy - y)
        best = int(np.argmin(d))
        if d[best] > reach:
            return None
        return int(jj[best] + j0), int(ii[best] + i0)

    def is_outside(self, cell: Tuple[int, int]) -> bool:
        """Tell whether a free cell lies outside the building (see :func:`outside_components`)."""
        flags = self.__dict__.get('_outside')
        if flags is None:
            flags = outside_components(self.component, self.free)
            self.__dict__['_outside'] = flags
        return bool(flags[int(self.component[cell])])

    def vregion_at(self, x: float, y: float) -> int:
        """Return the V-region holding a point (-1 off free space)."""
        j, i = self.cell(x, y)
        return int(self.vregion_grid[j, i]) if j >= 0 else -1

    def region_polygon(self, region_id: int) -> BaseGeometry:
        """Return the region's outline (built for all regions on first request)."""
        return self.regions[region_id].polygon

    def build_region_polygons(self) -> None:
        """Build every region's exact outline at once (no query needs them: on request)."""
        r = self.raster
        polys = label_polygons(self.region_grid, len(self.regions), (r.x0, r.y0, r.res))
        for reg, poly in zip(self.regions, polys):
            reg.polygon = poly

    def vregion_polygon(self, vregion_id: int) -> BaseGeometry:
        """Return the V-region's exact outline (built on first request, then cached)."""
        cache = self.__dict__.setdefault('_vr_polygons', {})
        poly = cache.get(vregion_id)
        if poly is None:
            j0, j1, i0, i1 = (int(v) for v in self.vregion_boxes()[vregion_id])
            r = self.raster
            sub = np.where(self.vregion_grid[j0:j1, i0:i1] == vregion_id, 0, -1)
            poly = label_polygons(sub, 1, (r.x0 + i0 * r.res, r.y0 + j0 * r.res, r.res))[0]
            cache[vregion_id] = poly
        return poly

    def vregion_is_0f(self) -> np.ndarray:
        """Return a bool per V-region: is it 0F (cached; the query path needs it often)."""
        cached = self.__dict__.get('_is_0f')
        if cached is None:
            cached = np.array([v.type is RegionType.F0 for v in self.vregions], dtype=bool)
            self.__dict__['_is_0f'] = cached
        return cached

    def vregion_boxes(self) -> np.ndarray:
        """Return (n, 4) cell bounding boxes [j0, j1, i0, i1) of the V-regions (cached)."""
        cached = self.__dict__.get('_boxes')
        if cached is None:
            cached = label_bounds(self.vregion_grid, len(self.vregions))
            self.__dict__['_boxes'] = cached
        return cached

    def summary(self) -> Dict[str, int]:
        """Count lines, cells, regions by type, V-areas and V-regions (logs, benchmarks)."""
        types = {t.value: 0 for t in RegionType}
        for reg in self.regions:
            types[reg.type.value] += 1
        return {'lines': len(self.lines), 'cells': int(self.free.sum()),
                'regions': len(self.regions), 'v_areas': len(self.varea_line),
                'v_regions': len(self.vregions), **{f'regions_{k}': v for k, v in types.items()}}


def build_model(m: Map, radius: float, d_max: float, res: float,
                rules: TypingRules = TypingRules(), min_v_region_area: float = 0.0,
                max_cells: float = math.inf) -> SpatialModel:
    """Preprocess a map: raster, regions, V-areas, V-regions and their adjacency.

    Raises MapError for a map the planner cannot use: a raster beyond ``max_cells``, or no
    free space at all (no point at least R from every wall and outside every obstacle).
    """
    x0, y0, x1, y1 = m.bounds()
    if min(x1 - x0, y1 - y0) < 2 * radius:
        raise MapError(m.source, 'walls', f'the walls span {x1 - x0:g} m x {y1 - y0:g} m: '
                       f'no room for a robot {2 * radius:.3f} m across (degenerate map)')
    lines = straight_lines(m, rules.door_gap)
    r = build_raster(m, lines, d_max, res, bool(rules.visibility), max_cells)
    free = (r.dist >= radius) & ~r.inside
    if not free.any():
        x0, y0, x1, y1 = m.bounds()
        raise MapError(m.source, 'walls', 'no free space: no point of the walls extent '
                       f'(x {x0:g}..{x1:g}, y {y0:g}..{y1:g}) lies at least the robot radius '
                       f'{radius:.3f} m from every wall and outside every closed wall')
    safe = (r.dist >= radius + res) & ~r.inside
    component, _ = label_components(np.zeros(free.shape, dtype=np.int8), free)

    # Regions: equal sets of lines in range (the Zobrist key), contiguous.
    region_grid, n_regions = label_components(r.key, free)
    regions = _describe_regions(r, lines, region_grid, n_regions, d_max, rules)

    # V-areas: equal nearest line, contiguous.
    varea_grid, n_vareas = label_components(r.nearest, free)
    varea_line = _first_value(varea_grid, r.nearest, n_vareas)

    # V-regions: the (region, V-area) product, contiguous.
    product = region_grid.astype(np.int64) * max(n_vareas, 1) + varea_grid
    vregion_grid, n_vr = label_components(product, free)
    vregion_grid, n_vr = absorb_slivers(vregion_grid, free, n_vr,
                                        int(math.ceil(min_v_region_area / (res * res))))
    vr_region = _mode(vregion_grid, region_grid, n_vr)
    vr_line = _mode(vregion_grid, r.nearest, n_vr)
    counts = np.bincount(vregion_grid[free], minlength=n_vr)
    gx, gy = np.meshgrid(r.xs, r.ys)
    sx = np.bincount(vregion_grid[free], weights=gx[free], minlength=n_vr)
    sy = np.bincount(vregion_grid[free], weights=gy[free], minlength=n_vr)
    widths = _widths(vregion_grid, free, n_vr, res, d_max)
    vregions = [VRegion(k, int(vr_region[k]), regions[int(vr_region[k])].type, int(vr_line[k]),
                        int(counts[k]), (float(sx[k] / counts[k]), float(sy[k] / counts[k])),
                        float(widths[k]))
                for k in range(n_vr)]
    for vr in vregions:
        regions[vr.region].v_regions.append(vr.id)
    for reg in regions:
        reg.walls = tuple(dict.fromkeys(lines[k].wall_id for k in reg.lines))
    zero_f = free & (r.count == 0)
    depth = middle_depth(varea_grid, free, zero_f, int(math.ceil(0.5 * d_max / res)))
    for p in _portals(r, vregion_grid, free, safe, depth):
        vregions[p.a].neighbours[p.b] = p
        vregions[p.b].neighbours[p.a] = Portal(p.b, p.a, p.point, p.length)
    model = SpatialModel(m, radius, d_max, lines, r, free, safe, region_grid, varea_grid,
                         vregion_grid, regions, [int(v) for v in varea_line], vregions,
                         component, depth, _ridges(r, vregion_grid, free, depth, n_vr))
    for reg in regions:
        reg.polygon_source = model.build_region_polygons
    model.vregion_boxes()          # query-time caches, built here so no query pays for them
    model.vregion_is_0f()
    return model


def outside_components(component: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Flag the free-space components that lie outside the building.

    The raster spans the walls' bounding box, so free space there can be outside the
    building. A component that reaches the box's edge is outside, *if* some other component
    does not (the walls enclose something); a map whose free space all reaches the edge (an
    open plan, a few walls) has no outside.
    """
    n = int(component.max()) + 1 if free.any() else 0
    edge = np.zeros(component.shape, dtype=bool)
    edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = True
    touching = np.zeros(n, dtype=bool)
    touching[np.unique(component[edge & free])] = True
    if touching.all():
        return np.zeros(n, dtype=bool)
    return touching


def label_bounds(grid: np.ndarray, n: int) -> np.ndarray:
    """Return (n, 4) bounding boxes [j0, j1, i0, i1) of the labels 0..n-1 of a grid."""
    flat = grid.ravel()
    cells = np.nonzero(flat >= 0)[0]
    order = cells[np.argsort(flat[cells], kind='stable')]   # by label, then raster order
    lab = flat[order]
    jj, ii = np.divmod(order, grid.shape[1])
    out = np.zeros((n, 4), dtype=np.int64)
    if order.size == 0:
        return out
    first = np.r_[0, np.nonzero(lab[1:] != lab[:-1])[0] + 1]
    present = lab[first]
    out[present, 0] = jj[first]                      # raster order: the first cell's row
    out[present, 1] = np.maximum.reduceat(jj, first) + 1
    out[present, 2] = np.minimum.reduceat(ii, first)
    out[present, 3] = np.maximum.reduceat(ii, first) + 1
    return out


def absorb_slivers(grid: np.ndarray, valid: np.ndarray, n: int, min_cells: int
                   ) -> Tuple[np.ndarray, int]:
    """Merge areas of fewer than ``min_cells`` cells into the neighbour they border most.

    Ragged raster borders between labels leave slivers a few cells large; they carry no
    information the robot could use and would only multiply the search graph's nodes.
    """
    if min_cells <= 1:
        return grid, n
    grid = grid.copy()
    for _ in range(4):
        counts = np.bincount(grid[valid], minlength=n)
        small = counts < min_cells
        if not small[counts > 0].any():
            break
        u, w = neighbour_pairs(grid, valid, equal=False)
        flat = grid.ravel()
        a, b = flat[u].astype(np.int64), flat[w].astype(np.int64)
        src = np.concatenate([a, b])
        dst = np.concatenate([b, a])
        keep = small[src]
        src, dst = src[keep], dst[keep]
        if src.size == 0:
            break
        # the most shared border, preferring neighbours that are not slivers themselves
        pairs, score = np.unique(src * n + dst, return_counts=True)
        ps, pd = pairs // n, pairs % n
        weight = score + np.where(small[pd], 0, 1 << 30)
        order = np.lexsort((-weight, ps))
        first = np.ones(order.size, dtype=bool)
        first[1:] = ps[order][1:] != ps[order][:-1]
        target = np.arange(n)
        target[ps[order][first]] = pd[order][first]
        # resolve chains so that a sliver never points at another merging sliver
        for _ in range(8):
            nxt = target[target]
            if np.array_equal(nxt, target):
                break
            target = nxt
        grid[valid] = target[grid[valid]]
    uniq, inv = np.unique(grid[valid], return_inverse=True)
    grid[valid] = inv.astype(np.int32)
    return grid, int(uniq.size)


def _mode(labels: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """For each label 0..n-1, the most common value of ``values`` among its cells."""
    mask = labels >= 0
    if not mask.any():
        return np.zeros(n, dtype=np.int64)
    lab = labels[mask].astype(np.int64)
    val = values[mask].astype(np.int64)
    pairs, counts = np.unique(lab * (int(val.max()) + 1) + val, return_counts=True)
    pl, pv = pairs // (int(val.max()) + 1), pairs % (int(val.max()) + 1)
    order = np.lexsort((-counts, pl))
    first = np.ones(order.size, dtype=bool)
    first[1:] = pl[order][1:] != pl[order][:-1]
    out = np.zeros(n, dtype=np.int64)
    out[pl[order][first]] = pv[order][first]
    return out


def _first_value(labels: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """For each label 0..n-1, the value of ``values`` at one of its cells."""
    out = np.zeros(n, dtype=np.int64)
    mask = labels >= 0
    out[labels[mask]] = values[mask]
    return out


def _describe_regions(r: Raster, lines: Sequence[Line], grid: np.ndarray, n: int,
                      d_max: float, rules: TypingRules) -> List[Region]:
    """Type every region from one of its cells' exact label; size, centroid and width."""
    mask = grid >= 0
    labels = grid[mask]
    jj, ii = np.nonzero(mask)
    rep = np.zeros(n, dtype=np.int64)
    rep[labels] = np.arange(labels.size)
    counts = np.bincount(labels, minlength=n)
    cx = np.bincount(labels, weights=r.x0 + (ii + 0.5) * r.res, minlength=n)
    cy = np.bincount(labels, weights=r.y0 + (jj + 0.5) * r.res, minlength=n)
    widths = _widths(grid, mask, n, r.res, d_max)
    regions = []
    px = r.x0 + (ii[rep] + 0.5) * r.res
    py = r.y0 + (jj[rep] + 0.5) * r.res
    near = _labels_of(r, jj[rep] * r.nx + ii[rep])
    for k in range(n):
        p = (float(px[k]), float(py[k]))
        in_range = [lines[i] for i in near[k]]
        rtype = classify(in_range, p, d_max, rules)
        width = widths[k]
        if rtype is RegionType.F1:
            a, b = in_range
            width = _line_gap(a, b)
        regions.append(Region(k, rtype, tuple(sorted(ln.index for ln in in_range)),
                              int(counts[k]), float(counts[k] * r.res * r.res), float(width),
                              (float(cx[k] / counts[k]), float(cy[k] / counts[k]))))
    return regions


def _labels_of(r: Raster, flat: np.ndarray) -> List[List[int]]:
    """For each flat cell index, the lines it sees within D_max (from the raster's pairs)."""
    cells, which = r.pairs
    lo = np.searchsorted(cells, flat, side='left')
    hi = np.searchsorted(cells, flat, side='right')
    return [which[a:b].tolist() for a, b in zip(lo.tolist(), hi.tolist())]


def _line_gap(a: Line, b: Line) -> float:
    """Distance between two parallel lines (the width of a 1F hallway)."""
    nx, ny = -a.direction[1], a.direction[0]
    return abs((b.a[0] - a.a[0]) * nx + (b.a[1] - a.a[1]) * ny)


def _widths(grid: np.ndarray, valid: np.ndarray, n: int, res: float, d_max: float) -> np.ndarray:
    """Inscribed diameter of each labelled area, by repeated erosion (max ~D_max / res steps)."""
    alive = valid.copy()
    depth = np.zeros(grid.shape, dtype=np.int32)
    for step in range(int(math.ceil(2 * d_max / res)) + 1):
        core = alive.copy()
        core[1:, :] &= alive[:-1, :] & (grid[1:, :] == grid[:-1, :])
        core[:-1, :] &= alive[1:, :] & (grid[:-1, :] == grid[1:, :])
        core[:, 1:] &= alive[:, :-1] & (grid[:, 1:] == grid[:, :-1])
        core[:, :-1] &= alive[:, 1:] & (grid[:, :-1] == grid[:, 1:])
        core[0, :] = core[-1, :] = False
        core[:, 0] = core[:, -1] = False
        if not core.any():
            break
        depth[core] = step + 1
        alive = core
    out = np.zeros(n, dtype=float)
    np.maximum.at(out, grid[valid], depth[valid])
    return (2 * out + 1) * res


def middle_depth(varea: np.ndarray, free: np.ndarray, zero_f: np.ndarray, cap: int
                 ) -> np.ndarray:
    """Cells from the nearest wall, V-area border or 0F border (chessboard metric, capped).

    The deepest point of a border between two V-regions is the middle of the strip the robot
    follows: as far as it can be from the walls, the other V-areas and the 0F space (2.5.1).
    """
    seed = ~free.copy()
    seed[:, :-1] |= varea[:, :-1] != varea[:, 1:]
    seed[:, 1:] |= varea[:, :-1] != varea[:, 1:]
    seed[:-1, :] |= varea[:-1, :] != varea[1:, :]
    seed[1:, :] |= varea[:-1, :] != varea[1:, :]
    seed |= zero_f ^ _dilate(zero_f) if zero_f.any() else False
    depth = np.full(free.shape, cap, dtype=np.int16)
    reached = seed
    depth[reached] = 0
    for k in range(1, cap):
        grown = _dilate(reached)
        new = grown & ~reached
        if not new.any():
            break
        depth[new] = k
        reached = grown
    return depth


def _ridges(r: Raster, grid: np.ndarray, free: np.ndarray, depth: np.ndarray, n: int
            ) -> Dict[int, np.ndarray]:
    """For each V-region, its deepest cells (within one cell of its maximum depth)."""
    lab = grid[free]
    dep = depth[free].astype(np.int32)
    best = np.zeros(n, dtype=np.int32)
    np.maximum.at(best, lab, dep)
    on = dep >= best[lab] - 1
    jj, ii = np.nonzero(free)
    xs = r.x0 + (ii[on] + 0.5) * r.res
    ys = r.y0 + (jj[on] + 0.5) * r.res
    lab = lab[on]
    order = np.argsort(lab, kind='stable')
    lab, xs, ys = lab[order], xs[order], ys[order]
    cuts = np.searchsorted(lab, np.arange(n + 1))
    return {k: np.column_stack([xs[cuts[k]:cuts[k + 1]], ys[cuts[k]:cuts[k + 1]]])
            for k in range(n) if cuts[k + 1] > cuts[k]}


def _dilate(mask: np.ndarray) -> np.ndarray:
    """One step of 8-neighbour dilation."""
    out = mask.copy()
    out[1:, :] |= mask[:-1, :]
    out[:-1, :] |= mask[1:, :]
    rows = out.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out


def _portals(r: Raster, grid: np.ndarray, free: np.ndarray, safe: np.ndarray,
             depth: np.ndarray) -> List[Portal]:
    """One portal per pair of adjacent V-regions: the deepest border point, then the middlest.

    Depth is :func:`middle_depth`; among the deepest border cells (those with clearance
    R + res preferred) the one nearest the mean of the border wins.
    """
    u, w = neighbour_pairs(grid, free, equal=False)
    if u.size == 0:
        return []
    flat = grid.ravel()
    ga, gb = flat[u].astype(np.int64), flat[w].astype(np.int64)
    lo, hi = np.minimum(ga, gb), np.maximum(ga, gb)
    ju, iu = np.divmod(u, r.nx)
    jw, iw = np.divmod(w, r.nx)
    mx = r.x0 + ((iu + iw) / 2.0 + 0.5) * r.res
    my = r.y0 + ((ju + jw) / 2.0 + 0.5) * r.res
    ok = safe.ravel()[u] & safe.ravel()[w]
    pair = lo * (int(flat.max()) + 1) + hi
    uniq, inv = np.unique(pair, return_inverse=True)
    m = uniq.size
    n_all = np.bincount(inv, minlength=m)
    n_ok = np.bincount(inv, weights=ok, minlength=m)
    use = np.where(n_ok[inv] > 0, ok, True)         # prefer border cells with clearance R + res
    wsum = np.bincount(inv, weights=use, minlength=m)
    ax = np.bincount(inv, weights=mx * use, minlength=m) / wsum
    ay = np.bincount(inv, weights=my * use, minlength=m) / wsum
    d = np.hypot(mx - ax[inv], my - ay[inv]) + np.where(use, 0.0, 1e9)
    deep = np.minimum(depth.ravel()[u], depth.ravel()[w]).astype(np.int64)
    order = np.lexsort((d, -deep, inv))
    first = np.ones(order.size, dtype=bool)
    first[1:] = inv[order][1:] != inv[order][:-1]
    pick = order[first]
    portals = []
    for k, idx in zip(inv[pick], pick):
        portals.append(Portal(int(lo[idx]), int(hi[idx]), (float(mx[idx]), float(my[idx])),
                              float(n_all[k] * r.res)))
    return portals
