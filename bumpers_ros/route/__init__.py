"""The route planner of seed sections 2.3-2.5: regions, V-areas, conduit, route segments.

ROS-free; the ``route_planner`` node (bumpers_ros.nodes.route_planner) wraps it. See
docs/route.md for the algorithm, its settings and the ``bumpers/route/1`` payload.
"""

from bumpers_ros.route.planner import Route, ROUTE_SCHEMA, RoutePlanner, RouteRefusal
from bumpers_ros.route.regions import RegionType
from bumpers_ros.route.settings import load_settings, Settings, SettingsError

__all__ = ['Route', 'ROUTE_SCHEMA', 'RoutePlanner', 'RouteRefusal', 'RegionType',
           'load_settings', 'Settings', 'SettingsError']
