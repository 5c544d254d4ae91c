"""Which wall lines each raster cell sees within D_max (seed 2.2.2, 2.3: what the sonar sees).

The sonar "reports the distance to the nearest object inside its sensory cone": a wall that
another wall hides is not there for the robot. A line counts for a cell when some part of
it lies within D_max *and* in unobstructed line of sight of the cell, the walls being the
obstacles (the robot's body aside). Computed per line, from sample points along its solid
pieces (every ``spacing`` m, inset one cell from their ends): each sample casts ``n_bins``
rays (a z-buffer of the distance to the first other wall in each direction), and a cell
whose centre lies within D_max of the sample is seen when it lies nearer than the z-buffer
in its direction.

Door gaps inside a line are open: the robot sees through a door into the room behind it.
Lines are the units of :func:`raster.straight_lines` (collinear pieces with doors merged).
"""

import math
from typing import Sequence, Tuple

import numpy as np
import shapely
from shapely.geometry import box

SAMPLE_SPACING = 0.25      # m between a line's sample points
RAY_BINS = 360             # rays per sample: 1 deg, 4.5 cm apart at D_max = 2.59 m
CHUNK = 48                 # samples processed together (bounds the temporary arrays)


def lines_in_range(r, lines: Sequence, d_max: float) -> Tuple[np.ndarray, np.ndarray]:
    """(flat cell, line) pairs of every line within D_max of each cell (no visibility)."""
    cells, which = [], []
    for line in lines:
        j0, j1, i0, i1 = _window(r, line, d_max)
        if j0 >= j1 or i0 >= i1:
            continue
        near = line.distance(r.xs[None, i0:i1], r.ys[j0:j1, None]) < d_max
        jj, ii = np.nonzero(near)
        cells.append((jj + j0) * r.nx + ii + i0)
        which.append(np.full(jj.size, line.index))
    return _concat(cells, which)


def lines_in_sight(r, lines: Sequence, d_max: float, spacing: float = SAMPLE_SPACING,
                   n_bins: int = RAY_BINS) -> Tuple[np.ndarray, np.ndarray]:
    """(flat cell, line) pairs of every line that each cell sees within D_max."""
    res = r.res
    k = int(math.ceil(d_max / res)) + 1
    oj, oi = np.mgrid[-k:k + 1, -k:k + 1]
    keep = np.hypot(oi, oj) * res < d_max + res
    oj, oi = oj[keep], oi[keep]
    width = 2 * math.pi / n_bins
    angles = -math.pi + (np.arange(n_bins) + 0.5) * width
    cos, sin = np.cos(angles), np.sin(angles)

    owner = np.array([ln.index for ln in lines for _ in ln.solid], dtype=np.int64)
    pa = np.array([a for ln in lines for a, _ in ln.solid], dtype=float).reshape(-1, 2)
    pb = np.array([b for ln in lines for _, b in ln.solid], dtype=float).reshape(-1, 2)
    tree = shapely.STRtree(shapely.linestrings(np.stack([pa, pb], axis=1))) if len(pa) else None

    cells, which = [], []
    for line in lines:
        q = _samples(r, line, spacing)
        if q.size == 0:
            continue
        x0, y0, x1, y1 = _bounds(line)
        near = tree.query(box(x0 - d_max, y0 - d_max, x1 + d_max, y1 + d_max))
        near = near[owner[near] != line.index]
        ea, eb = pa[near], pb[near]
        ex, ey = eb[:, 0] - ea[:, 0], eb[:, 1] - ea[:, 1]
        den = cos[:, None] * ey[None, :] - sin[:, None] * ex[None, :]      # (bins, C)
        safe = np.where(np.abs(den) < 1e-12, np.nan, den)
        j0, j1, i0, i1 = _window(r, line, d_max)
        seen = np.zeros((j1 - j0, i1 - i0), dtype=bool)
        for c0 in range(0, len(q), CHUNK):
            sx, sy = q[c0:c0 + CHUNK, 0], q[c0:c0 + CHUNK, 1]           # exact samples
            jc = np.floor((sy - r.y0) / res).astype(np.int64)
            ic = np.floor((sx - r.x0) / res).astype(np.int64)
            jj = jc[:, None] + oj[None, :]
            ii = ic[:, None] + oi[None, :]
            dx = r.x0 + (ii + 0.5) * res - sx[:, None]
            dy = r.y0 + (jj + 0.5) * res - sy[:, None]
            od = np.hypot(dx, dy)
            vis = (od < d_max) & (jj >= j0) & (jj < j1) & (ii >= i0) & (ii < i1)
            if near.size:
                qx = ea[None, :, 0] - sx[:, None]                       # (S, C)
                qy = ea[None, :, 1] - sy[:, None]
                t = (qx * ey - qy * ex)[:, None, :] / safe[None]         # (S, bins, C)
                u = (qx[:, None, :] * sin[None, :, None]
                     - qy[:, None, :] * cos[None, :, None]) / safe[None]
                hit = (u >= 0.0) & (u <= 1.0) & (t > 1e-9)
                zbuf = np.where(hit, t, np.inf).min(axis=2)              # (S, bins)
                obin = (np.floor((np.arctan2(dy, dx) + math.pi) / width).astype(np.int64)
                        % n_bins)
                vis &= od < np.take_along_axis(zbuf, obin, axis=1)
            seen[jj[vis] - j0, ii[vis] - i0] = True
        jj, ii = np.nonzero(seen)
        cells.append((jj + j0) * r.nx + ii + i0)
        which.append(np.full(jj.size, line.index))
    return _concat(cells, which)


def _samples(r, line, spacing: float) -> np.ndarray:
    """Return sample points (x, y) along the line's solid pieces, inset from their ends."""
    pts = []
    for a, b in line.solid:
        length = math.dist(a, b)
        inset = min(r.res, 0.5 * length)
        n = max(1, int(math.ceil((length - 2 * inset) / spacing))) + 1
        t = np.linspace(inset, length - inset, n) / max(length, 1e-12)
        pts.append(np.column_stack([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]))
    return np.vstack(pts)


def _bounds(line) -> Tuple[float, float, float, float]:
    xs = [line.a[0], line.b[0]]
    ys = [line.a[1], line.b[1]]
    return min(xs), min(ys), max(xs), max(ys)


def _window(r, line, reach: float) -> Tuple[int, int, int, int]:
    """Rows and columns [j0, j1) x [i0, i1) of the line's bounding box grown by ``reach``."""
    x0, y0, x1, y1 = _bounds(line)
    i0 = max(0, int((x0 - reach - r.x0) / r.res))
    i1 = min(r.nx, int((x1 + reach - r.x0) / r.res) + 2)
    j0 = max(0, int((y0 - reach - r.y0) / r.res))
    j1 = min(r.ny, int((y1 + reach - r.y0) / r.res) + 2)
    return j0, j1, i0, i1


def _concat(cells, which) -> Tuple[np.ndarray, np.ndarray]:
    if not cells:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(cells).astype(np.int64), np.concatenate(which).astype(np.int64)
