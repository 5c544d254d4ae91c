"""bringup starts every installed node with the shared parameters and stops them all."""

import os
import re
import signal

import pytest
from rosgraph_msgs.msg import Clock

pytestmark = pytest.mark.ros


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().split()[2] != 'Z'
    except FileNotFoundError:
        return False


def test_bringup_starts_the_suite_and_stops_every_child(nodes, ros):
    clock = ros.collect(Clock, '/clock')
    proc = nodes.start('bringup', '--map', 'second_left.yaml', '--seed', '1',
                       '--real-time-factor', '5')
    assert ros.wait_for(lambda: len(clock) >= 3, timeout=30), nodes.output(proc)
    children = {name: int(pid) for name, pid in
                re.findall(r'started (\w+) \(pid (\d+)\)', nodes.output(proc))}
    assert 'simulator' in children and 'route_planner' in children, nodes.output(proc)
    assert all(_alive(pid) for pid in children.values())

    os.kill(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=20) == 0, nodes.output(proc)
    assert 'Traceback' not in nodes.output(proc), nodes.output(proc)
    assert not [n for n, pid in children.items() if _alive(pid)], nodes.output(proc)


def test_bringup_refuses_without_node_executables(nodes, tmp_path):
    proc = nodes.start('bringup', '--exe-dir', str(tmp_path))
    assert proc.wait(timeout=20) == 2
    assert 'no node executables' in nodes.output(proc)
