"""What every bumpers_ros node shares: QoS, shared parameters, events, payload checks, main()."""

import math
import signal
import sys
import time
from typing import Callable, Optional

from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from bumpers_ros import paths
from bumpers_ros.nodes.children import ignore_stop_signals
from bumpers_ros.payload import clip, decode, encode, MAX_ECHO, PayloadError

EVENT_SCHEMA = 'bumpers/event/1'
EVENTS_TOPIC = '/bumpers/events'

# Pipeline topics are latched: a late subscriber still gets the last message (docs/design.md).
LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
EVENTS_QOS = QoSProfile(depth=50, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
SENSOR_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# Services queue requests server-side: the default depth 10 silently drops a burst (4 clients x
# 50 parallel requests got 11 answers); every request must be answered (issue 7, item 11).
SERVICE_QOS = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


def read_only(description: str = '') -> ParameterDescriptor:
    """Descriptor of a parameter read once at start: ``ros2 param set`` is refused."""
    text = f'{description}; ' if description else ''
    return ParameterDescriptor(read_only=True,
                               description=text + 'read at start: restart the node to change it')


def yaw_of(q) -> float:
    """Return the yaw (rad) of a geometry_msgs Quaternion; the robot is planar.

    The quaternion is normalised first, so a finite but huge one (1e200) gives its yaw, not
    NaN; a zero or non-finite one gives NaN (callers refuse it).
    """
    scale = max(abs(q.x), abs(q.y), abs(q.z), abs(q.w))
    if not (math.isfinite(scale) and scale > 0.0):
        return math.nan
    x, y, z, w = q.x / scale, q.y / scale, q.z / scale, q.w / scale
    n2 = x * x + y * y + z * z + w * w
    return math.atan2(2.0 * (w * z + x * y), n2 - 2.0 * (y * y + z * z))


def set_yaw(q, yaw: float) -> None:
    """Write a planar yaw (rad) into a geometry_msgs Quaternion in place."""
    q.x = q.y = 0.0
    q.z, q.w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def event_payload(node: str, level: str, kind: str, message: str, **extra) -> str:
    """Return the JSON text of one ``bumpers/event/1`` event.

    Echoed input is bounded (:func:`bumpers_ros.payload.clip`: a 10 MB joint name must not make
    a 20 MB event) and non-finite numbers become null, so an event can never fail to encode.
    """
    return encode(EVENT_SCHEMA, node=node, level=level, kind=kind,
                  message=clip(str(message), 4 * MAX_ECHO), stamp=time.time(),
                  **{k: clip(v) for k, v in extra.items()})


class BumpersNode(Node):
    """A Node with the shared parameters and the ``/bumpers/events`` publisher.

    Shared parameters (same names in every node): ``map``, ``robot``, ``plan_library``, ``seed``.
    """

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        # read once at start: `ros2 param set` is refused with the reason instead of
        # reporting success and changing nothing (issue 7, item 8)
        self.declare_parameter('map', paths.DEFAULT_MAP, read_only('map YAML'))
        self.declare_parameter('robot', paths.DEFAULT_ROBOT, read_only('robot YAML'))
        self.declare_parameter('plan_library', paths.DEFAULT_PLAN_LIBRARY,
                               read_only('TSL plan library'))
        self.declare_parameter('seed', 0, read_only('seed of every random draw'))
        self._events = self.create_publisher(String, EVENTS_TOPIC, EVENTS_QOS)

    def map_file(self):
        """Return the resolved path of the ``map`` parameter."""
        return paths.map_path(self.get_parameter('map').value)

    def robot_file(self):
        """Return the resolved path of the ``robot`` parameter."""
        return paths.config_path(self.get_parameter('robot').value)

    def plan_library_file(self):
        """Return the resolved path of the ``plan_library`` parameter."""
        return paths.config_path(self.get_parameter('plan_library').value)

    def event(self, level: str, kind: str, message: str, **extra) -> None:
        """Log and publish an event on ``/bumpers/events`` (level: info, warn, error)."""
        # rclpy fixes a call site's severity on first use: one logging line per level.
        text = f'[{kind}] {clip(str(message), 4 * MAX_ECHO)}'
        if level == 'error':
            self.get_logger().error(text)
        elif level == 'warn':
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)
        self._events.publish(String(data=event_payload(self.get_name(), level, kind, message,
                                                       **extra)))

    def receive(self, msg: String, schema: str, topic: str, required=()) -> Optional[dict]:
        """Decode a JSON payload; on error, log it, publish an event and return None."""
        try:
            return decode(msg.data, schema, required)
        except PayloadError as exc:
            self.event('error', 'malformed_message', f'{topic}: {exc}', topic=topic,
                       received=msg.data)
            return None


CLEANUP_TIMEOUT_S = 10.0       # a node's clean-up after Ctrl-C or SIGTERM, at most


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(node_factory: Callable[[], Node], args=None,
        cleanup_timeout: float = CLEANUP_TIMEOUT_S) -> int:
    """Run a node the Jazzy way: init, build the node, spin, shut down cleanly on Ctrl-C.

    SIGTERM (``ros2 launch``'s second step, a parent's death) stops the node as Ctrl-C does,
    also in a busy callback or constructor: rclpy's own handler only shuts the context down
    and calls the handler that was there before it. A clean-up that has not ended after
    ``cleanup_timeout`` s ends the process (SIGALRM), so no node outlives its stop. A node
    constructor that raises ``StartupError(message)`` (a bad map or robot file) makes the
    process print the message and exit non-zero.
    """
    signal.signal(signal.SIGTERM, _interrupt)      # before init: rclpy chains to it
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    finally:
        # A second Ctrl-C or SIGTERM (a terminal signals the whole process group, bringup
        # signals its children again, a parent dies) must not interrupt the clean-up half-way;
        # the alarm's default action ends one that hangs (in DDS, say).
        ignore_stop_signals()
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.setitimer(signal.ITIMER_REAL, cleanup_timeout)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        signal.setitimer(signal.ITIMER_REAL, 0.0)
    return code


class StartupError(RuntimeError):
    """A node cannot start (bad map, robot or library file); the message says why."""
