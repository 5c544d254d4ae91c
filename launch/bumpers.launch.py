"""Launch the Bumpers node suite: ``ros2 launch bumpers_ros bumpers.launch.py map:=office.yaml``.

The same nodes and parameters as the ``bringup`` executable (DESIGN.md sections 2, 10).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

PIPELINE = ('route_planner', 'plan_instantiator', 'task_scheduler', 'robot_interpreter')


def generate_launch_description():
    map_file = LaunchConfiguration('map')
    seed = LaunchConfiguration('seed')
    sim = LaunchConfiguration('sim')
    shared = {'map': map_file, 'seed': seed}
    simulator = Node(
        package='bumpers_ros', executable='simulator', name='simulator', output='screen',
        condition=IfCondition(sim),
        parameters=[{**shared, 'real_time_factor': LaunchConfiguration('real_time_factor'),
                     'gui': LaunchConfiguration('gui')}])
    others = [
        Node(package='bumpers_ros', executable=exe, name=exe, output='screen',
             parameters=[{**shared, 'use_sim_time': PythonExpression(["'", sim, "' == 'true'"])}])
        for exe in PIPELINE
    ]
    return LaunchDescription([
        DeclareLaunchArgument('map', default_value='second_left.yaml',
                              description='map YAML: a path or a name under share/maps'),
        DeclareLaunchArgument('seed', default_value='0', description='seed for every draw'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='simulated seconds per wall-clock second'),
        DeclareLaunchArgument('gui', default_value='false', description='PyBullet GUI'),
        DeclareLaunchArgument('sim', default_value='true',
                              description='start the PyBullet simulator'),
        simulator,
        *others,
    ])
