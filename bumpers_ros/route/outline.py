"""Outlines of labelled raster areas: exact polygons, fill boxes and border segments.

Regions and V-regions (seed sections 2.3, 2.4) are labelled cells; these functions turn a label
grid into geometry in one vectorised pass: maximal row runs of a label, stacked into boxes
where consecutive rows repeat the same run, then unioned per label (shapely). The polygons
cover exactly the labelled cells, so their areas equal the cell counts times res^2.
"""

from typing import List, Tuple

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

Grid = Tuple[float, float, float]      # x0, y0, res of a raster's lower-left corner


def label_boxes(grid: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Cover each label's cells with boxes: (labels (k,), [j0, j1, i0, i1) (k, 4)).

    Labels < 0 are background. Boxes are row runs merged with identical runs directly above.
    """
    ny, nx = grid.shape
    pad = np.full((ny, nx + 2), -1, dtype=np.int64)
    pad[:, 1:-1] = grid
    jj, cc = np.nonzero(pad[:, 1:] != pad[:, :-1])      # a run starts or ends before column cc
    lab = pad[jj, cc + 1]
    same_row = np.r_[jj[1:] == jj[:-1], False]
    ends = np.r_[cc[1:], 0]
    keep = (lab >= 0) & same_row
    lab, j, c0, c1 = lab[keep], jj[keep], cc[keep], ends[keep]
    order = np.lexsort((j, c1, c0, lab))
    lab, j, c0, c1 = lab[order], j[order], c0[order], c1[order]
    new = np.r_[True, (lab[1:] != lab[:-1]) | (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1])
                | (j[1:] != j[:-1] + 1)]
    first = np.nonzero(new)[0]
    last = np.r_[first[1:] - 1, len(lab) - 1]
    boxes = np.column_stack([j[first], j[last] + 1, c0[first], c1[first]])
    return lab[first], boxes


def box_geometry(boxes: np.ndarray, grid: Grid) -> np.ndarray:
    """Return shapely boxes (in metres) for [j0, j1, i0, i1) cell boxes."""
    x0, y0, res = grid
    return shapely.box(x0 + boxes[:, 2] * res, y0 + boxes[:, 0] * res,
                       x0 + boxes[:, 3] * res, y0 + boxes[:, 1] * res)


def label_polygons(labels: np.ndarray, n: int, grid: Grid) -> List[BaseGeometry]:
    """Return the outline (Polygon or MultiPolygon) of each label 0..n-1, no collinear points."""
    lab, boxes = label_boxes(labels)
    geoms = box_geometry(boxes, grid)
    order = np.argsort(lab, kind='stable')
    lab, geoms = lab[order], geoms[order]
    cuts = np.searchsorted(lab, np.arange(n + 1))
    out = np.empty(n, dtype=object)
    single = (cuts[1:] - cuts[:-1]) == 1          # one box: already the exact outline
    out[single] = geoms[cuts[:-1][single]]
    many = np.nonzero(~single)[0]
    merged = [shapely.union_all(geoms[cuts[k]:cuts[k + 1]]) for k in many]
    out[many] = shapely.simplify(np.array(merged, dtype=object), 0.0) if merged else []
    return list(out)


def border_segments(labels: np.ndarray, valid: np.ndarray, grid: Grid) -> np.ndarray:
    """Return the borders between different labels of valid cells as (k, 4) x0, y0, x1, y1.

    Unit cell edges are joined into straight runs, so a border costs one segment per run.
    """
    x0, y0, res = grid
    # vertical borders lie between columns i and i+1 and run along j; horizontal ones alike
    v = valid[:, :-1] & valid[:, 1:] & (labels[:, :-1] != labels[:, 1:])
    i, j0, j1 = _runs(v.T)
    h = valid[:-1, :] & valid[1:, :] & (labels[:-1, :] != labels[1:, :])
    j, i0, i1 = _runs(h)
    xv, yh = x0 + (i + 1) * res, y0 + (j + 1) * res
    return np.vstack([np.column_stack([xv, y0 + j0 * res, xv, y0 + j1 * res]),
                      np.column_stack([x0 + i0 * res, yh, x0 + i1 * res, yh])]).astype(float)


def _runs(mask: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (row, start, end) arrays of the True runs of every row of a 2-D mask."""
    ny, nx = mask.shape
    pad = np.zeros((ny, nx + 2), dtype=np.int8)
    pad[:, 1:-1] = mask
    d = np.diff(pad, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, ends = np.nonzero(d == -1)         # raster order: the k-th end closes the k-th start
    return rows, starts, ends
