"""Regions of seed section 2.3: contiguous points with the same walls within D_max, typed 0F-3F.

Typing rules (section 2.3, Figures 2.4 and 2.5), with the thresholds this package uses:

* **0F**: no wall line within D_max (only dead reckoning works).
* **2F**: exactly one line in range and it is *long*: at least ``long_wall_factor * D_max``
  (default 1.0 D_max). The robot fixes its distance and orientation, not its position along it.
* **1F**: exactly two lines in range, both long, parallel within ``parallel_tolerance_deg``
  and on opposite sides of the region (a hallway: which wall is which is ambiguous).
* **3F**: everything else: corners (two non-parallel lines), a short line (a pillar side, a
  jamb: a landmark the position can be fixed against), collinear pieces with a gap between
  them (an opening), or three or more lines (crowded).

Consecutive collinear edges of one wall count as one line (see :mod:`raster`).
"""

from dataclasses import dataclass, field
import enum
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
from shapely.geometry.base import BaseGeometry

from bumpers_ros.route.raster import Line


class RegionType(str, enum.Enum):
    """How many of the robot's three degrees of freedom the sonar fixes (seed section 2.3)."""

    F0 = '0F'
    F1 = '1F'
    F2 = '2F'
    F3 = '3F'

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class TypingRules:
    """Thresholds of the typing rules, in units of D_max and degrees (config/route_planner)."""

    long_wall_factor: float = 1.0
    parallel_tolerance_deg: float = 10.0
    door_gap: float = 1.5
    visibility: bool = True


@dataclass
class Region:
    """One region (section 2.3): its label (the lines in range), type, walls, outline, width.

    ``lines`` are indices into the model's straight lines, ``walls`` the map wall ids they
    belong to; ``polygon`` is the exact outline of the region's cells (shapely, metres).
    """

    id: int
    type: RegionType
    lines: Tuple[int, ...]
    cells: int
    area: float
    width: float = 0.0
    centroid: Tuple[float, float] = (0.0, 0.0)
    v_regions: List[int] = field(default_factory=list)
    walls: Tuple[str, ...] = ()
    polygon_source: Optional[Callable[[], None]] = field(default=None, repr=False,
                                                         compare=False)
    _polygon: Optional[BaseGeometry] = field(default=None, repr=False, compare=False)

    @property
    def polygon(self) -> Optional[BaseGeometry]:
        """The region's exact outline, built (for every region at once) on first request."""
        if self._polygon is None and self.polygon_source is not None:
            self.polygon_source()
        return self._polygon

    @polygon.setter
    def polygon(self, value: Optional[BaseGeometry]) -> None:
        self._polygon = value


def classify(lines: Sequence[Line], point: Tuple[float, float], d_max: float,
             rules: TypingRules) -> RegionType:
    """Type a label (the lines within D_max of ``point``) by the rules of section 2.3."""
    if not lines:
        return RegionType.F0
    long_min = rules.long_wall_factor * d_max
    if len(lines) == 1:
        return RegionType.F2 if lines[0].length >= long_min else RegionType.F3
    if len(lines) == 2 and all(ln.length >= long_min for ln in lines):
        (ax, ay), (bx, by) = lines[0].direction, lines[1].direction
        if abs(ax * by - ay * bx) <= math.sin(math.radians(rules.parallel_tolerance_deg)):
            feet = [_foot(point, ln) for ln in lines]
            v1 = (point[0] - feet[0][0], point[1] - feet[0][1])
            v2 = (point[0] - feet[1][0], point[1] - feet[1][1])
            if v1[0] * v2[0] + v1[1] * v2[1] < 0:
                return RegionType.F1
    return RegionType.F3


def _foot(p, line: Line) -> Tuple[float, float]:
    """Return the nearest point of a line segment to ``p``."""
    (ax, ay), (bx, by) = line.a, line.b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)))
    return ax + t * dx, ay + t * dy


def line_ends(lines: Sequence[Line]) -> Tuple[np.ndarray, np.ndarray]:
    """Return the lines' end points as two (n, 2) arrays."""
    return np.array([ln.a for ln in lines]), np.array([ln.b for ln in lines])


__all__ = ['classify', 'line_ends', 'Region', 'RegionType', 'TypingRules']
