"""ament_python setup for bumpers_ros: executables go to lib/bumpers_ros/ for `ros2 run`."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'bumpers_ros'


def tree(folder):
    """List (install dir, files) pairs for every file below a source folder."""
    pairs = {}
    for path in glob(os.path.join(folder, '**', '*'), recursive=True):
        if os.path.isfile(path):
            target = os.path.join('share', package_name, os.path.dirname(path))
            pairs.setdefault(target, []).append(path)
    return sorted(pairs.items())


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *tree('config'),
        *tree('maps'),
        *tree('launch'),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='bumpers_ros developers',
    maintainer_email='bumpers_ros@example.com',
    description='Bumpers planner (Miller, Yale 1985): ROS 2 nodes and a PyBullet tricycle robot',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'simulator = bumpers_ros.nodes.simulator:main',
            'route_planner = bumpers_ros.nodes.route_planner:main',
            'task_scheduler = bumpers_ros.nodes.task_scheduler:main',
            'bringup = bumpers_ros.nodes.bringup:main',
            'schedule = bumpers_ros.schedule.cli:main',
            'sim_demo = bumpers_ros.nodes.sim_demo:main',
            'render = bumpers_ros.route.render:main',
            'plan_instantiator = bumpers_ros.nodes.plan_instantiator:main',
            'instantiate = bumpers_ros.instantiate.cli:main',
            'robot_interpreter = bumpers_ros.nodes.robot_interpreter:main',
            'navigate = bumpers_ros.nodes.navigate:main',
        ],
    },
)
