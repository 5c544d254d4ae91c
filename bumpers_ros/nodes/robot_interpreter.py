"""The ``robot_interpreter`` node: itineraries in, the robot driven closed-loop (seed 1.3.2).

* ``/bumpers/schedule`` (latched ``bumpers/schedule/1``) -> compiled into a robot program
  (``bumpers_ros.interpret``), published on ``/bumpers/program`` (latched
  ``bumpers/program/1``: goal id, the Figure 1.14 text, instruction count) and executed;
* ``/bumpers/route`` (latched ``bumpers/route/1``): the segment paths of the same goal id;
* ``/robot/joint_states`` and ``/robot/sonar`` in (the robot's own counters and sonar: never
  ``/sim/ground_truth``), ``/sim/collision`` in (the bumper switch); ``/robot/cmd`` and
  ``/robot/ping`` out;
* ``/bumpers/status`` (``bumpers/status/1``, 4 Hz of wall time while running), ``/bumpers/result``
  (latched ``bumpers/result/1``), ``/bumpers/events``;
* for RViz (fixed frame ``map``): ``/bumpers/belief_pose`` (PoseStamped) and
  ``/robot_interpreter/sonar`` (MarkerArray: the believed path, the last beam, the hits);
* ``/bumpers/cancel`` (std_srvs/Trigger): stop the robot, result ``cancelled``.

One goal runs at a time: a schedule for another goal id while one runs is **refused** (result
``refused`` with the reason; the running goal goes on). A schedule for a goal id already
finished is ignored (latched topics replay). Nothing received can stop the node: a malformed
message is logged, published on ``/bumpers/events`` and ignored. When the robot's clock or
encoder goes back (the simulator restarted) the running goal ends in ``plan_failed``, stopped.
A latched schedule published before this interpreter started (it was restarted) is not run
(event ``stale_schedule``): that goal may have been driven already; send the goal again.
"""

from collections import deque
import math
import time
from typing import Any, Deque, Dict, Optional, Tuple

from geometry_msgs.msg import Point, PoseStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock as RclpyClock, ClockType
from sensor_msgs.msg import JointState, Range
from std_msgs.msg import Empty, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from bumpers_ros.interpret import compile_schedule, CompileError, Executor, Reading, RobotLimits
from bumpers_ros.interpret.executor import check_tunables, TUNABLES
from bumpers_ros.nodes.common import (BumpersNode, LATCHED, run, SENSOR_QOS, set_yaw,
                                      StartupError)
from bumpers_ros.payload import encode
from bumpers_ros.sim.model import robot_model
from bumpers_ros.world import load_map, load_robot, MapError, RobotConfigError

SCHEDULE_SCHEMA = 'bumpers/schedule/1'
ROUTE_SCHEMA = 'bumpers/route/1'
PROGRAM_SCHEMA = 'bumpers/program/1'
STATUS_SCHEMA = 'bumpers/status/1'
RESULT_SCHEMA = 'bumpers/result/1'
FRAME = 'map'
MAX_FINISHED = 100
CLOCK_JUMP = 0.5       # s: counters stamped this much earlier than the last = a restart
ENCODER_JUMP = 0.2     # m: an encoder this much below the last = a restart (it only counts up)


class TopicRobot:
    """The RobotInterface over ROS: ``/robot/cmd`` (JointState) and ``/robot/ping``."""

    def __init__(self, node: 'RobotInterpreter'):
        self.node = node

    def command(self, drive=None, steering=None, head=None, head_speed: float = 0.0) -> None:
        """Publish one command with only the joints given (the simulator's semantics)."""
        msg = JointState()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        if drive is not None:
            msg.name.append('drive_wheel')
            msg.position.append(0.0)
            msg.velocity.append(float(drive))
        if steering is not None:
            msg.name.append('steering')
            msg.position.append(float(steering))
            msg.velocity.append(0.0)
        if head is not None:
            msg.name.append('head')
            msg.position.append(float(head))
            msg.velocity.append(float(head_speed))
        if msg.name:
            self.node.cmd_pub.publish(msg)

    def ping(self) -> None:
        """Request one sonar reading."""
        self.node.ping_pub.publish(Empty())


class RobotInterpreter(BumpersNode):
    """Compile each goal's itinerary and run it on the robot's counters and sonar."""

    def __init__(self):
        super().__init__('robot_interpreter')
        self.declare_parameter('status_rate', 4.0)
        for name, (default, text) in TUNABLES.items():
            # any type: check_tunables names a bad one (door_lead:=1 is a number too)
            self.declare_parameter(name, default, ParameterDescriptor(
                description=text, dynamic_typing=True))
        try:
            self.map = load_map(self.map_file())
            self.limits = RobotLimits.from_model(robot_model(load_robot(self.robot_file())))
            self.tunables()
        except ValueError as exc:
            raise StartupError(f'parameter {exc}') from None
        except (MapError, RobotConfigError) as exc:
            raise StartupError(str(exc)) from None
        self.cmd_pub = self.create_publisher(JointState, '/robot/cmd', 10)
        self.ping_pub = self.create_publisher(Empty, '/robot/ping', 10)
        self.program_pub = self.create_publisher(String, '/bumpers/program', LATCHED)
        self.status_pub = self.create_publisher(String, '/bumpers/status', LATCHED)
        self.result_pub = self.create_publisher(String, '/bumpers/result', LATCHED)
        self.pose_pub = self.create_publisher(PoseStamped, '/bumpers/belief_pose', 10)
        self.marker_pub = self.create_publisher(MarkerArray, '/robot_interpreter/sonar', 10)
        self.create_subscription(String, '/bumpers/schedule', self._on_schedule, LATCHED)
        self.create_subscription(String, '/bumpers/route', self._on_route, LATCHED)
        self.create_subscription(JointState, '/robot/joint_states', self._on_joints,
                                 SENSOR_QOS)
        self.create_subscription(Range, '/robot/sonar', self._on_sonar, SENSOR_QOS)
        self.create_subscription(String, '/sim/collision', self._on_collision, SENSOR_QOS)
        self.create_service(Trigger, '/bumpers/cancel', self._on_cancel)
        self.robot = TopicRobot(self)
        self.executor_: Optional[Executor] = None
        self.reported = 0               # the executor's events already on /bumpers/events
        self.goal_id: Optional[str] = None
        self.routes: Dict[str, dict] = {}
        self.finished: Deque[str] = deque(maxlen=MAX_FINISHED)
        self.heads: Deque[Tuple[float, float]] = deque(maxlen=200)
        # wall s from the simulator's publishing of each counters message to this node taking
        # it, over the running goal: the closed loop over DDS reacts this much late (x RTF in
        # sim time), which a loaded machine makes long (docs/interpreter.md)
        self.lags: Deque[float] = deque(maxlen=100_000)
        self.last_stamp: Optional[float] = None
        self.last_encoder = 0.0
        self.started_ns = time.time_ns()        # a schedule sent before this is stale
        rate = float(self.get_parameter('status_rate').value)
        # status, pose and markers (a marker array of the believed path and the hits takes
        # about 4 ms to build and send) go out at status_rate Hz of steady wall time: on the
        # sim clock (use_sim_time) at RTF 20 they went out at 80 Hz, a fifth of the node's
        # time, and delayed its answers to the counters and the sonar
        self.create_timer(1.0 / max(rate, 0.1), self._publish_status,
                          clock=RclpyClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'ready on map {self.map.name}')

    # --- pipeline input ---------------------------------------------------------------
    def _on_route(self, msg: String) -> None:
        doc = self.receive(msg, ROUTE_SCHEMA, '/bumpers/route', ('goal_id', 'segments'))
        if doc is None or not isinstance(doc.get('segments'), list):
            return
        self.routes[str(doc['goal_id'])] = doc
        while len(self.routes) > 20:
            self.routes.pop(next(iter(self.routes)))

    def _on_schedule(self, msg: String, info: dict) -> None:
        doc = self.receive(msg, SCHEDULE_SCHEMA, '/bumpers/schedule', ('goal_id',))
        sent = info.get('source_timestamp') or 0       # ns, the writer's clock
        if doc is not None and 0 < sent < self.started_ns:
            # the latched schedule of a goal from before this interpreter started (it was
            # restarted): that goal may have run already, so it is not driven again
            goal_id = str(doc.get('goal_id'))[:200]
            self.finished.append(goal_id)
            self.event('warn', 'stale_schedule', f'goal {goal_id}: schedule from before '
                       'start-up not run; send the goal again', goal_id=goal_id)
            return
        if doc is None:
            return
        goal_id = str(doc.get('goal_id'))[:200]
        if goal_id in self.finished or goal_id == self.goal_id:
            return
        if self.executor_ is not None and self.executor_.outcome is None:
            self._result(goal_id, 'refused', f'goal {self.goal_id} is running; cancel it '
                         'first (/bumpers/cancel)', remember=True)
            return
        if doc.get('feasible') is False or doc.get('error'):
            self._result(goal_id, 'plan_failed', 'the scheduler found no itinerary: '
                         f'{doc.get("reason") or doc.get("error")}', remember=True)
            return
        try:
            program = compile_schedule(doc, self.routes.get(goal_id))
        except CompileError as exc:
            self.event('error', 'program_refused', f'goal {goal_id}: {exc}', goal_id=goal_id)
            self._result(goal_id, 'plan_failed', f'the itinerary cannot be compiled: {exc}',
                         remember=True)
            return
        except (TypeError, ValueError, KeyError, AttributeError) as exc:
            self.event('error', 'program_refused', f'goal {goal_id}: {exc!r}',
                       goal_id=goal_id)
            self._result(goal_id, 'plan_failed', f'malformed itinerary: {exc!r}',
                         remember=True)
            return
        try:
            tuned = self.tunables()
        except ValueError as exc:       # a parameter set to a bad value since the start
            self.event('error', 'program_refused', f'goal {goal_id}: parameter {exc}',
                       goal_id=goal_id)
            self._result(goal_id, 'plan_failed', f'parameter {exc}', remember=True)
            return
        self.goal_id = goal_id
        self.lags.clear()
        ex = Executor(program, self.map, self.robot, self.limits,
                      log=lambda text: self.get_logger().info(text))
        for name, value in tuned.items():
            setattr(ex, name, value)
        self.executor_ = ex
        self.reported = 0               # the executor's events already on /bumpers/events
        self.program_pub.publish(String(data=encode(
            PROGRAM_SCHEMA, goal_id=goal_id, text=program.text(),
            instructions=program.count())))
        self.event('info', 'program_started', f'goal {goal_id}: {program.count()} '
                   'instructions', goal_id=goal_id)

    def tunables(self) -> Dict[str, Any]:
        """Return the executor's settings from the node's parameters (ValueError: bad one)."""
        return check_tunables({name: self.get_parameter(name).value for name in TUNABLES})

    # --- robot input --------------------------------------------------------------------
    def _on_joints(self, msg: JointState, info: dict) -> None:
        try:
            values = dict(zip(msg.name, msg.position))
            enc, steer, head = (float(values[k]) for k in ('drive_wheel', 'steering', 'head'))
        except (KeyError, TypeError, ValueError):
            self.event('warn', 'malformed_message', '/robot/joint_states: needs positions of '
                       'drive_wheel, steering and head', topic='/robot/joint_states')
            return
        if not all(math.isfinite(v) for v in (enc, steer, head)):
            return
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        # a new robot run (the simulator restarted): its clock or its encoder went back
        jumped = self.last_stamp is not None and (
            stamp < self.last_stamp - CLOCK_JUMP or enc < self.last_encoder - ENCODER_JUMP)
        previous, self.last_stamp, self.last_encoder = self.last_stamp, stamp, enc
        if jumped:
            self.heads.clear()
        self.heads.append((stamp, head))
        ex = self.executor_
        if ex is None or ex.outcome is not None:
            return
        sent = info.get('source_timestamp') or 0       # ns, the writer's clock
        if sent > 0:
            self.lags.append(max(time.time_ns() - sent, 0) * 1e-9)
        if jumped:
            # the robot restarted (a new simulator run): its counters and clock began again,
            # so the running program's belief means nothing any more; end the goal
            ex.fail(f'the robot restarted: its counters were reset (clock {previous:.1f} s '
                    f'-> {stamp:.1f} s, encoder back to {enc:.2f} m)')
            self._step()
            return
        ex.on_counters(stamp, enc, steer, head)
        self._step()

    def _on_sonar(self, msg: Range) -> None:
        ex = self.executor_
        if ex is None or ex.outcome is not None:
            return
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        head = next((h for t, h in reversed(self.heads) if t <= stamp + 1e-6),
                    self.heads[-1][1] if self.heads else 0.0)
        value = float(msg.range)
        if math.isnan(value) or value < 0:
            self.event('warn', 'malformed_message', f'/robot/sonar: range {value!r}',
                       topic='/robot/sonar')
            return
        ex.on_reading(Reading(stamp, value, head, float(msg.max_range) or self.limits.d_max))
        self._step()

    def _on_collision(self, msg: String) -> None:
        ex = self.executor_
        if ex is not None and ex.outcome is None:
            ex.on_collision(ex.now or 0.0, 'a wall (bumper switch)')
            self._step()

    def _on_cancel(self, request, response):
        ex = self.executor_
        if ex is None or ex.outcome is not None:
            response.success, response.message = False, 'no goal is running'
            return response
        ex.cancel()
        self._step()
        response.success, response.message = True, f'goal {self.goal_id} cancelled'
        return response

    # --- output ---------------------------------------------------------------------------
    def _step(self) -> None:
        ex = self.executor_
        try:
            out = ex.tick()
        except (ArithmeticError, ValueError, TypeError, KeyError, IndexError) as exc:
            ex.fail(f'interpreter error: {exc!r}')
            out = ex.outcome
            self.event('error', 'interpreter_error', repr(exc), goal_id=self.goal_id)
        for seen in ex.events[self.reported:]:
            # what the robot noticed on the way: landmarks, loops ended, door checks
            at = seen.get('position')
            where = f' at {at:.2f} m' if isinstance(at, (int, float)) else ''
            self.event('info', 'observation', f'goal {self.goal_id}: {seen.get("kind")}{where}',
                       goal_id=self.goal_id, observation=seen)
        self.reported = len(ex.events)
        if out is not None and self.goal_id not in self.finished:
            self.robot.command(drive=0.0)
            self._result(self.goal_id, out.outcome, out.reason, remember=True, result=out)
            self._publish_status()

    def _result(self, goal_id: str, outcome: str, reason: str, remember: bool = False,
                result=None) -> None:
        """Publish bumpers/result/1 (latched) and the matching event."""
        out = result
        fields: Dict[str, Any] = {'goal_id': goal_id, 'outcome': outcome, 'reason': reason,
                                  'belief': None, 'time': 0.0, 'distance': 0.0,
                                  'instructions': 0, 'stamp': self.last_stamp}
        if self.lags and goal_id == self.goal_id:
            v = sorted(self.lags)
            fields['counters_lag'] = {'median': round(v[len(v) // 2], 4),
                                      'p95': round(v[int(0.95 * (len(v) - 1))], 4),
                                      'max': round(v[-1], 4), 'count': len(v)}
        if out is not None:
            fields.update(belief={'x': out.belief[0], 'y': out.belief[1],
                                  'yaw': out.belief[2]},
                          time=out.time, distance=out.distance, instructions=out.instructions)
        self.result_pub.publish(String(data=encode(RESULT_SCHEMA, **fields)))
        if remember:
            self.finished.append(goal_id)
        level = 'info' if outcome == 'arrived' else 'warn'
        self.event(level, f'goal_{outcome}', f'goal {goal_id}: {outcome}: {reason}',
                   goal_id=goal_id)

    def _publish_status(self) -> None:
        ex = self.executor_
        if ex is None:
            return
        st = ex.status()
        if st['phase'] == 'done' and getattr(self, '_done_sent', None) == self.goal_id:
            return
        if st['phase'] == 'done':
            self._done_sent = self.goal_id
        self.status_pub.publish(String(data=encode(STATUS_SCHEMA, goal_id=self.goal_id,
                                                   stamp=self.last_stamp, **st)))
        pose = PoseStamped()
        pose.header.frame_id = FRAME
        pose.header.stamp = self.get_clock().now().to_msg()
        pose.pose.position.x, pose.pose.position.y = ex.belief.x, ex.belief.y
        set_yaw(pose.pose.orientation, ex.belief.yaw)
        self.pose_pub.publish(pose)
        self.marker_pub.publish(self._markers(ex))

    def _markers(self, ex: Executor) -> MarkerArray:
        stamp = self.get_clock().now().to_msg()
        path = Marker(ns='believed_path', id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
        hits = Marker(ns='sonar_hits', id=1, type=Marker.POINTS, action=Marker.ADD)
        for m, rgb in ((path, (0.1, 0.3, 0.9)), (hits, (0.9, 0.2, 0.1))):
            m.header.frame_id, m.header.stamp = FRAME, stamp
            m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
            m.scale.x = m.scale.y = 0.05
            m.pose.orientation.w = 1.0
        path.points = [Point(x=float(x), y=float(y), z=0.05) for x, y, _ in ex.trace[-2000:]]
        hits.points = [Point(x=float(x), y=float(y), z=0.45) for x, y in ex.hits[-500:]]
        return MarkerArray(markers=[path, hits])


def main(args=None):
    return run(RobotInterpreter, args)


if __name__ == '__main__':
    raise SystemExit(main())
