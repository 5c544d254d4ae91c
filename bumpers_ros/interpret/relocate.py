"""Relocation at a stop: the pose that best explains a set of looks taken at rest (2.6.1).

The belief's filter takes one reading at a time and trusts its own pose: a heading some
twenty degrees off (lost steering pulses in a turn, beyond the belief's bound on them) can
make the first look of a check agree with the map and the next one disagree wildly. Stopped,
every look comes from the same pose, so the looks can be matched together: the pose near the
belief whose predicted readings fit them all best, found by a coarse-to-fine search over the
heading and then the place (a brute-force correlative match), is where the robot is.
"""

from dataclasses import dataclass
import itertools
import math
from typing import List, Optional, Sequence, Tuple

from bumpers_ros.interpret.geometry import WallSet


@dataclass
class Look:
    """One reading taken at rest: head angle off the body (rad) and range (m, inf: no echo)."""

    head: float
    range: float


@dataclass
class RelocateSettings:
    """How far the search reaches and how a look's misfit is weighed (SI units)."""

    half_angle: float = math.radians(10.0)
    d_max: float = 2.591
    rays: int = 21
    yaw_reach: float = math.radians(45.0)   # heading offsets searched, either side
    yaw_step: float = math.radians(1.5)
    xy_reach: float = 0.3                   # m, place offsets searched, either side
    xy_step: float = 0.06
    sd_abs: float = 0.04                    # m, a look's sd: absolute ...
    sd_rel: float = 0.02                    # ... and relative to its range
    cap: float = 9.0                        # a look's misfit is at most this (3 sd squared)
    no_echo_margin: float = 0.3             # m inside D_max a wall must be for no echo to miss
    prior_yaw: float = math.radians(30.0)   # sd of the prior on the heading offset ...
    prior_xy: float = 0.3                   # ... and on the place offset (m)
    better: float = 6.0                     # a pose must fit this much better to be taken
    yaws_kept: int = 3                      # headings whose places are searched


def misfit(walls: WallSet, pose: Sequence[float], looks: Sequence[Look],
           s: RelocateSettings) -> float:
    """Return the sum of the looks' capped squared misfits from ``pose`` (x, y, yaw)."""
    total = 0.0
    x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
    limit = s.d_max - 0.05
    for look in looks:
        p = walls.fan(x, y, yaw + look.head, s.half_angle, s.d_max, s.rays)
        echo = math.isfinite(look.range) and look.range < limit
        if echo:
            if not math.isfinite(p) or p >= limit:
                total += s.cap
                continue
            sd = s.sd_abs + s.sd_rel * look.range
            total += min(((look.range - p) / sd) ** 2, s.cap)
        elif math.isfinite(p) and p < limit - s.no_echo_margin:
            sd = s.sd_abs + s.sd_rel * s.d_max
            total += min(((limit - s.no_echo_margin - p) / sd) ** 2 + 1.0, s.cap)
    return total


def _score(walls: WallSet, base: Sequence[float], offset: Tuple[float, float, float],
           looks: Sequence[Look], s: RelocateSettings) -> float:
    dx, dy, dyaw = offset
    pose = (base[0] + dx, base[1] + dy, base[2] + dyaw)
    return misfit(walls, pose, looks, s) + (dyaw / s.prior_yaw) ** 2 + \
        (dx * dx + dy * dy) / s.prior_xy ** 2


def best_pose(walls: WallSet, pose: Sequence[float], looks: Sequence[Look],
              s: RelocateSettings) -> Tuple[Tuple[float, float, float], float, float]:
    """Return the best pose near ``pose``, its score and the score of ``pose`` itself.

    Headings first, at the believed place (a heading error moves every look); the best few
    then have their places searched; the best of those is refined about itself. The score
    is the looks' misfit plus a Gaussian prior on the offset from the belief.
    """
    here = _score(walls, pose, (0.0, 0.0, 0.0), looks, s)
    n = int(round(s.yaw_reach / s.yaw_step))
    yaws = sorted((_score(walls, pose, (0.0, 0.0, k * s.yaw_step), looks, s), k * s.yaw_step)
                  for k in range(-n, n + 1))
    m = int(round(s.xy_reach / s.xy_step))
    grid = [(i * s.xy_step, j * s.xy_step) for i in range(-m, m + 1) for j in range(-m, m + 1)]
    best = (here, (0.0, 0.0, 0.0))
    for _, dyaw in yaws[:max(s.yaws_kept, 1)]:
        for dx, dy in grid:
            c = _score(walls, pose, (dx, dy, dyaw), looks, s)
            if c < best[0]:
                best = (c, (dx, dy, dyaw))
    step_xy, step_yaw = s.xy_step, s.yaw_step
    for _ in range(3):
        # refine: the 26 neighbours at half the last step, about the best so far
        step_xy, step_yaw = 0.5 * step_xy, 0.5 * step_yaw
        dx, dy, dyaw = best[1]
        for i, j, k in itertools.product((-1, 0, 1), repeat=3):
            if i or j or k:
                o = (dx + i * step_xy, dy + j * step_xy, dyaw + k * step_yaw)
                c = _score(walls, pose, o, looks, s)
                if c < best[0]:
                    best = (c, o)
    dx, dy, dyaw = best[1]
    return (float(pose[0]) + dx, float(pose[1]) + dy, float(pose[2]) + dyaw), best[0], here


def extra_looks(walls: WallSet, pose: Sequence[float], taken: Sequence[float],
                s: RelocateSettings, count: int = 4,
                reach: float = math.radians(150.0),
                head: Optional[float] = None) -> List[float]:
    """Return up to ``count`` head angles whose cones meet a wall clear of its ends.

    Spread out: each the one furthest in angle from the looks already taken or chosen, so
    that together the looks fix the heading and both coordinates of the place. With the
    head's angle ``head``, in the order of one sweep that ends nearest it: the head turns
    18 deg/s, and the plan's next look is likely to be about where the head was.
    """
    x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
    candidates = []
    for deg in range(-int(math.degrees(reach)), int(math.degrees(reach)) + 1, 10):
        h = math.radians(deg)
        d = yaw + h
        r = walls.fan(x, y, d, s.half_angle, s.d_max, s.rays)
        if r < s.d_max - s.no_echo_margin and \
                not walls.near_corner(x, y, d, s.half_angle, s.d_max, s.rays) and \
                walls.incidence(x, y, d, s.d_max) < math.radians(70):
            candidates.append(h)
    chosen: List[float] = []
    have = list(taken)
    while candidates and len(chosen) < count:
        pick = max(candidates, key=lambda h: min((abs(h - t) for t in have), default=math.pi))
        if have and min(abs(pick - t) for t in have) < math.radians(15):
            break
        chosen.append(pick)
        have.append(pick)
        candidates.remove(pick)
    if head is not None and chosen:
        chosen.sort()
        if abs(head - chosen[-1]) > abs(head - chosen[0]):
            chosen.reverse()
    return chosen
