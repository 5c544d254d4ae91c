"""``sim_demo``: runs the scripted drive, prints the table, exits 0 and leaves no process."""

import os
import re
import signal
import subprocess
import time

from ros_harness import EXE_DIR

DEMO = EXE_DIR / 'sim_demo'


def gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def start_demo(*args):
    assert DEMO.exists(), 'run `make build` first'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    return subprocess.Popen([str(DEMO), *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env, start_new_session=True)


def test_demo_prints_the_table_and_stops_the_simulator():
    proc = start_demo('--real-time-factor', '60', '--seed', '1')
    try:
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, out
    pid = int(re.search(r'simulator pid (\d+)', out).group(1))
    assert gone(pid)
    assert 'encoder' in out and 'travel' in out and 'sonar' in out
    rows = [line for line in out.splitlines() if re.match(r'\s+\d+\.\d\s+\S', line)]
    assert len(rows) >= 12
    assert any('coasted' in r for r in rows) and any('head +90' in r for r in rows)
    assert 'dead reckoning from the counters ends at' in out


def test_demo_interrupted_still_stops_the_simulator():
    proc = start_demo('--real-time-factor', '2')
    try:
        line = ''
        end = time.monotonic() + 30
        while 'simulator pid' not in line and time.monotonic() < end:
            line = proc.stdout.readline()
        pid = int(re.search(r'simulator pid (\d+)', line).group(1))
        os.kill(proc.pid, signal.SIGINT)
        proc.wait(15)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130
    assert gone(pid)
