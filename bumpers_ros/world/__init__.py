"""The map model (docs/maps.md) and the robot description shared by every module."""

from bumpers_ros.world.map import (Edge, Floor, load_map, Map, MapError, parse_map, Pose2D,
                                   UncertainGroup, Wall)
from bumpers_ros.world.robot import load_robot, RobotConfig, RobotConfigError

__all__ = ['Edge', 'Floor', 'load_map', 'Map', 'MapError', 'parse_map', 'Pose2D',
           'UncertainGroup', 'Wall', 'load_robot', 'RobotConfig', 'RobotConfigError']
