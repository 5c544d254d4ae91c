"""Launch the Bumpers node suite: ``ros2 launch bumpers_ros bumpers.launch.py map:=office.yaml``.

The same nodes and parameters as the ``bringup`` executable (docs/design.md): exactly
the node executables installed in the package's lib directory, in pipeline order (a node not
written yet is left out, so the launch never aborts on a missing executable), and when one of
them exits the whole launch shuts down, so no node is left running without its parent.
"""

from pathlib import Path


def lib_dir() -> Path:
    """Return the package's executable directory: ament's prefix, else beside this file."""
    try:
        from ament_index_python.packages import get_package_prefix, PackageNotFoundError
        try:
            return Path(get_package_prefix('bumpers_ros')) / 'lib' / 'bumpers_ros'
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    # installed as <prefix>/share/bumpers_ros/launch/bumpers.launch.py
    return Path(__file__).resolve().parents[3] / 'lib' / 'bumpers_ros'


def launched_nodes(exe_dir=None):
    """List the executables the launch starts (the simulator is dropped with sim:=false)."""
    from bumpers_ros.nodes.bringup import installed_nodes
    return installed_nodes(exe_dir or lib_dir(), sim=True)


def generate_launch_description():
    """Return the launch description (the ``launch`` imports stay in here, see the tests)."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, Shutdown
    from launch.conditions import IfCondition
    from launch.substitutions import LaunchConfiguration, PythonExpression
    from launch_ros.actions import Node

    map_file = LaunchConfiguration('map')
    seed = LaunchConfiguration('seed')
    sim = LaunchConfiguration('sim')
    shared = {'map': map_file, 'seed': seed}
    nodes = []
    for exe in launched_nodes():
        if exe == 'simulator':
            nodes.append(Node(
                package='bumpers_ros', executable=exe, name=exe, output='screen',
                condition=IfCondition(sim), on_exit=Shutdown(reason='simulator exited'),
                parameters=[{**shared,
                             'real_time_factor': LaunchConfiguration('real_time_factor'),
                             'gui': LaunchConfiguration('gui')}]))
        else:
            nodes.append(Node(
                package='bumpers_ros', executable=exe, name=exe, output='screen',
                on_exit=Shutdown(reason=f'{exe} exited'),
                parameters=[{**shared, 'use_sim_time': PythonExpression(
                    ["'", sim, "' == 'true'"])}]))
    return LaunchDescription([
        DeclareLaunchArgument('map', default_value='second_left.yaml',
                              description='map YAML: a path or a name under share/maps'),
        DeclareLaunchArgument('seed', default_value='0', description='seed for every draw'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='simulated seconds per wall-clock second'),
        DeclareLaunchArgument('gui', default_value='false', description='PyBullet GUI'),
        DeclareLaunchArgument('sim', default_value='true',
                              description='start the PyBullet simulator'),
        *nodes,
    ])
