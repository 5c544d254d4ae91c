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


# --- issue 7, item 13: children die with bringup, signal deaths are reported ----------------

def _fake_suite(tmp_path, script: str, names=('simulator', 'task_scheduler')):
    for name in names:
        exe = tmp_path / name
        exe.write_text('#!/bin/sh\n' + script.replace('NAME', name) + '\n')
        exe.chmod(0o755)


def _bringup(tmp_path, env=None):
    import subprocess
    import sys
    return subprocess.Popen([sys.executable, '-m', 'bumpers_ros.nodes.bringup', '--exe-dir',
                             str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True)


def _pids(proc, count):
    import time
    pids, end = {}, time.monotonic() + 20
    while len(pids) < count and time.monotonic() < end:
        found = re.search(r'started (\w+) \(pid (\d+)\)', proc.stdout.readline())
        if found:
            pids[found.group(1)] = int(found.group(2))
    return pids


def test_children_die_when_bringup_is_killed_with_sigkill(tmp_path):
    import time
    _fake_suite(tmp_path, 'exec sleep 60')
    proc = _bringup(tmp_path)
    pids = {}
    try:
        pids.update(_pids(proc, 2))
        assert len(pids) == 2 and all(_alive(p) for p in pids.values())
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        end = time.monotonic() + 10
        while any(_alive(p) for p in pids.values()) and time.monotonic() < end:
            time.sleep(0.05)
        assert not [n for n, p in pids.items() if _alive(p)]      # were orphaned before
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        for pid in pids.values():           # our own children only, by PID
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def test_a_child_killed_by_a_signal_is_reported_and_exits_128_plus_n(tmp_path):
    _fake_suite(tmp_path, 'sleep 0.5; kill -9 $$')
    proc = _bringup(tmp_path)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + 9, (out, err)                 # was 247 (-9 & 0xff)
    assert 'killed by signal 9 (SIGKILL); stopping all' in err


def test_an_empty_discovery_range_is_treated_as_unset(tmp_path):
    _fake_suite(tmp_path, f'echo "[$ROS_AUTOMATIC_DISCOVERY_RANGE]" > {tmp_path}/NAME.env; '
                          'sleep 0.3', names=('simulator',))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='')
    proc = _bringup(tmp_path, env)
    proc.communicate(timeout=30)
    assert (tmp_path / 'simulator.env').read_text().strip() == '[LOCALHOST]'   # was '[]'


def test_a_second_stop_signal_does_not_cut_bringups_stop_short(tmp_path):
    import time
    _fake_suite(tmp_path, "trap '' INT TERM; while :; do sleep 0.1; done")   # deaf children
    proc = _bringup(tmp_path)
    pids = {}
    try:
        pids.update(_pids(proc, 2))
        assert len(pids) == 2
        os.kill(proc.pid, signal.SIGINT)
        time.sleep(0.5)
        os.kill(proc.pid, signal.SIGTERM)       # while bringup waits for its children
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(20) == 0
        assert not [n for n, p in pids.items() if _alive(p)]      # were left running before
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        for pid in pids.values():
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
