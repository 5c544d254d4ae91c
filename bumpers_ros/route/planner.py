"""The route planner of seed section 2.5: preprocess a map once, then answer queries.

    planner = RoutePlanner(load_map('maps/hall_132.yaml'), radius=cfg.radius, d_max=cfg.d_max)
    route = planner.plan((2.0, 2.0), (18.0, 2.0))     # a Route, or raises RouteRefusal
    route.payload(goal_id='g1')                        # the bumpers/route/1 document

Refusals (:class:`RouteRefusal`) carry a ``kind`` the node reports on /bumpers/events:
``bad_point``, ``bad_tolerance``, ``not_finite``, ``outside_map``, ``in_wall``,
``outside_building``, ``already_there``, ``unreachable``.

The ``bumpers/route/1`` payload (docs/route.md has every field)::

    goal_id, frame_id 'map', map, radius R, d_max, start [x, y], start_yaw (rad, or null:
    the robot's heading at the start, when the query gave one), goal [x, y], length,
    crosses_0f, conduit [{v_region, region, type, wall}], path [[x, y]...],
    segments [{index, type '0F'..'3F', feedback, zero_f, v_regions, regions,
               wall {id, line, edges, geometry [[x, y], [x, y]], side left|right, distance},
               width, min_width, length, min_length, max_length,
               entry {x, y, yaw}, exit {x, y, yaw},
               landmark {kind far_wall|corner|opening|door|region_change|goal, distance,
                         bounds, side, n, wall, incidence_deg, openings [...], doors [...]},
               openings {left: [...], right: [...]}, doors {left: [...], right: [...]},
               v_areas [...], path [[x, y]...]}]
"""

from dataclasses import dataclass
import math
import time
from typing import List, Optional, Sequence, Tuple

import numpy as np
from shapely.geometry import Point
from shapely.ops import nearest_points, unary_union

from bumpers_ros.route.centerline import route_through, wall_tree
from bumpers_ros.route.conduit import Conduit, find_conduit, search_graph
from bumpers_ros.route.regions import RegionType
from bumpers_ros.route.segments import build_segments, Segment
from bumpers_ros.route.settings import Settings, settings_or_default
from bumpers_ros.route.spatial import build_model, SpatialModel
from bumpers_ros.world.map import Map

Point2 = Tuple[float, float]
ROUTE_SCHEMA = 'bumpers/route/1'


class RouteRefusal(ValueError):
    """A query the planner cannot answer; ``kind`` names the reason for the events topic."""

    def __init__(self, kind: str, message: str):
        self.kind = kind
        super().__init__(message)


@dataclass
class Route:
    """A planned route: the polyline, the conduit it follows and its segments."""

    start: Point2
    goal: Point2
    points: List[Point2]
    conduit: Conduit
    segments: List[Segment]
    model: SpatialModel
    seconds: float
    start_yaw: Optional[float] = None      # the robot's heading at the start, if known

    @property
    def length(self) -> float:
        return sum(math.dist(self.points[k], self.points[k + 1])
                   for k in range(len(self.points) - 1))

    @property
    def crosses_0f(self) -> bool:
        return self.conduit.crosses_0f or any(s.type is RegionType.F0 for s in self.segments)

    def poses(self) -> List[Tuple[float, float, float]]:
        """(x, y, yaw) at each vertex, yaw along the next leg (the last keeps the previous)."""
        out = []
        for k, p in enumerate(self.points):
            q = self.points[k + 1] if k + 1 < len(self.points) else None
            if q is None:
                yaw = out[-1][2] if out else 0.0
            else:
                yaw = math.atan2(q[1] - p[1], q[0] - p[0])
            out.append((p[0], p[1], yaw))
        return out

    def payload(self, goal_id: str) -> dict:
        """Return the ``bumpers/route/1`` fields (docs/route.md; encode with payload.encode)."""
        m = self.model
        vrs = m.vregions
        return {
            'goal_id': goal_id,
            'frame_id': 'map',
            'map': m.map.name,
            'radius': round(m.radius, 4),
            'd_max': round(m.d_max, 4),
            'start': [round(v, 4) for v in self.start],
            'start_yaw': None if self.start_yaw is None else round(self.start_yaw, 4),
            'goal': [round(v, 4) for v in self.goal],
            'length': round(self.length, 4),
            'crosses_0f': self.crosses_0f,
            'conduit': [{'v_region': n, 'region': vrs[n].region, 'type': vrs[n].type.value,
                         'wall': m.lines[vrs[n].line].wall_id} for n in self.conduit.nodes],
            'path': [[round(x, 4), round(y, 4)] for x, y in self.points],
            'segments': [s.as_dict() for s in self.segments],
        }


RELAX_MARGIN = 1e-3      # m: a relaxed goal lies this far beyond the walls grown by R


def _point(what: str, p) -> Tuple[float, float]:
    """Read an (x, y) pair (a sequence of two real numbers) or raise RouteRefusal."""
    try:
        if isinstance(p, (str, bytes)) or len(p) < 2:
            raise TypeError
        x, y = p[0], p[1]
        if any(isinstance(v, (bool, str, bytes)) for v in (x, y)):
            raise TypeError
        return float(x), float(y)
    except (TypeError, ValueError, IndexError, KeyError, OverflowError):
        shown = repr(p)
        shown = shown if len(shown) <= 80 else shown[:77] + '...'
        raise RouteRefusal('bad_point', f'{what} {shown} is not an (x, y) pair of numbers') \
            from None


def _tolerance(tolerance) -> float:
    """Check a GetPlan tolerance: a non-negative number of metres (inf: any distance)."""
    if isinstance(tolerance, (bool, str, bytes)):
        raise RouteRefusal('bad_tolerance', f'tolerance {tolerance!r} is not a number')
    try:
        t = float(tolerance)
    except (TypeError, ValueError, OverflowError):
        raise RouteRefusal('bad_tolerance', f'tolerance {tolerance!r} is not a number') from None
    if math.isnan(t) or t < 0:
        raise RouteRefusal('bad_tolerance', f'tolerance {t} must be a non-negative number of '
                           f'metres (or inf)')
    return t


def specular_max_incidence(robot) -> float:
    """Return the robot file's sonar.specular_max_incidence_deg in radians (90 if absent)."""
    value = robot.sonar.get('specular_max_incidence_deg', 90.0)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 90:
        return math.pi / 2
    return math.radians(value)


def _span(m: SpatialModel) -> Tuple[float, float]:
    r = m.raster
    return r.nx * r.res, r.ny * r.res


class RoutePlanner:
    """Regions, V-areas and V-regions of one map (built once) and the route queries on them."""

    def __init__(self, m: Map, radius: float, d_max: float,
                 settings: Optional[Settings] = None,
                 specular_max_incidence: float = math.pi / 2):
        """Preprocess ``m`` for a robot of radius R and sonar range D_max (2.2.2).

        ``specular_max_incidence`` (rad, the robot file's sonar
        ``specular_max_incidence_deg``): a wall marked specular ends a segment as a landmark
        only if the ray ahead meets it closer to its normal than this (else no echo).
        """
        self.settings = settings_or_default(settings)
        t0 = time.perf_counter()
        self.model = build_model(m, radius, d_max, self.settings.resolution,
                                 self.settings.typing, self.settings.min_v_region_area,
                                 self.settings.max_cells)
        self.model.specular_max_incidence = float(specular_max_incidence)
        search_graph(self.model, self.settings.search)    # built here, not by the 1st query
        wall_tree(self.model)
        self.preprocess_seconds = time.perf_counter() - t0

    @property
    def map(self) -> Map:
        return self.model.map

    def check_point(self, what: str, p) -> Tuple[int, int]:
        """Validate a start or goal; return its free cell or raise RouteRefusal."""
        x, y = _point(what, p)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise RouteRefusal('not_finite', f'{what} ({x}, {y}) is not a finite point')
        m = self.model
        if not m.raster.contains(x, y):
            x0, y0, x1, y1 = m.map.bounds()
            raise RouteRefusal('outside_map', f'{what} ({x:g}, {y:g}) lies outside the map '
                               f'{m.map.name} (x {x0:g}..{x1:g}, y {y0:g}..{y1:g})')
        if m.map.point_in_wall(x, y, m.radius):
            raise RouteRefusal('in_wall', f'{what} ({x:g}, {y:g}) lies inside a wall or '
                               f'closer than the robot radius {m.radius:.3f} m to one')
        cell = m.nearest_free_cell(x, y, 2 * m.raster.res)
        if cell is None:
            raise RouteRefusal('in_wall', f'{what} ({x:g}, {y:g}) has no free space around it')
        if m.is_outside(cell):
            raise RouteRefusal('outside_building', f'{what} ({x:g}, {y:g}) lies outside the '
                               f'building: its free space reaches the edge of the map '
                               f'{m.map.name}, which the walls enclose elsewhere')
        return cell

    def relax_goal(self, goal, tolerance: float) -> Tuple[float, float]:
        """Move an obstructed goal to the nearest free point within ``tolerance`` (GetPlan).

        The nearest free point is exact (on the walls grown by R, 1 mm beyond), found with
        shapely among the walls within ``tolerance + R``; where it is not usable (outside
        the building, between cells) the nearest free cell centre within reach is taken.
        """
        m = self.model
        x, y = _point('goal', goal)
        reach = tolerance if math.isfinite(tolerance) else math.hypot(*_span(m))
        near = [m.map.walls[i] for i in m.map._wall_index.query(
            Point(x, y), predicate='dwithin', distance=reach + m.radius)]
        if near:
            grown = unary_union([w.geometry for w in near]).buffer(m.radius + RELAX_MARGIN,
                                                                   quad_segs=32)
            q, _ = nearest_points(grown.boundary, Point(x, y))
            if math.hypot(q.x - x, q.y - y) <= tolerance:
                try:
                    self.check_point('goal', (q.x, q.y))
                    return float(q.x), float(q.y)
                except RouteRefusal:
                    pass
        r = m.raster
        k = int(math.ceil(min(reach, math.hypot(*_span(m))) / r.res)) + 1
        jc = min(max(int((y - r.y0) / r.res), 0), r.ny - 1)
        ic = min(max(int((x - r.x0) / r.res), 0), r.nx - 1)
        j0, j1 = max(0, jc - k), min(r.ny, jc + k + 1)
        i0, i1 = max(0, ic - k), min(r.nx, ic + k + 1)
        jj, ii = np.nonzero(m.safe[j0:j1, i0:i1])
        if jj.size:
            cx = r.x0 + (ii + i0 + 0.5) * r.res
            cy = r.y0 + (jj + j0 + 0.5) * r.res
            d = np.hypot(cx - x, cy - y)
            for best in np.argsort(d)[:64]:
                if d[best] > tolerance:
                    break
                try:
                    self.check_point('goal', (cx[best], cy[best]))
                    return float(cx[best]), float(cy[best])
                except RouteRefusal:
                    continue
        raise RouteRefusal('in_wall', f'goal ({x:g}, {y:g}) lies inside a wall or closer than '
                           f'the robot radius {m.radius:.3f} m to one, and no free point lies '
                           f'within the tolerance {tolerance:g} m')

    def plan(self, start: Sequence[float], goal: Sequence[float],
             tolerance: float = 0.0, start_yaw: Optional[float] = None) -> Route:
        """Plan the easiest route (section 2.5.1) from start to goal, or raise RouteRefusal.

        ``tolerance`` (m): an obstructed goal may move this far to free space (as in GetPlan).
        ``start_yaw`` (rad): the robot's heading at the start, passed on to the payload so the
        interpreter's belief starts from it (the route's first leg may point elsewhere).
        """
        t0 = time.perf_counter()
        m = self.model
        tolerance = _tolerance(tolerance)
        a = self.check_point('start', start)
        try:
            b = self.check_point('goal', goal)
        except RouteRefusal as exc:
            if exc.kind != 'in_wall' or not tolerance > 0:
                raise
            goal = self.relax_goal(goal, tolerance)
            b = self.check_point('goal', goal)
        s, g = _point('start', start), _point('goal', goal)
        if math.dist(s, g) < m.raster.res:
            raise RouteRefusal('already_there', f'start ({s[0]:g}, {s[1]:g}) and goal '
                               f'({g[0]:g}, {g[1]:g}) are {math.dist(s, g):.3f} m apart, '
                               f'less than one raster cell ({m.raster.res:g} m): no route')
        if m.component[a] != m.component[b]:
            raise RouteRefusal('unreachable', f'goal ({g[0]:g}, {g[1]:g}) cannot be reached '
                               f'from ({s[0]:g}, {s[1]:g}): no free passage at least '
                               f'{2 * m.radius:.3f} m wide joins them')
        conduit = find_conduit(m, s, g, int(m.vregion_grid[a]), int(m.vregion_grid[b]),
                               self.settings.search)
        if conduit is None:
            raise RouteRefusal('unreachable', f'no conduit of V-regions joins ({s[0]:g}, '
                               f'{s[1]:g}) to ({g[0]:g}, {g[1]:g})')
        points = route_through(m, conduit.nodes, conduit.points, conduit.crosses_0f)
        if not points:
            raise RouteRefusal('unreachable', f'no collision-free path through the conduit '
                               f'from ({s[0]:g}, {s[1]:g}) to ({g[0]:g}, {g[1]:g})')
        segments = build_segments(m, points, self.settings.route)
        yaw = None if start_yaw is None or not math.isfinite(start_yaw) else \
            math.atan2(math.sin(start_yaw), math.cos(start_yaw))
        return Route(s, g, points, conduit, segments, m, time.perf_counter() - t0, yaw)
