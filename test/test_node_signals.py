"""A node stops on SIGTERM as on Ctrl-C, also when busy, and no clean-up outlives its stop.

``ros2 launch`` and bringup's children (on their parent's death) get SIGTERM; rclpy's own
handler only shuts the context down, so a node busy in a callback or its constructor went
on. These run a real rclpy node through ``bumpers_ros.nodes.common.run``.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[1]

_PRELUDE = """
import sys, time
from rclpy.node import Node
from bumpers_ros.nodes.common import run
"""

_WORK = """
        print('busy', flush=True)
        end = time.monotonic() + 60.0
        while time.monotonic() < end:       # Python work: a long route query, a map's
            sum(range(1000))                # preprocessing
"""

BUSY_CALLBACK = _PRELUDE + """
class Busy(Node):
    def __init__(self):
        super().__init__('busy_node')
        self.create_timer(0.05, self.work)

    def work(self):""" + _WORK + """
sys.exit(run(Busy))
"""

BUSY_CONSTRUCTOR = _PRELUDE + """
class Slow(Node):
    def __init__(self):
        super().__init__('slow_node')""" + _WORK + """
sys.exit(run(Slow))
"""

HANGING_CLEANUP = _PRELUDE + """
class Stuck(Node):
    def __init__(self):
        super().__init__('stuck_node')
        print('busy', flush=True)

    def destroy_node(self):
        time.sleep(60.0)                    # a clean-up that never ends
        return super().destroy_node()

sys.exit(run(Stuck, cleanup_timeout=1.0))
"""


def _start(script: str) -> subprocess.Popen:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get('PYTHONPATH', '')]))
    proc = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    assert proc.stdout.readline().strip() == 'busy', proc.stderr.read()
    return proc


def _ended_within(proc: subprocess.Popen, seconds: float) -> bool:
    try:
        proc.wait(seconds)
        return True
    except subprocess.TimeoutExpired:
        return False


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(10)


@pytest.mark.parametrize('script', [BUSY_CALLBACK, BUSY_CONSTRUCTOR],
                         ids=['in_a_callback', 'in_its_constructor'])
def test_sigterm_stops_a_busy_node_cleanly(script):
    proc = _start(script)
    try:
        time.sleep(0.3)
        os.kill(proc.pid, signal.SIGTERM)
        assert _ended_within(proc, 10.0)        # was: on to the end of its 60 s of work
        assert proc.returncode == 0
        assert 'Traceback' not in proc.stderr.read()
    finally:
        _kill(proc)


def test_a_clean_up_that_hangs_ends_the_process_after_its_timeout():
    proc = _start(HANGING_CLEANUP)
    try:
        time.sleep(0.3)
        os.kill(proc.pid, signal.SIGINT)
        os.kill(proc.pid, signal.SIGTERM)       # a second signal does not cut it short either
        assert _ended_within(proc, 15.0)        # the 1 s timeout, not the 60 s sleep
        assert proc.returncode == -signal.SIGALRM
    finally:
        _kill(proc)
