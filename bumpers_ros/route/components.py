"""Connected components of equal labels on a grid (4-neighbourhood), in numpy.

Seed section 2.3: "all contiguous areas with the same markings are in the same region". This
is a vectorised union-find: hook each root to the smaller root across every equal-label
neighbour pair, then compress paths by pointer jumping, until no pair joins two roots.
"""

from typing import Tuple

import numpy as np


def neighbour_pairs(labels: np.ndarray, valid: np.ndarray, equal: bool) -> Tuple[np.ndarray,
                                                                                 np.ndarray]:
    """Flat index pairs of 4-neighbours, both valid, whose labels are equal (or differ)."""
    ny, nx = labels.shape
    idx = np.arange(ny * nx, dtype=np.int64).reshape(ny, nx)
    same_h = labels[:, :-1] == labels[:, 1:]
    same_v = labels[:-1, :] == labels[1:, :]
    h = valid[:, :-1] & valid[:, 1:] & (same_h if equal else ~same_h)
    v = valid[:-1, :] & valid[1:, :] & (same_v if equal else ~same_v)
    u = np.concatenate([idx[:, :-1][h], idx[:-1, :][v]])
    w = np.concatenate([idx[:, 1:][h], idx[1:, :][v]])
    return u, w


def label_components(labels: np.ndarray, valid: np.ndarray) -> Tuple[np.ndarray, int]:
    """Label the connected areas of equal ``labels`` among ``valid`` cells.

    Returns (grid, count).

    The result holds 0..count-1 on valid cells (numbered in raster order) and -1 elsewhere.
    """
    ny, nx = labels.shape
    u, w = neighbour_pairs(labels, valid, equal=True)
    parent = np.arange(ny * nx, dtype=np.int64)
    while u.size:
        pu, pw = parent[u], parent[w]
        diff = pu != pw
        if not diff.any():
            break
        lo = np.minimum(pu[diff], pw[diff])
        hi = np.maximum(pu[diff], pw[diff])
        np.minimum.at(parent, hi, lo)
        while True:
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped
        keep = diff
        u, w = u[keep], w[keep]
    flat_valid = valid.ravel()
    roots = parent[flat_valid]
    uniq, inverse = np.unique(roots, return_inverse=True)
    out = np.full(ny * nx, -1, dtype=np.int32)
    out[flat_valid] = inverse.astype(np.int32)
    return out.reshape(ny, nx), int(uniq.size)
