"""The stepped simulation: commands in; counters, sonar readings and the truth out.

It combines the tricycle kinematics, the error models of section 2.2.1 and the PyBullet world
at a fixed sim-time step. Every random draw comes from one ``numpy`` generator seeded by
``seed`` (the uncertain amounts first, then this run's biases, then the run), so a seed and
a command sequence reproduce a run exactly.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from bumpers_ros.sim.errors import Drift, Drive, Head, Slip, sonar_reading, SteeringStepper
from bumpers_ros.sim.model import robot_model, RobotModel
from bumpers_ros.sim.placement import FreeSpace
from bumpers_ros.sim.tricycle import advance, TricyclePose, wrap
from bumpers_ros.sim.world import FloorSurfaces, PyBulletWorld
from bumpers_ros.world.map import Map, MapError, Pose2D
from bumpers_ros.world.robot import RobotConfig

MAX_QUEUED_PINGS = 10


@dataclass(frozen=True)
class SonarReading:
    """One ping: ``range`` as the robot reads it; ``kind`` is wall, floor or none (no echo)."""

    stamp: float                # sim time of emission
    range: float
    kind: str
    max_range: float
    field_of_view: float
    head_counter: float         # head counter angle at emission (rad)
    true_distance: Optional[float] = None   # nearest wall return before the error (m)
    wall: Optional[str] = None  # edge id of the return


@dataclass(frozen=True)
class Collision:
    """The robot body touched a wall: the robot stopped and its drive switched off."""

    stamp: float
    wall: str
    point: Tuple[float, float]
    pose: Pose2D


@dataclass(frozen=True)
class Truth:
    """The robot's real state (for tests, plots and demos, never for a planner)."""

    stamp: float
    pose: Pose2D
    speed: float                # front wheel, m/s
    yaw_rate: float
    steering: float             # true wheel angle (rad)
    head: float                 # true head angle to the body (rad)
    surface: str
    travel: float               # true front-wheel travel since the start (m, signed)


@dataclass(frozen=True)
class Counters:
    """What the robot's own counters say (``/robot/joint_states``)."""

    stamp: float
    encoder: float              # shaft-encoder distance (m)
    steering: float             # steering counter angle (rad)
    head: float                 # head counter angle (rad)
    drive_command: float        # commanded drive speed, 0 when the motor is off


def parse_amounts(text: str, source: str = 'uncertain_amounts') -> Dict[str, float]:
    """Parse ``"corridors=0.7,annex=-0.3"`` into a dict (blank gives an empty dict)."""
    amounts: Dict[str, float] = {}
    for part in filter(None, (p.strip() for p in str(text or '').split(','))):
        name, sep, value = part.partition('=')
        try:
            number = float(value) if sep else math.nan
        except ValueError:
            number = math.nan
        if not name.strip() or not math.isfinite(number):
            raise MapError(source, part, 'must be NAME=METRES, e.g. corridors=0.7')
        amounts[name.strip()] = number
    return amounts


def true_amounts(nominal: Map, given: Mapping[str, float],
                 rng: np.random.Generator) -> Dict[str, float]:
    """Each uncertain group's true amount: given, or drawn uniformly inside its range."""
    known = {g.name for g in nominal.uncertain}
    for name in given:
        if name not in known:
            raise MapError(nominal.source, f'uncertain_amounts {name}',
                           'no such uncertain group (known: '
                           f'{", ".join(sorted(known)) or "none"})')
    amounts = {}
    for g in nominal.uncertain:
        lo, hi = g.range
        drawn = float(rng.uniform(lo, hi))      # always drawn: a given amount keeps the stream
        amounts[g.name] = float(given[g.name]) if g.name in given else drawn
    return amounts


class Simulation:
    """A Hero-1-class tricycle in one true world, stepped at a fixed sim-time step."""

    def __init__(self, nominal: Map, robot: Union[RobotConfig, RobotModel], seed: int = 0,
                 step: float = 0.02, amounts: Optional[Mapping[str, float]] = None,
                 start: Optional[Union[str, Pose2D]] = None, gui: bool = False,
                 sonar_rate: float = 0.0):
        if not (math.isfinite(step) and 0 < step <= 0.1):
            raise ValueError(f'step: {step!r} must lie in (0, 0.1] s')
        self.model = robot if isinstance(robot, RobotModel) else robot_model(robot)
        self.rng = np.random.default_rng(int(seed))
        self.seed = int(seed)
        self.dt = float(step)
        self.nominal = nominal
        self.amounts = true_amounts(nominal, amounts or {}, self.rng)
        self.world = nominal.with_amounts(self.amounts) if self.amounts else nominal
        for f in list(self.world.floors) + [None]:
            surface = f.surface if f else self.world.default_surface
            if surface not in self.model.surfaces:
                raise MapError(self.world.source, 'floors', f'surface {surface!r} is not in the '
                               f'robot file (known: {", ".join(sorted(self.model.surfaces))})')
        if isinstance(start, str) and start.strip():
            start = self.world.resolve_place(start)
        self.start: Pose2D = start if isinstance(start, Pose2D) else self.world.robot_start
        self.slip = Slip.draw(self.model, self.rng)
        self.drift = Drift.draw(self.model, self.rng)
        self.drive = Drive(self.model)
        self.steering = SteeringStepper(self.model)
        self.head = Head(self.model)
        self.sonar_rate = float(sonar_rate)
        self.free = FreeSpace(self.world, self.model.radius)
        self.physics = PyBulletWorld(self.world, self.model, gui=gui)
        self.floor = FloorSurfaces(self.world)
        self._tick = 0
        self._knocked = 0.0         # heading (rad) the steering's knocks added on this course
        self.encoder = 0.0
        self.travel = 0.0
        self.pose = TricyclePose(*self.start)
        self.yaw_rate = 0.0
        self._queued = 0
        self._busy_until = -1.0
        self._next_periodic = 0.0
        self._pending: List[Tuple[float, SonarReading]] = []
        self._steps = 0
        self._surface = self.floor.at(self.pose.x, self.pose.y)
        self.stats = {'pings': 0, 'collisions': 0}
        refused = self.place_error(self.start)
        if refused is not None:
            self.close()
            raise MapError(self.world.source, 'start', refused)

    @property
    def time(self) -> float:
        """Sim time in seconds: a whole number of steps since the start."""
        return self._tick * self.dt

    # --- commands -------------------------------------------------------------------------
    def command(self, drive: Optional[float] = None, steering: Optional[float] = None,
                head: Optional[float] = None, head_speed: float = 0.0) -> None:
        """Drive speed (m/s, 0 = motor off), steering and head target angles (rad)."""
        if drive is not None:
            limit = self.model.speeds[-1] * 1.0001
            if not math.isfinite(drive) or abs(drive) > limit:
                raise ValueError(f'drive speed {drive!r} m/s is beyond FAST ({limit:.4f})')
            self.drive.command(float(drive), self.rng)
        if steering is not None:
            if not math.isfinite(steering):
                raise ValueError(f'steering angle {steering!r} is not finite')
            self.steering.command(float(steering))
            self._new_course()
        if head is not None:
            if not (math.isfinite(head) and math.isfinite(head_speed)):
                raise ValueError('head angle and speed must be finite')
            self.head.command(float(head), float(head_speed), self.rng)

    def set_sonar_rate(self, rate: float) -> None:
        """Change the periodic ping rate (pings per sim second, 0 = off) from now on."""
        if not (math.isfinite(rate) and rate >= 0):
            raise ValueError(f'sonar_rate: {rate!r} must be a finite number >= 0')
        self.sonar_rate = float(rate)
        self._next_periodic = self.time

    def ping(self) -> None:
        """Request one ping, the ``(measure-distance)``; pings queue while one is in flight."""
        self._queued = min(self._queued + 1, MAX_QUEUED_PINGS)

    def place(self, pose: Pose2D) -> bool:
        """Place the robot (stopped); False, and nothing moves, if it cannot stand there."""
        return self.place_error(pose) is None

    def place_error(self, pose: Pose2D) -> Optional[str]:
        """Place the robot (stopped) and return None, or say why not and leave it where it is.

        The pose must lie in the true world's free space (:class:`FreeSpace`: inside the map
        bounds and the building, outside closed obstacles, a body radius off every wall) and
        the PyBullet body must touch nothing there.
        """
        refused = self.free.error(pose)
        if refused is not None:
            return refused
        old = self.pose
        self.physics.place_robot(pose[0], pose[1], pose[2])
        if self.physics.contacts():
            self.physics.place_robot(old.x, old.y, old.theta)
            return f'({pose[0]:.3f}, {pose[1]:.3f}) puts the robot body in a wall'
        self.pose = TricyclePose(float(pose[0]), float(pose[1]), wrap(float(pose[2])))
        self.drive.stop()
        self.yaw_rate = 0.0
        self._surface = self.floor.at(self.pose.x, self.pose.y)
        self._new_course()
        return None

    def _new_course(self) -> None:
        """Steering commanded or robot placed: Figure 2.16's drift is measured from here."""
        self.drift.new_course()
        self._knocked = 0.0

    def reset(self) -> None:
        """Back to the start pose, stopped, counters zeroed, pings dropped (``/sim/reset``)."""
        self.place(self.start)
        self.steering.zero()
        self.head.zero()
        self.encoder = self.travel = 0.0
        self._queued, self._busy_until, self._pending = 0, -1.0, []

    # --- stepping -------------------------------------------------------------------------
    def step(self) -> list:
        """Advance one step; returns the SonarReadings and Collisions that happened in it."""
        m, dt, rng = self.model, self.dt, self.rng
        events: list = []
        if self.sonar_rate > 0 and self.time >= self._next_periodic - 1e-9:
            self._next_periodic += 1.0 / self.sonar_rate
            if self._next_periodic < self.time:
                self._next_periodic = self.time + 1.0 / self.sonar_rate
            self.ping()
        if self._queued and self.time >= self._busy_until - 1e-9:
            self._queued -= 1
            self._busy_until = self.time + max(m.ping_time, 1e-9)
            self._pending.append((self.time + m.ping_time, self._measure()))

        self.head.update(dt)
        powered = self.drive.powered
        ds = self.drive.update(dt, m.surface(self._surface).coast_deceleration)
        if powered:
            self.encoder += self.slip.encoder_increment(ds, rng)
        self.steering.update(dt, ds, rng)
        alpha = self.steering.true_angle
        if self.steering.kick:
            # the heading and the body's side-slip a knock adds to the drift (Figure 2.16 bound)
            held, L = self.steering.held_angle, m.wheelbase
            self._knocked += ds * (math.sin(alpha) - math.sin(held)) / L
            knocked = self._knocked + (math.atan(0.5 * math.tan(alpha))
                                       - math.atan(0.5 * math.tan(held)))
        else:
            knocked = self._knocked
        dpsi = self.drift.update(ds, self.drive.speed_class, rng, knocked)
        if ds or dpsi:
            old = self.pose
            new = advance(old, ds, alpha, m.wheelbase)
            new.theta = wrap(new.theta + dpsi)
            self.physics.place_robot(new.x, new.y, new.theta)
            touching = self.physics.contacts()
            if touching:
                self.physics.place_robot(old.x, old.y, old.theta)
                self.drive.stop()
                self.yaw_rate = 0.0
                self.stats['collisions'] += 1
                c = touching[0]
                events.append(Collision(self.time + dt, c.edge.id, c.point,
                                        Pose2D(old.x, old.y, old.theta)))
            else:
                self.yaw_rate = wrap(new.theta - old.theta) / dt
                self.pose = new
                self.travel += ds
                self._steps += 1
                if self._steps % 5 == 0 or not self.drive.speed:
                    self._surface = self.floor.at(new.x, new.y)
        else:
            self.yaw_rate = 0.0
        self._tick += 1
        if self._pending:
            due = [r for t, r in self._pending if t <= self.time + 1e-9]
            if due:
                self._pending = [(t, r) for t, r in self._pending if t > self.time + 1e-9]
                events.extend(due)
        return events

    def run(self, seconds: float) -> list:
        """Step for ``seconds`` of sim time; all the events that happened."""
        events: list = []
        for _ in range(int(round(seconds / self.dt))):
            events.extend(self.step())
        return events

    def _measure(self) -> SonarReading:
        """Emit one ping now: nearest wall in the cone, else a floor echo or nothing."""
        m, rng = self.model, self.rng
        self.stats['pings'] += 1
        direction = self.pose.theta + self.head.true_angle
        echo = self.physics.cast_fan(self.pose.x, self.pose.y, direction)
        fov = 2 * m.sonar_half_angle
        if echo is not None:
            return SonarReading(self.time, sonar_reading(echo.distance, m, rng), 'wall', m.d_max,
                                fov, self.head.counter, echo.distance, echo.edge.id)
        reach = m.sonar_offset + m.d_max * math.cos(m.sonar_half_angle)
        fx = self.pose.x + reach * math.cos(direction)
        fy = self.pose.y + reach * math.sin(direction)
        surface = m.surfaces.get(self.floor.at(fx, fy))
        if surface and rng.random() < surface.floor_echo_probability:
            sd = max(m.accuracy_absolute, m.accuracy_relative * m.d_max)
            reading = max(m.d_max - abs(sd * rng.standard_normal()), m.sonar_min_range)
            return SonarReading(self.time, reading, 'floor', m.d_max, fov, self.head.counter,
                                m.d_max)
        return SonarReading(self.time, m.d_max, 'none', m.d_max, fov, self.head.counter)

    # --- what the robot and the world say -------------------------------------------------
    def counters(self) -> Counters:
        """Return the robot's own counters."""
        return Counters(self.time, self.encoder, self.steering.counter_angle, self.head.counter,
                        self.drive.target if self.drive.powered else 0.0)

    def truth(self) -> Truth:
        """Return the real state."""
        p = self.pose
        return Truth(self.time, Pose2D(p.x, p.y, p.theta), self.drive.speed, self.yaw_rate,
                     self.steering.true_angle, self.head.true_angle, self._surface, self.travel)

    def close(self) -> None:
        """Release the PyBullet client."""
        self.physics.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
