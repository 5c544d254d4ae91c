"""Shared pytest setup: ROS environment (loopback only, own domain), node processes, clients.

Node-level tests start nodes as separate processes from ``install/lib/bumpers_ros/<exe>``
(what ``ros2 run`` executes) and always stop them, also when a test fails.
"""

import os
from pathlib import Path
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

# Network rule: DDS discovery stays on loopback; each test run gets its own domain.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(10 + os.getpid() % 90))

from ros_harness import NodeProcesses, RosClient  # noqa: E402, I100, I202


@pytest.fixture
def nodes():
    """Start node executables with ``nodes.start(exe, **params)``; all stop at teardown."""
    procs = NodeProcesses()
    try:
        yield procs
    finally:
        procs.stop_all()


@pytest.fixture(scope='session')
def _rclpy_context():
    rclpy = pytest.importorskip('rclpy')
    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()


@pytest.fixture
def ros(_rclpy_context):
    """Give the test an rclpy client node, destroyed after the test."""
    client = RosClient()
    try:
        yield client
    finally:
        client.close()


def pytest_collection_modifyitems(items):
    """Give node-level tests one rerun: DDS discovery on a loaded 2-core machine can be slow.

    A rerun shows as ``R`` in the report and in the summary, so a flaky test stays visible.
    """
    for item in items:
        if {'nodes', 'ros'} & set(getattr(item, 'fixturenames', ())):
            item.add_marker(pytest.mark.ros)
            item.add_marker(pytest.mark.flaky(reruns=1, reruns_delay=1))


def pytest_report_header(config):
    return (f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]} '
            f'ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]}')
