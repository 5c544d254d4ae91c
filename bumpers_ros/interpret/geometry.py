"""Plane geometry the interpreter needs: sonar fans against map walls, polylines (2.2.2, 2.6.1).

The belief pose is corrected by comparing a reading with what the sonar would read from the
believed pose on the map the plan was made for; :class:`WallSet` predicts that reading the
way the sonar measures it (the nearest return inside the cone, not along its axis).
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import shapely

from bumpers_ros.sim.tricycle import wrap
from bumpers_ros.world.map import Map

Point2 = Tuple[float, float]


class WallSet:
    """The map's wall edges as arrays, for vectorised sonar-fan predictions."""

    def __init__(self, m: Map, amounts: Optional[Mapping[str, float]] = None):
        a, b, groups = [], [], []
        amounts = dict(amounts or {})
        for w in m.walls:
            pts = [self._move(m, p, amounts) for p in w.points]
            if w.closed:
                pts = pts + [pts[0]]
            for p, q in zip(pts, pts[1:]):
                a.append(p)
                b.append(q)
                groups.append(w.id)
        self.a = np.asarray(a, dtype=float).reshape(-1, 2)
        self.b = np.asarray(b, dtype=float).reshape(-1, 2)
        self.ids = groups
        self.specular = frozenset(w.id for w in m.walls if w.specular)
        self.map = m
        self.amounts = amounts

    @staticmethod
    def _move(m: Map, p: Sequence[float], amounts: Mapping[str, float]) -> Point2:
        """Move a point with its uncertain groups (no range check: a belief may exceed it)."""
        dx = dy = 0.0
        for g in m.uncertain:
            if g.name in amounts and g.contains(p):
                dx += amounts[g.name] * g.shift[0]
                dy += amounts[g.name] * g.shift[1]
        return (float(p[0]) + dx, float(p[1]) + dy)

    def rays(self, x: float, y: float, directions: np.ndarray, reach: float) -> np.ndarray:
        """Distance along each direction to the nearest wall, inf beyond ``reach``."""
        if not len(self.a):
            return np.full(len(directions), math.inf)
        dx, dy = np.cos(directions)[:, None], np.sin(directions)[:, None]
        ex = (self.b[:, 0] - self.a[:, 0])[None, :]
        ey = (self.b[:, 1] - self.a[:, 1])[None, :]
        wx = (self.a[:, 0] - x)[None, :]
        wy = (self.a[:, 1] - y)[None, :]
        den = dx * ey - dy * ex
        with np.errstate(divide='ignore', invalid='ignore'):
            t = (wx * ey - wy * ex) / den          # along the ray
            u = (wx * dy - wy * dx) / den          # along the edge
        ok = (np.abs(den) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
        t = np.where(ok, t, math.inf)
        best = t.argmin(axis=1)
        rows = np.arange(len(directions))
        self.last_u = np.where(np.isfinite(t[rows, best]), u[rows, best], np.nan)
        self.last_edge = best
        t = t[rows, best]
        return np.where(t <= reach, t, math.inf)

    def _cone(self, x: float, y: float, direction: float, half_angle: float, reach: float,
              rays: int) -> Tuple[np.ndarray, np.ndarray, int]:
        """Cast the cone's rays: (their directions, their ranges, the nearest one's index)."""
        k = max(int(rays), 1)
        angles = direction + (np.linspace(-half_angle, half_angle, k) if k > 1 else
                              np.zeros(1))
        t = self.rays(x, y, angles, reach)
        return angles, t, int(np.argmin(t))

    def hit_wall(self, x: float, y: float, direction: float, half_angle: float,
                 reach: float, rays: int = 21) -> Optional[str]:
        """Return the id of the wall of the cone's nearest return (None: no return)."""
        _, t, i = self._cone(x, y, direction, half_angle, reach, rays)
        return self.ids[int(self.last_edge[i])] if math.isfinite(t[i]) else None

    def returns_by_wall(self, x: float, y: float, direction: float, half_angle: float,
                        reach: float, rays: int = 21) -> Dict[str, Tuple[float, float]]:
        """Return, for each wall some ray of the cone meets first, its return and direction.

        The return is the wall's nearest (m); the direction (rad, modulo pi) is that of the
        edge that gives it.
        """
        _, t, _ = self._cone(x, y, direction, half_angle, reach, rays)
        out: Dict[str, Tuple[float, float]] = {}
        for r, e in zip(t, self.last_edge):
            wid = self.ids[int(e)]
            if math.isfinite(r) and (wid not in out or r < out[wid][0]):
                dx, dy = self.b[int(e)] - self.a[int(e)]
                out[wid] = (float(r), math.atan2(dy, dx) % math.pi)
        return out

    def fan_edge(self, x: float, y: float, direction: float, half_angle: float,
                 reach: float, rays: int = 21) -> Tuple[float, Optional[int]]:
        """Return the cone's nearest return (m, inf if none) and the index of its edge."""
        _, t, i = self._cone(x, y, direction, half_angle, reach, rays)
        if not math.isfinite(t[i]):
            return math.inf, None
        return float(t[i]), int(self.last_edge[i])

    def width_across(self, x: float, y: float, direction: float, reach: float) -> float:
        """Distance to the nearest wall straight along ``direction`` (inf beyond ``reach``)."""
        return float(self.rays(x, y, np.array([direction]), reach)[0])

    def incidence(self, x: float, y: float, direction: float, reach: float) -> float:
        """Return the angle (rad) between a ray and the normal of the wall it meets (nan: none)."""
        t = self.rays(x, y, np.array([direction]), reach)
        if not math.isfinite(t[0]):
            return math.nan
        e = int(self.last_edge[0])
        ex, ey = self.b[e] - self.a[e]
        along = abs(math.cos(direction) * ex + math.sin(direction) * ey) / \
            max(math.hypot(ex, ey), 1e-12)
        return math.asin(min(along, 1.0))

    def near_corner(self, x: float, y: float, direction: float, half_angle: float,
                    reach: float, rays: int = 21, margin: float = 0.15) -> bool:
        """Tell whether the cone's nearest return falls within ``margin`` of an edge's end."""
        _, t, i = self._cone(x, y, direction, half_angle, reach, rays)
        if not math.isfinite(t[i]):
            return False
        e = int(self.last_edge[i])
        length = float(np.hypot(*(self.b[e] - self.a[e])))
        along = float(self.last_u[i]) * length
        # the end of a wall piece (a jamb, a corner): the nearest ray flips between walls
        return min(along, length - along) < margin

    def fan_hit(self, x: float, y: float, direction: float, half_angle: float, reach: float,
                rays: int = 21) -> Tuple[float, Optional[Point2]]:
        """Return the cone's nearest return (m, inf if none) and the point it comes from."""
        angles, t, i = self._cone(x, y, direction, half_angle, reach, rays)
        if not math.isfinite(t[i]):
            return math.inf, None
        d = float(t[i])
        return d, (x + d * math.cos(angles[i]), y + d * math.sin(angles[i]))

    def fan(self, x: float, y: float, direction: float, half_angle: float, reach: float,
            rays: int = 21) -> float:
        """Nearest return within the sonar cone (m), inf if none within ``reach``."""
        k = max(int(rays), 1)
        offsets = np.linspace(-half_angle, half_angle, k) if k > 1 else np.zeros(1)
        return float(self.rays(x, y, direction + offsets, reach).min())

    def fan_uncertain(self, x: float, y: float, direction: float, half_angle: float,
                      reach: float, rays: int = 21) -> bool:
        """Tell whether the cone reaches into an uncertain group that is not placed yet."""
        groups = [g for g in self.map.uncertain if g.name not in self.amounts]
        if not groups:
            return False
        k = max(int(rays), 1)
        angles = direction + (np.linspace(-half_angle, half_angle, k) if k > 1 else
                              np.zeros(1))
        t = np.minimum(self.rays(x, y, angles, reach), reach) + 0.05
        px, py = x + t * np.cos(angles), y + t * np.sin(angles)
        return any(bool(shapely.contains_xy(g.geometry, px, py).any()) for g in groups)


@dataclass
class Polyline:
    """A path as a polyline with cumulative lengths: projection and look-ahead points."""

    points: np.ndarray          # (n, 2)
    start: float = 0.0          # route position of the first point (m)

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=float).reshape(-1, 2)
        seg = np.diff(self.points, axis=0)
        self.lengths = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.lengths)])

    @property
    def length(self) -> float:
        return float(self.cum[-1])

    def project(self, x: float, y: float, lo: float = -math.inf,
                hi: float = math.inf) -> Tuple[float, float]:
        """(arc length, signed offset left of the path) of the nearest point with s in [lo, hi].

        A point whose nearest path point lies outside the window (a belief moved back further
        than the window reaches) projects to the window's nearest end, not to the path's start.
        """
        best = (math.inf, 0.0, 0.0)
        for k in range(len(self.lengths)):
            a, length = self.points[k], self.lengths[k]
            if length <= 1e-12:
                continue
            d = (self.points[k + 1] - a) / length
            # the last piece extends past the end: positions keep growing beyond it
            top = math.inf if k == len(self.lengths) - 1 else length
            t_lo, t_hi = max(0.0, lo - self.cum[k]), min(top, hi - self.cum[k])
            if t_lo > t_hi + 1e-9:
                continue
            t = float(np.clip((x - a[0]) * d[0] + (y - a[1]) * d[1], t_lo, t_hi))
            s = self.cum[k] + t
            px, py = a[0] + t * d[0], a[1] + t * d[1]
            dist = math.hypot(x - px, y - py)
            if dist < best[0]:
                side = d[0] * (y - py) - d[1] * (x - px)
                best = (dist, s, math.copysign(dist, side) if dist > 1e-12 else 0.0)
        if math.isinf(best[0]):
            return 0.0, 0.0
        return best[1], best[2]

    def at(self, s: float) -> Tuple[float, float, float]:
        """(x, y, heading) at arc length ``s`` (clamped; the ends extend straight)."""
        s = float(s)
        k = int(np.clip(np.searchsorted(self.cum, s, side='right') - 1, 0,
                        max(len(self.lengths) - 1, 0)))
        if not len(self.lengths):
            p = self.points[0]
            return float(p[0]), float(p[1]), 0.0
        while k > 0 and self.lengths[k] <= 1e-12:
            k -= 1
        a, length = self.points[k], max(self.lengths[k], 1e-12)
        d = (self.points[k + 1] - a) / length
        t = s - self.cum[k]
        return (float(a[0] + t * d[0]), float(a[1] + t * d[1]), math.atan2(d[1], d[0]))


def pure_pursuit(x: float, y: float, yaw: float, target: Point2, wheelbase: float,
                 limit: float) -> float:
    """Steering angle (rad) whose arc from the rear axle passes through ``target``."""
    rx, ry = x - 0.5 * wheelbase * math.cos(yaw), y - 0.5 * wheelbase * math.sin(yaw)
    dx, dy = target[0] - rx, target[1] - ry
    dist = math.hypot(dx, dy)
    if dist < 1e-6:
        return 0.0
    eta = wrap(math.atan2(dy, dx) - yaw)
    if abs(eta) > math.pi / 2:                  # behind: turn as hard as allowed
        return math.copysign(limit, eta)
    return float(np.clip(math.atan2(2.0 * wheelbase * math.sin(eta), dist), -limit, limit))


def shift_points(points: Sequence[Sequence[float]], dx: float, dy: float) -> List[Point2]:
    """Translate a list of points."""
    return [(float(p[0]) + dx, float(p[1]) + dy) for p in points]
