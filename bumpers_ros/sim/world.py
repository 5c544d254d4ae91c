"""The PyBullet side of the simulator: walls, robot body, sonar fan and contact.

Each straight wall side becomes a static box, taller than the sonar, whose face lies on the
map's line (closed walls put the box inside the polygon; open walls centre it on the line,
which is only ``WALL_HALF_THICKNESS`` thick). The robot body is a cylinder the sonar rays do
not see (collision groups); contact queries only look at walls near the robot.
"""

from dataclasses import dataclass
import math
import os
from typing import List, Optional, Tuple

import numpy as np
import pybullet
import shapely

from bumpers_ros.sim.model import RobotModel
from bumpers_ros.world.map import Edge, Map

WALL_HALF_THICKNESS = 0.0025    # m
WALL_ABOVE_SONAR = 0.5          # m: walls reach this far above the sonar (section 2.2.2, rule 1)
WALL_GROUP, ROBOT_GROUP = 1, 2  # collision groups: rays are cast with mask WALL_GROUP


@dataclass(frozen=True)
class Contact:
    """The robot body touches a wall side."""

    edge: Edge
    point: Tuple[float, float]
    depth: float                # m of penetration (>= 0)


@dataclass(frozen=True)
class Echo:
    """The nearest wall return of one sonar fan (distance from the transducer)."""

    distance: float
    edge: Edge
    point: Tuple[float, float]
    rays_hit: int


class FloorSurfaces:
    """Fast floor-surface lookup with the semantics of ``Map.surface_at`` (last patch wins)."""

    def __init__(self, world: Map):
        self.default = world.default_surface
        self.names = [f.surface for f in world.floors]
        self.geoms = np.array([f.geometry for f in world.floors], dtype=object)
        if len(self.geoms):
            shapely.prepare(self.geoms)

    def at(self, x: float, y: float) -> str:
        """Return the surface under a point."""
        if not self.names:
            return self.default
        hits = np.flatnonzero(shapely.intersects_xy(self.geoms, x, y))
        return self.names[hits[-1]] if len(hits) else self.default


def _signed_area(points) -> float:
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(points, points[1:] + points[:1]))


class PyBulletWorld:
    """A PyBullet client holding one map's walls and the robot body."""

    def __init__(self, world: Map, model: RobotModel, gui: bool = False):
        self.model = model
        if gui and not os.environ.get('DISPLAY'):
            raise RuntimeError('gui: no display to open the PyBullet GUI on (DISPLAY is unset)')
        self.client = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if self.client < 0:
            raise RuntimeError('cannot start PyBullet' + (' GUI (no display?)' if gui else ''))
        self.wall_height = model.sonar_height + WALL_ABOVE_SONAR
        self.edges = {}
        for wall in world.walls:
            inward = 0.0
            if wall.closed:
                inward = 1.0 if _signed_area(list(wall.points)) > 0 else -1.0
            for edge in wall.edges():
                body = self._add_edge(edge, inward, wall.specular)
                self.edges[body] = (edge, wall.specular)
        p = pybullet
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=model.radius, height=model.height,
                                       physicsClientId=self.client)
        visual = -1
        if gui:
            visual = p.createVisualShape(p.GEOM_CYLINDER, radius=model.radius,
                                         length=model.height, rgbaColor=[0.9, 0.5, 0.1, 1],
                                         physicsClientId=self.client)
        self.robot = p.createMultiBody(1.0, shape, visual, basePosition=[0, 0, model.height / 2],
                                       physicsClientId=self.client)
        p.setCollisionFilterGroupMask(self.robot, -1, ROBOT_GROUP, WALL_GROUP,
                                      physicsClientId=self.client)
        self._pose = (0.0, 0.0, 0.0)
        n = model.sonar_rays
        self._fan = np.linspace(-model.sonar_half_angle, model.sonar_half_angle, n)

    def _add_edge(self, edge: Edge, inward: float, specular: bool) -> int:
        """One wall side as a static box (extended by the thickness at both ends: no gaps)."""
        p = pybullet
        (ax, ay), (bx, by) = edge.a, edge.b
        length = math.hypot(bx - ax, by - ay)
        ux, uy = (bx - ax) / length, (by - ay) / length
        h = WALL_HALF_THICKNESS
        # left normal (-uy, ux); a counter-clockwise polygon's inside is on the left
        cx = 0.5 * (ax + bx) + inward * h * -uy
        cy = 0.5 * (ay + by) + inward * h * ux
        half = [0.5 * length + h, h, 0.5 * self.wall_height]
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = -1
        if p.getConnectionInfo(self.client).get('connectionMethod') == p.GUI:
            colour = [0.4, 0.6, 0.9, 1] if specular else [0.7, 0.7, 0.7, 1]
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour,
                                         physicsClientId=self.client)
        body = p.createMultiBody(0, shape, visual, basePosition=[cx, cy, 0.5 * self.wall_height],
                                 baseOrientation=p.getQuaternionFromEuler(
                                     [0, 0, math.atan2(uy, ux)]),
                                 physicsClientId=self.client)
        p.setCollisionFilterGroupMask(body, -1, WALL_GROUP, 0xFFFF, physicsClientId=self.client)
        return body

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if self.client is not None and self.client >= 0:
            try:
                pybullet.disconnect(self.client)
            except pybullet.error:
                pass
            self.client = None

    def place_robot(self, x: float, y: float, yaw: float) -> None:
        """Move the robot body (kinematically) to a pose."""
        self._pose = (x, y, yaw)
        pybullet.resetBasePositionAndOrientation(
            self.robot, [x, y, self.model.height / 2],
            [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)], physicsClientId=self.client)

    def contacts(self) -> List[Contact]:
        """Wall sides the robot body touches or penetrates at its current pose."""
        p = pybullet
        x, y, _ = self._pose
        r = self.model.radius + 0.01
        near = p.getOverlappingObjects([x - r, y - r, 0.0], [x + r, y + r, self.model.height],
                                       physicsClientId=self.client) or ()
        found = []
        for body, _link in near:
            if body == self.robot or body not in self.edges:
                continue
            for pt in p.getClosestPoints(self.robot, body, 0.0, physicsClientId=self.client):
                if pt[8] <= 0.0:
                    found.append(Contact(self.edges[body][0], (pt[6][0], pt[6][1]), -pt[8]))
                    break
        return found

    def cast_fan(self, x: float, y: float, direction: float) -> Optional[Echo]:
        """Cast the sonar cone as a fan of rays; the nearest return, or None (section 2.2.2).

        Rays reach D_max; a ray meeting a specular wall above its incidence limit is lost.
        """
        m = self.model
        h = m.sonar_height
        ox = x + m.sonar_offset * math.cos(direction)
        oy = y + m.sonar_offset * math.sin(direction)
        angles = direction + self._fan
        dx, dy = np.cos(angles), np.sin(angles)
        d = m.d_max
        origin = [ox, oy, h]
        tos = np.column_stack([ox + d * dx, oy + d * dy, np.full(len(angles), h)]).tolist()
        hits = pybullet.rayTestBatch([origin] * len(angles), tos, collisionFilterMask=WALL_GROUP,
                                     physicsClientId=self.client)
        best, count = None, 0
        cos_limit = math.cos(m.specular_max_incidence)
        for i, hit in enumerate(hits):
            body = hit[0]
            if body < 0 or body not in self.edges:
                continue
            edge, specular = self.edges[body]
            if specular:
                n = hit[4]
                if -(n[0] * dx[i] + n[1] * dy[i]) < cos_limit:
                    continue
            count += 1
            dist = hit[2] * d
            if best is None or dist < best[0]:
                best = (dist, edge, (hit[3][0], hit[3][1]))
        if best is None:
            return None
        return Echo(best[0], best[1], best[2], count)
