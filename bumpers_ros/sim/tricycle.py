"""Kinematic tricycle: one front wheel drives and steers (docs/simulator.md).

The kinematics of ros2_controllers' ``tricycle_controller``: the rear-axle midpoint moves
x' = v cos(alpha) cos(theta), y' = v cos(alpha) sin(theta), theta' = v sin(alpha) / L, where v is
the front wheel's speed and alpha its steering angle. ``base_link`` is the body centre,
half the wheelbase ahead of the rear axle, where the head and sonar sit.
"""

from dataclasses import dataclass
import math


@dataclass
class TricyclePose:
    """True planar pose of the body centre in the map frame (m, m, rad)."""

    x: float
    y: float
    theta: float


def advance(pose: TricyclePose, ds: float, alpha: float, wheelbase: float) -> TricyclePose:
    """Roll the front wheel ``ds`` metres at steering angle ``alpha`` (midpoint rule).

    Exact for straight travel; for a step of a few millimetres the error on arcs is negligible.
    """
    half = 0.5 * wheelbase
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    rx, ry = pose.x - half * c, pose.y - half * s        # rear-axle midpoint
    dtheta = ds * math.sin(alpha) / wheelbase
    mid = pose.theta + 0.5 * dtheta
    dr = ds * math.cos(alpha)
    rx += dr * math.cos(mid)
    ry += dr * math.sin(mid)
    theta = pose.theta + dtheta
    return TricyclePose(rx + half * math.cos(theta), ry + half * math.sin(theta),
                        wrap(theta))


def wrap(angle: float) -> float:
    """Wrap an angle into (-pi, pi]."""
    a = math.fmod(angle + math.pi, 2 * math.pi)
    if a <= 0:
        a += 2 * math.pi
    return a - math.pi
