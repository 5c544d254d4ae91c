"""Where the robot may be placed in the true world: the building's free space (docs/simulator.md).

The building is the union of the faces the walls enclose (shapely ``polygonize`` of every wall
side); a pose is placeable when its point lies in the building, is not inside a closed wall
(an obstacle such as the gymnasium's table) and is at least the body radius from every wall.
A map whose walls enclose nothing but obstacles has no known inside: there the pose must lie
within ``OPEN_MARGIN`` of the walls' bounding box.
"""

import math
from typing import Optional, Sequence

from shapely.geometry import LineString, Point, Polygon
from shapely.ops import polygonize, unary_union
from shapely.prepared import prep

from bumpers_ros.world.map import Map

OPEN_MARGIN = 10.0      # m around the walls of a map without an enclosed inside


class FreeSpace:
    """The true world's free space for the robot body: built once, asked at every placement."""

    def __init__(self, world: Map, radius: float):
        self.world, self.radius = world, float(radius)
        lines = [LineString(list(w.points) + [w.points[0]]) if w.closed
                 else LineString(w.points) for w in world.walls]
        closed = [w.geometry for w in world.walls if w.closed]
        solid = unary_union(closed) if closed else None
        # a face that is only the inside of obstacles (a table) does not make a building
        faces = [f for f in polygonize(unary_union(lines))
                 if solid is None or f.difference(solid).area > 1e-9]
        # holes are obstacles inside the building: filled here, tested one by one below
        self._building = prep(unary_union([Polygon(f.exterior) for f in faces])) \
            if faces else None
        self._obstacles = [(w.id, prep(w.geometry)) for w in world.walls if w.closed]

    def error(self, pose: Sequence[float]) -> Optional[str]:
        """Say why the robot cannot stand at ``pose`` (x, y, yaw); None if it can."""
        x, y, yaw = (float(v) for v in pose[:3])
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            return f'pose ({x:g}, {y:g}, {yaw:g}) is not finite'
        x0, y0, x1, y1 = self.world.bounds()
        if self._building is None:
            x0, y0, x1, y1 = x0 - OPEN_MARGIN, y0 - OPEN_MARGIN, x1 + OPEN_MARGIN, y1 + OPEN_MARGIN
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            return (f'({x:g}, {y:g}) is outside the map bounds '
                    f'[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]')
        pt = Point(x, y)
        if self._building is not None and not self._building.covers(pt):
            return f'({x:g}, {y:g}) is outside the building (no wall encloses it)'
        for wid, geom in self._obstacles:
            if geom.covers(pt):
                return f'({x:g}, {y:g}) puts the robot body in a wall (inside obstacle {wid})'
        if self.world.point_in_wall(x, y, self.radius):
            return (f'({x:g}, {y:g}) puts the robot body in a wall (closer than its radius '
                    f'{self.radius:g} m)')
        return None
