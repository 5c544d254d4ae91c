"""The ``simulator`` node: the PyBullet tricycle behind docs/design.md's robot topics.

In: ``/robot/cmd`` (JointState), ``/robot/ping`` (Empty: one ping), ``/initialpose``.
Out: ``/robot/joint_states`` (the robot's counters), ``/robot/sonar`` (one Range per ping),
``/sim/ground_truth`` (Odometry), ``/sim/true_pose`` (PoseStamped in ``map``, for RViz without
TF), ``/sim/true_joint_states``, ``/sim/collision``, ``/clock``.
Service: ``/sim/reset`` (Trigger). The simulation steps on a wall timer, ``real_time_factor``
sim seconds per wall second.
"""

import math
import sys
import time
from typing import Tuple

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock as RclpyClock, ClockType
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Range
from std_msgs.msg import Empty, String
from std_srvs.srv import Trigger
import yaml

from bumpers_ros import paths
from bumpers_ros.nodes.common import (BumpersNode, event_payload, EVENTS_QOS, run, SENSOR_QOS,
                                      SERVICE_QOS, set_yaw, StartupError, yaw_of)
from bumpers_ros.sim.simulation import Collision, parse_amounts, Simulation, SonarReading
from bumpers_ros.world.map import load_map, MapError, Pose2D
from bumpers_ros.world.robot import load_robot, RobotConfigError

JOINTS = ('drive_wheel', 'steering', 'head')
PARAMS_FILE = 'simulator.yaml'
CLOCK_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.RELIABLE)
MAX_STEPS_PER_TICK = 500           # steps one wall tick may run (the node keeps serving)
# Parameters `ros2 param set` may change while the node runs (checked by _on_set_parameters);
# every other one is read at start and declared read-only (issue 7, item 8).
RUNTIME = {'real_time_factor': (0.0, False), 'state_rate': (0.0, False),
           'sonar_rate': (0.0, True)}    # name: (low, low allowed)


def node_defaults() -> dict:
    """Read the node's parameter defaults from ``config/simulator.yaml`` (their one place)."""
    doc = yaml.safe_load(paths.config_path(PARAMS_FILE).read_text())
    return dict(doc['simulator']['ros__parameters'])


def stamp(t: float) -> Time:
    """Convert sim seconds to a builtin_interfaces/Time."""
    sec = int(math.floor(t))
    return Time(sec=sec, nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))


def tick_period(wall_period: float, max_tick: float, rtf: float) -> float:
    """Wall seconds between ticks: ``wall_period``, shorter when a tick would pass max_tick."""
    return min(wall_period, max_tick / rtf)


def tick_steps(budget: float, elapsed: float, rtf: float, dt: float,
               max_tick: float) -> Tuple[int, float]:
    """Return the steps one tick runs after ``elapsed`` wall s and the sim s carried on.

    A tick runs at most ``max_tick`` of sim time (the robot's control period: commands apply
    and counters go out once a tick), so a late tick on a loaded machine slows the sim down
    instead of running a long stretch blind; one more tick's worth is carried so the timer's
    jitter does not slow it. At most MAX_STEPS_PER_TICK steps: the node keeps serving.
    """
    budget = min(budget + max(elapsed, 0.0) * rtf, 2.0 * max_tick)
    n = min(int(budget / dt + 1e-9), int(max_tick / dt + 1e-9), MAX_STEPS_PER_TICK)
    return n, budget - n * dt


def sonar_range(r: SonarReading) -> float:
    """Return a reading's Range.range by REP 117: +inf for no return (max_range is an echo).

    A wall echo clamped to max_range (D_max) is a reading of max_range; only a ping that
    heard nothing reads +inf, so the two can never be confused.
    """
    return math.inf if r.kind == 'none' else float(r.range)


def parse_command(msg: JointState, fast: float) -> dict:
    """Check a ``/robot/cmd`` message; the keyword arguments of ``Simulation.command``.

    Raises ValueError saying what is wrong (unknown joint, unequal arrays, NaN, missing value).
    """
    names = list(msg.name)
    if not names:
        raise ValueError('no joint names')
    unknown = [n for n in names if n not in JOINTS]
    if unknown:
        raise ValueError(f'unknown joint(s) {", ".join(map(repr, unknown))}; '
                         f'known: {", ".join(JOINTS)}')
    if len(set(names)) != len(names):
        raise ValueError('a joint is named twice')
    pos, vel = list(msg.position), list(msg.velocity)
    for label, values in (('position', pos), ('velocity', vel)):
        if values and len(values) != len(names):
            raise ValueError(f'{label}[] has {len(values)} values for {len(names)} names')
        bad = [v for v in values if not math.isfinite(v)]
        if bad:
            raise ValueError(f'{label}[] holds a non-finite value ({bad[0]})')
    cmd = {}
    for i, name in enumerate(names):
        if name == 'drive_wheel':
            if not vel:
                raise ValueError('drive_wheel needs velocity[] (m/s, 0 = motor off)')
            if abs(vel[i]) > fast * 1.0001:
                raise ValueError(f'drive_wheel velocity {vel[i]:g} m/s is beyond FAST ({fast:g})')
            cmd['drive'] = vel[i]
        elif name == 'steering':
            if not pos:
                raise ValueError('steering needs position[] (rad)')
            cmd['steering'] = pos[i]
        else:
            if not pos:
                raise ValueError('head needs position[] (rad)')
            cmd['head'] = pos[i]
            cmd['head_speed'] = abs(vel[i]) if vel else 0.0
    return cmd


class SimulatorNode(BumpersNode):
    """Steps a :class:`Simulation` and speaks the robot's topics."""

    def __init__(self):
        super().__init__('simulator')
        defaults = node_defaults()
        for name, value in defaults.items():
            # numbers may be written 50 or 50.0 on the command line: checked below instead
            numeric = isinstance(value, float)
            self.declare_parameter(name, value, ParameterDescriptor(
                dynamic_typing=numeric, read_only=name not in RUNTIME,
                description='' if name in RUNTIME else 'read at start: restart to change it'))
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        for name in ('real_time_factor', 'wall_period', 'state_rate', 'step', 'max_tick',
                     'clock_rate'):
            value = get(name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0):
                raise StartupError(f'parameter {name}: {value!r} must be a number > 0')
        rate = get('sonar_rate')
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (
                math.isfinite(rate) and rate >= 0):
            raise StartupError(f'parameter sonar_rate: {rate!r} must be a number >= 0')
        self.rtf = float(get('real_time_factor'))
        self.wall_period = float(get('wall_period'))
        self.max_tick = float(get('max_tick'))
        self.clock_period = 1.0 / float(get('clock_rate'))
        self._next_clock = 0.0
        if self.max_tick < float(get('step')):
            raise StartupError(f'parameter max_tick: {self.max_tick!r} must be at least the '
                               f'step ({get("step")!r} s)')
        try:
            nominal = load_map(self.map_file())
            robot = load_robot(self.robot_file())
            amounts = parse_amounts(get('uncertain_amounts'))
            self.sim = Simulation(nominal, robot, seed=int(get('seed')), step=float(get('step')),
                                  amounts=amounts, start=str(get('start')) or None,
                                  gui=bool(get('gui')), sonar_rate=float(get('sonar_rate')))
        except (MapError, RobotConfigError, ValueError, OSError, RuntimeError) as exc:
            raise StartupError(str(exc)) from None
        self.state_period = 1.0 / max(float(get('state_rate')), 1e-3)
        self._next_state = 0.0
        self.fast = self.sim.model.speeds[-1]

        self.pub_joints = self.create_publisher(JointState, '/robot/joint_states', SENSOR_QOS)
        self.pub_sonar = self.create_publisher(Range, '/robot/sonar', SENSOR_QOS)
        self.pub_truth = self.create_publisher(Odometry, '/sim/ground_truth', SENSOR_QOS)
        self.pub_true_pose = self.create_publisher(PoseStamped, '/sim/true_pose', SENSOR_QOS)
        self.pub_true_joints = self.create_publisher(JointState, '/sim/true_joint_states',
                                                     SENSOR_QOS)
        self.pub_collision = self.create_publisher(String, '/sim/collision', EVENTS_QOS)
        self.pub_clock = self.create_publisher(Clock, '/clock', CLOCK_QOS)
        self.create_subscription(JointState, '/robot/cmd', self.on_cmd, SENSOR_QOS)
        self.create_subscription(Empty, '/robot/ping', self.on_ping, SENSOR_QOS)
        self.create_subscription(PoseWithCovarianceStamped, '/initialpose', self.on_initialpose,
                                 SENSOR_QOS)
        self.create_service(Trigger, '/sim/reset', self.on_reset, qos_profile=SERVICE_QOS)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        amounts_text = ', '.join(f'{k}={v:+.3f} m' for k, v in self.sim.amounts.items()) or 'none'
        s = self.sim.start
        self.event('info', 'world_built',
                   f'map {self.sim.world.name} ({self.map_file()}), seed {self.sim.seed}, '
                   f'uncertain amounts: {amounts_text}; '
                   f'start ({s.x:.3f}, {s.y:.3f}, {s.yaw:.3f}); '
                   f'D_max {self.sim.model.d_max:.3f} m; real-time factor {self.rtf:g}',
                   amounts=self.sim.amounts, seed=self.sim.seed, start=list(s))
        self._budget = 0.0
        self._last = time.monotonic()
        self._publish_state()
        self.timer = None
        self._start_timer()

    def _start_timer(self) -> None:
        """Tick every min(wall_period, max_tick / real_time_factor) s of the steady clock.

        A tick is the robot's control period (commands apply, counters go out once a tick), so
        at a high real-time factor the period shrinks to keep a tick within max_tick of sim.
        """
        if self.timer is not None:
            self.destroy_timer(self.timer)
        # the sim is the clock: it ticks on the steady wall clock even if use_sim_time is set
        self.timer = self.create_timer(tick_period(self.wall_period, self.max_tick, self.rtf),
                                       self.on_tick,
                                       clock=RclpyClock(clock_type=ClockType.STEADY_TIME))

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Apply real_time_factor, state_rate and sonar_rate at run time, or say why not."""
        for p in params:
            if p.name not in RUNTIME:
                continue
            low, low_ok = RUNTIME[p.name]
            v = p.value
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v < low or (v == low and not low_ok):
                rel = '>=' if low_ok else '>'
                return SetParametersResult(
                    successful=False, reason=f'{p.name}: {v!r} must be a finite number {rel} '
                                             f'{low:g}')
        for p in params:
            if p.name == 'real_time_factor':
                self.rtf = float(p.value)
                self._start_timer()
            elif p.name == 'state_rate':
                self.state_period = 1.0 / float(p.value)
            elif p.name == 'sonar_rate':
                self.sim.set_sonar_rate(float(p.value))
        return SetParametersResult(successful=True)

    # --- inputs -------------------------------------------------------------------------
    def on_cmd(self, msg: JointState) -> None:
        try:
            self.sim.command(**parse_command(msg, self.fast))
        except ValueError as exc:
            self.event('error', 'malformed_command', f'/robot/cmd: {exc}; ignored',
                       topic='/robot/cmd', names=list(msg.name)[:10])

    def on_ping(self, _msg: Empty) -> None:
        self.sim.ping()

    def on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        values = (p.x, p.y, q.x, q.y, q.z, q.w)
        frame = msg.header.frame_id
        if frame not in ('', 'map') or not all(math.isfinite(v) for v in values):
            self.event('error', 'malformed_message',
                       f'/initialpose: needs frame map and finite values (frame {frame!r}); '
                       'ignored', topic='/initialpose')
            return
        yaw = yaw_of(q)
        if not math.isfinite(yaw):
            self.event('error', 'malformed_message',
                       '/initialpose: the orientation is a zero quaternion; ignored',
                       topic='/initialpose')
            return
        pose = Pose2D(p.x, p.y, yaw)
        refused = self.sim.place_error(pose)
        if refused is None:
            self.event('info', 'placed', f'robot placed at ({pose.x:.3f}, {pose.y:.3f}, '
                       f'{pose.yaw:.3f})', pose=list(pose))
        else:
            self.event('warn', 'place_refused', f'/initialpose: {refused}; ignored',
                       pose=list(pose))
        self._publish_state()

    def on_reset(self, _req, resp):
        self.sim.reset()
        self._publish_state()
        resp.success = True
        s = self.sim.start
        resp.message = f'robot at start ({s.x:.3f}, {s.y:.3f}, {s.yaw:.3f}), counters zeroed'
        self.event('info', 'reset', resp.message)
        return resp

    # --- stepping -----------------------------------------------------------------------
    def on_tick(self) -> None:
        now = time.monotonic()
        n, self._budget = tick_steps(self._budget, now - self._last, self.rtf, self.sim.dt,
                                     self.max_tick)
        self._last = now
        for _ in range(n):
            for ev in self.sim.step():
                if isinstance(ev, SonarReading):
                    self._publish_sonar(ev)
                elif isinstance(ev, Collision):
                    self._publish_collision(ev)
        # states go out at state_rate of sim time, but at most once a tick: readers act in
        # wall time, and the counters are cumulative, so the newest state is the one that counts
        if self.sim.time >= self._next_state - 1e-9:
            self._publish_state()
        # /clock at most clock_rate Hz of wall time: every use_sim_time node takes each one
        # (about 0.5 ms of rclpy's executor), and at a tick rate of 250 Hz that kept each
        # idle planner node 12 % busy and the interpreter from its counters and sonar
        if now >= self._next_clock:
            self._next_clock += self.clock_period
            if self._next_clock < now:
                self._next_clock = now + self.clock_period
            self.pub_clock.publish(Clock(clock=stamp(self.sim.time)))

    # --- outputs ------------------------------------------------------------------------
    def _publish_state(self) -> None:
        sim = self.sim
        self._next_state = sim.time + self.state_period
        c, t = sim.counters(), sim.truth()
        st = stamp(sim.time)
        js = JointState()
        js.header.stamp = st
        js.header.frame_id = 'base_link'
        js.name = list(JOINTS)
        js.position = [c.encoder, c.steering, c.head]
        js.velocity = [c.drive_command, 0.0, sim.head.speed if sim.head.moving else 0.0]
        self.pub_joints.publish(js)
        tj = JointState()
        tj.header = js.header
        tj.name = list(JOINTS)
        tj.position = [t.travel, t.steering, t.head]
        tj.velocity = [t.speed, 0.0, 0.0]
        self.pub_true_joints.publish(tj)
        od = Odometry()
        od.header.stamp = st
        od.header.frame_id = 'map'
        od.child_frame_id = 'base_link'
        od.pose.pose.position.x, od.pose.pose.position.y = t.pose.x, t.pose.y
        set_yaw(od.pose.pose.orientation, t.pose.yaw)
        od.twist.twist.linear.x = t.speed * math.cos(t.steering)
        od.twist.twist.angular.z = t.yaw_rate
        self.pub_truth.publish(od)
        self.pub_true_pose.publish(PoseStamped(header=od.header, pose=od.pose.pose))

    def _publish_sonar(self, r: SonarReading) -> None:
        msg = Range()
        msg.header.stamp = stamp(r.stamp)
        msg.header.frame_id = 'sonar_link'
        msg.radiation_type = Range.ULTRASOUND
        msg.field_of_view = float(r.field_of_view)
        msg.min_range = float(self.sim.model.sonar_min_range)
        msg.max_range = float(r.max_range)
        msg.range = sonar_range(r)
        self.pub_sonar.publish(msg)

    def _publish_collision(self, c: Collision) -> None:
        text = (f'bumped wall {c.wall} at ({c.point[0]:.3f}, {c.point[1]:.3f}); robot stopped, '
                'drive off')
        self.pub_collision.publish(String(data=event_payload(
            self.get_name(), 'warn', 'collision', text, wall=c.wall, point=list(c.point),
            pose=list(c.pose), sim_time=c.stamp)))
        self.event('warn', 'collision', text, wall=c.wall, sim_time=c.stamp)

    def destroy_node(self):
        sim = getattr(self, 'sim', None)
        if sim is not None:
            sim.close()
        return super().destroy_node()


def main(args=None):
    sys.exit(run(SimulatorNode, args))


if __name__ == '__main__':
    main()
