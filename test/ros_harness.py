"""Helpers for node-level tests: start node processes, talk to them from an rclpy node."""

import atexit
import itertools
import os
from pathlib import Path
import signal
import subprocess
import time
from typing import Callable, List, Optional

ROOT = Path(__file__).resolve().parents[1]
# BUMPERS_INSTALL points the tests at another install tree (a private colcon build).
INSTALL = Path(os.environ.get('BUMPERS_INSTALL', ROOT / 'install'))
EXE_DIR = INSTALL / 'lib' / 'bumpers_ros'
LOG_DIR = ROOT / 'log' / 'test-nodes'
_live: List[subprocess.Popen] = []
_counter = itertools.count()


def _param(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


class NodeProcesses:
    """Node processes started for one test; ``stop_all`` ends each one by its PID."""

    def __init__(self):
        self.procs: List[subprocess.Popen] = []

    def start(self, exe: str, *args: str, **params) -> subprocess.Popen:
        """Run ``install/lib/bumpers_ros/<exe>`` with ``--ros-args -p k:=v`` for each param."""
        path = EXE_DIR / exe
        if not path.exists():
            raise FileNotFoundError(f'{path} is missing: run `make build` first')
        cmd = [str(path), *args]
        if params:
            cmd.append('--ros-args')
            for k, v in params.items():
                cmd += ['-p', f'{k}:={_param(v)}']
        LOG_DIR.mkdir(parents=True, exist_ok=True)
        log = open(LOG_DIR / f'{exe}-{os.getpid()}-{next(_counter)}.log', 'w')
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                   PYTHONUNBUFFERED='1')
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
        proc.log_path = log.name
        log.close()
        self.procs.append(proc)
        _live.append(proc)
        return proc

    def output(self, proc: subprocess.Popen) -> str:
        """Everything the process printed so far."""
        return Path(proc.log_path).read_text()

    def stop_all(self) -> None:
        for proc in self.procs:
            stop(proc)
        self.procs.clear()


def stop(proc: subprocess.Popen, timeout: float = 5.0) -> Optional[int]:
    """SIGINT the process group, then SIGKILL it if it does not exit in ``timeout``."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout)
    if proc in _live:
        _live.remove(proc)
    return proc.returncode


@atexit.register
def _stop_leftovers():
    for proc in list(_live):
        stop(proc, timeout=2.0)


def _qos(latched: bool):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    durability = DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE
    return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=durability)


class RosClient:
    """An rclpy node owned by a test: subscribe, publish, call services, wait for conditions."""

    def __init__(self, name: str = 'bumpers_test_client'):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.node = rclpy.create_node(f'{name}_{os.getpid()}_{next(_counter)}')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def collect(self, msg_type, topic: str, latched: bool = False, qos=None) -> list:
        """Subscribe and return the list the received messages are appended to.

        ``latched=True`` subscribes transient-local, to hear a latched topic's last message.
        """
        received: list = []
        self.node.create_subscription(msg_type, topic, received.append,
                                      qos or _qos(latched))
        return received

    def publisher(self, msg_type, topic: str, latched: bool = False, qos=None):
        """Create a publisher on ``topic`` (reliable; transient-local if ``latched``)."""
        return self.node.create_publisher(msg_type, topic, qos or _qos(latched))

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def wait_for(self, predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
        """Spin until ``predicate()`` is true or ``timeout`` seconds pass; return the result."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def call(self, srv_type, name: str, request, timeout: float = 20.0):
        """Call a service (waiting for it to appear); return the response or raise."""
        client = self.node.create_client(srv_type, name)
        try:
            if not self.wait_for(client.service_is_ready, timeout):
                raise TimeoutError(f'service {name} did not appear within {timeout} s')
            future = client.call_async(request)
            if not self.wait_for(future.done, timeout):
                raise TimeoutError(f'service {name} did not answer within {timeout} s')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
