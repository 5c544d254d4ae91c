"""The route_planner node: regions and V-areas at start-up, routes on request (docs/route.md).

Services (nav_msgs/srv/GetPlan):

* ``/bumpers/navigate``: plan and publish the route on ``/bumpers/route`` (latched
  ``bumpers/route/1``, a new goal id each time) for the execution nodes; answer with the Path.
* ``/route_planner/plan_route``: plan only; nothing is published or executed.

A refused query (start or goal not finite, outside the map, inside a wall, outside the
building, start = goal, unreachable, a bad tolerance, a frame other than ``map``) answers an
empty Path and publishes the reason on ``/bumpers/events``. A start with an empty frame id
and a zero pose means the map's ``robot_start``; the request's ``tolerance`` lets an
obstructed goal move to the nearest free point within that distance (``inf``: any).

Also publishes, latched: ``/map`` (nav_msgs/OccupancyGrid of the walls) and
``/route_planner/regions`` (visualization_msgs/MarkerArray: regions filled by type
(TRIANGLE_LIST per type, ns ``regions_0F``..``regions_3F``), the region outlines
(LINE_LIST ``region_outlines``), the V-area borders (LINE_LIST ``v_area_borders``) and
the last route (LINE_STRIP ``route``), the latter from a second latched writer on the
same topic, so each plan re-sends the route only). Parameters: the shared ``map`` and
``robot``, and ``route_config`` (the settings file, default ``route_planner.yaml`` under
config/).
"""

import math
import sys
import uuid

from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
import numpy as np
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from bumpers_ros import paths
from bumpers_ros.nodes.common import (BumpersNode, LATCHED, run, SERVICE_QOS, set_yaw,
                                      StartupError)
from bumpers_ros.payload import encode
from bumpers_ros.route.outline import border_segments, label_boxes
from bumpers_ros.route.planner import (Route, ROUTE_SCHEMA, RoutePlanner, RouteRefusal,
                                       specular_max_incidence)
from bumpers_ros.route.settings import load_settings, SettingsError
from bumpers_ros.world import load_map, load_robot, MapError, RobotConfigError

FRAME = 'map'
TYPE_COLOURS = {'0F': (0.85, 0.2, 0.2), '1F': (0.95, 0.8, 0.2), '2F': (0.3, 0.75, 0.3),
                '3F': (0.25, 0.45, 0.9)}


class RoutePlannerNode(BumpersNode):
    """Serves /bumpers/navigate and /route_planner/plan_route on one preprocessed map."""

    def __init__(self):
        super().__init__('route_planner')
        self.declare_parameter('route_config', 'route_planner.yaml')
        try:
            m = load_map(self.map_file())
            robot = load_robot(self.robot_file())
            settings = load_settings(paths.config_path(
                self.get_parameter('route_config').value))
            self.planner = RoutePlanner(m, robot.radius, robot.d_max, settings,
                                        specular_max_incidence(robot))
        except (MapError, RobotConfigError, SettingsError) as exc:
            raise StartupError(str(exc)) from None
        for warning in m.warnings:
            self.get_logger().warning(warning)
        summary = self.planner.model.summary()
        self.get_logger().info(
            f'map {m.name}: {summary["regions"]} regions, {summary["v_areas"]} V-areas, '
            f'{summary["v_regions"]} V-regions in {self.planner.preprocess_seconds:.2f} s')
        self._route_pub = self.create_publisher(String, '/bumpers/route', LATCHED)
        self._map_pub = self.create_publisher(OccupancyGrid, '/map', LATCHED)
        # Two latched writers on one topic: the map's markers once, the route at each plan.
        # A late subscriber (RViz) gets the last message of each; RViz keys markers by
        # (ns, id), so a route update replaces the route only, and no query pays for
        # re-sending the regions (about 0.1 s for the office's 170 000 points).
        self._markers_pub = self.create_publisher(MarkerArray, '/route_planner/regions', LATCHED)
        self._route_markers_pub = self.create_publisher(MarkerArray, '/route_planner/regions',
                                                        LATCHED)
        self._static_markers = self._region_markers()
        self._map_pub.publish(self._occupancy())
        self._markers_pub.publish(MarkerArray(markers=self._static_markers))
        # a deep request queue: a burst of parallel requests is answered, not lost (issue 7)
        self.create_service(GetPlan, '/bumpers/navigate', self._navigate,
                            qos_profile=SERVICE_QOS)
        self.create_service(GetPlan, '/route_planner/plan_route', self._plan_route,
                            qos_profile=SERVICE_QOS)

    # -- services ---------------------------------------------------------------------------

    def _navigate(self, request, response):
        route = self._plan(request, '/bumpers/navigate')
        response.plan = self._path(route, request)
        if route is not None:
            goal_id = uuid.uuid4().hex[:12]
            self._route_pub.publish(String(data=encode(ROUTE_SCHEMA,
                                                       **route.payload(goal_id))))
            self.event('info', 'route_published',
                       f'goal {goal_id}: {len(route.segments)} segments, '
                       f'{route.length:.2f} m', goal_id=goal_id,
                       crosses_0f=route.crosses_0f)
        return response

    def _plan_route(self, request, response):
        route = self._plan(request, '/route_planner/plan_route')
        response.plan = self._path(route, request)
        return response

    def _plan(self, request, service: str):
        """Check the request, plan, and draw the route; None (and an event) if refused."""
        try:
            start, goal, yaw = self._endpoints(request)
            route = self.planner.plan(start, goal, float(request.tolerance), start_yaw=yaw)
        except RouteRefusal as exc:
            self.event('warn', 'route_refused', f'{service}: {exc}', reason=exc.kind,
                       service=service)
            return None
        if route.crosses_0f:
            self.event('warn', 'route_crosses_0f',
                       f'{service}: the only route crosses a 0F region (dead reckoning)',
                       service=service)
        self._route_markers_pub.publish(MarkerArray(markers=[self._route_marker(route)]))
        return route

    def _endpoints(self, request):
        """Start, goal and the start heading (None: unknown) of a GetPlan request.

        Raises RouteRefusal. The heading is the map's start heading for an empty start, else
        the start pose's orientation when it is a quaternion (a zero one means unknown).
        """
        s, g = request.start, request.goal
        sp, gp = s.pose.position, g.pose.position
        q = s.pose.orientation
        norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)) \
            if math.isfinite(norm) and norm > 1e-9 else None
        if g.header.frame_id != FRAME:
            raise RouteRefusal('bad_frame', f'goal frame is {g.header.frame_id!r}; '
                               f'only {FRAME!r} is supported')
        if s.header.frame_id == '' and sp.x == 0.0 and sp.y == 0.0 and sp.z == 0.0:
            start = self.planner.map.robot_start[:2]
            yaw = self.planner.map.robot_start[2]
        elif s.header.frame_id != FRAME:
            raise RouteRefusal('bad_frame', f'start frame is {s.header.frame_id!r}; '
                               f'only {FRAME!r} is supported')
        else:
            start = (sp.x, sp.y)
        for what, p in (('start', start), ('goal', (gp.x, gp.y))):
            if not all(math.isfinite(v) for v in p):
                raise RouteRefusal('not_finite', f'{what} ({p[0]}, {p[1]}) is not finite')
        return start, (gp.x, gp.y), yaw

    # -- messages ---------------------------------------------------------------------------

    def _path(self, route, request) -> Path:
        path = Path()
        path.header.frame_id = FRAME
        path.header.stamp = self.get_clock().now().to_msg()
        if route is None:
            return path
        for x, y, yaw in route.poses():
            ps = PoseStamped()
            ps.header = path.header
            ps.pose.position.x, ps.pose.position.y = float(x), float(y)
            set_yaw(ps.pose.orientation, yaw)
            path.poses.append(ps)
        q = request.goal.pose.orientation
        if path.poses and abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) < 1e-3:
            path.poses[-1].pose.orientation = q
        return path

    def _occupancy(self) -> OccupancyGrid:
        r = self.planner.model.raster
        msg = OccupancyGrid()
        msg.header.frame_id = FRAME
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.info.resolution = float(r.res)
        msg.info.width, msg.info.height = r.nx, r.ny
        msg.info.origin.position.x, msg.info.origin.position.y = float(r.x0), float(r.y0)
        msg.info.origin.orientation.w = 1.0
        wall = (r.dist <= 0.75 * r.res) | r.inside
        grown = ~self.planner.model.free
        data = np.where(wall, 100, np.where(grown, 50, 0)).astype(np.int8)
        msg.data = data.ravel().tolist()
        return msg

    def _region_markers(self):
        """Regions filled by type, their outlines, the V-area borders (RViz, latched)."""
        model = self.planner.model
        r = model.raster
        grid = (r.x0, r.y0, r.res)
        stamp = self.get_clock().now().to_msg()
        markers = []
        codes = {name: k for k, name in enumerate(TYPE_COLOURS)}
        region_code = np.array([codes[reg.type.value] for reg in model.regions], dtype=np.int64)
        type_grid = np.where(model.free, region_code[np.maximum(model.region_grid, 0)], -1)
        lab, boxes = label_boxes(type_grid)
        for k, (name, rgb) in enumerate(TYPE_COLOURS.items()):
            mk = self._marker(k, f'regions_{name}', Marker.TRIANGLE_LIST, stamp, rgb, 0.35)
            mk.scale.x = mk.scale.y = mk.scale.z = 1.0
            b = boxes[lab == k]
            x0, x1 = r.x0 + b[:, 2] * r.res, r.x0 + b[:, 3] * r.res
            y0, y1 = r.y0 + b[:, 0] * r.res, r.y0 + b[:, 1] * r.res
            corners = np.stack([x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1], axis=1)
            mk.points = _points(corners.reshape(-1, 2), 0.0)
            markers.append(mk)
        outline = []
        for reg in model.regions:
            for poly in getattr(reg.polygon, 'geoms', [reg.polygon]):
                for ring in [poly.exterior, *poly.interiors]:
                    c = np.asarray(ring.coords)
                    outline.append(np.column_stack([c[:-1], c[1:]]))
        mk = self._marker(8, 'region_outlines', Marker.LINE_LIST, stamp, (0.2, 0.2, 0.2), 0.8)
        mk.scale.x = 0.02
        mk.points = _points(np.vstack(outline).reshape(-1, 2), 0.01) if outline else []
        markers.append(mk)
        borders = border_segments(model.varea_grid, model.free, grid)
        mk = self._marker(10, 'v_area_borders', Marker.LINE_LIST, stamp, (0.1, 0.1, 0.1), 0.9)
        mk.scale.x = 0.03
        mk.points = _points(borders.reshape(-1, 2), 0.02)
        markers.append(mk)
        return markers

    def _route_marker(self, route: Route) -> Marker:
        mk = self._marker(20, 'route', Marker.LINE_STRIP, self.get_clock().now().to_msg(),
                          (1.0, 0.0, 1.0), 1.0)
        mk.scale.x = 0.05
        mk.points = [Point(x=float(x), y=float(y), z=0.05) for x, y in route.points]
        return mk

    @staticmethod
    def _marker(mid: int, ns: str, kind: int, stamp, rgb, alpha: float) -> Marker:
        mk = Marker()
        mk.header.frame_id = FRAME
        mk.header.stamp = stamp
        mk.ns, mk.id, mk.type, mk.action = ns, mid, kind, Marker.ADD
        mk.pose.orientation.w = 1.0
        mk.color = ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=alpha)
        return mk


def _points(xy: np.ndarray, z: float):
    """Return geometry_msgs Points for an (n, 2) array."""
    return [Point(x=x, y=y, z=z) for x, y in xy.astype(float).tolist()]


def main(args=None):
    sys.exit(run(RoutePlannerNode, args))


if __name__ == '__main__':
    main()
