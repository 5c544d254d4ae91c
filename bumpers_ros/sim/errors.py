"""The robot's sources of error (seed section 2.2.1, docs/simulator.md), one model each.

Every model is plain Python over a :class:`RobotModel` and draws only from the generator it
is handed, so one seeded ``numpy.random.Generator`` reproduces a whole run.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from bumpers_ros.sim.model import RobotModel


KNOCK_MARGIN = 1e-3     # fraction of the drift bound kept free (the step's midpoint heading)


def coast_distance(speed: float, deceleration: float) -> float:
    """Distance the robot rolls after drive-off from ``speed`` (2.2.1): v^2 / (2 a)."""
    return speed * speed / (2.0 * deceleration)


def lateral_drift_bound(model: RobotModel, speed: float) -> float:
    """Maximum lateral drift per distance at ``speed`` (Figure 2.16), interpolated between classes.

    Below SLOW the SLOW bound holds, above FAST the FAST bound.
    """
    v, xs, ys = abs(speed), model.speeds, model.drift_bounds
    if v <= xs[0]:
        return ys[0]
    for i in range(1, len(xs)):
        if v <= xs[i]:
            return ys[i - 1] + (ys[i] - ys[i - 1]) * (v - xs[i - 1]) / (xs[i] - xs[i - 1])
    return ys[-1]


def _ramp(v0: float, goal: float, rate: float, dt: float):
    """Move a speed toward ``goal`` at ``rate`` for ``dt``: (new speed, distance covered)."""
    gap = goal - v0
    reach = abs(gap) / rate if rate > 0 else math.inf
    if reach >= dt:
        v1 = v0 + math.copysign(rate * dt, gap)
        return v1, 0.5 * (v0 + v1) * dt
    return goal, 0.5 * (v0 + goal) * reach + goal * (dt - reach)


@dataclass
class Drive:
    """Drive motor with finite acceleration; without brakes it coasts after drive-off (2.2.1).

    ``powered`` is what the shaft encoder needs to count; each coast draws its own spread of
    the surface's deceleration.
    """

    model: RobotModel
    speed: float = 0.0            # true wheel speed (m/s, signed)
    target: float = 0.0           # commanded speed
    powered: bool = False
    coast_factor: float = 1.0
    speed_class: float = 0.0      # |speed| last commanded with the drive on (drift bound)

    def command(self, speed: float, rng: np.random.Generator) -> None:
        """Set the drive speed; 0 switches the motor off and the robot starts to coast."""
        if speed == 0.0:
            if self.powered:
                spread = self.model.coast_spread
                draw = spread * rng.standard_normal() if spread else 0.0
                self.coast_factor = max(0.2, 1.0 + draw)
            self.powered, self.target = False, 0.0
        else:
            self.powered, self.target = True, float(speed)
            self.speed_class = abs(float(speed))

    def stop(self) -> None:
        """Stop at once with the motor off (a bump, a reset)."""
        self.speed, self.target, self.powered = 0.0, 0.0, False

    def update(self, dt: float, deceleration: float) -> float:
        """Advance ``dt`` on a floor of the given coasting deceleration; returns wheel travel."""
        if self.powered:
            self.speed, ds = _ramp(self.speed, self.target, self.model.acceleration, dt)
        elif self.speed != 0.0:
            self.speed, ds = _ramp(self.speed, 0.0, deceleration * self.coast_factor, dt)
        else:
            ds = 0.0
        return ds


@dataclass
class Slip:
    """Traction: the encoder reads true wheel travel times (1 + a per-run bias), plus noise."""

    bias: float
    noise_sd: float

    @classmethod
    def draw(cls, model: RobotModel, rng: np.random.Generator) -> 'Slip':
        """Draw this run's slip bias."""
        return cls(model.slip_bias_sd * rng.standard_normal(), model.slip_noise_sd)

    def encoder_increment(self, ds: float, rng: np.random.Generator) -> float:
        """Return what the shaft encoder counts for ``ds`` metres of powered travel."""
        if ds == 0.0:
            return 0.0
        noise = 0.0
        if self.noise_sd:
            noise = self.noise_sd * math.sqrt(abs(ds)) * rng.standard_normal()
        return ds * (1.0 + self.bias) + noise


@dataclass
class SteeringStepper:
    """Open-loop steering stepper whose counter and true wheel angle part ways (2.2.1).

    Positions are in steps from the left stop (where a limit switch zeroes the counter);
    straight ahead is ``max_steps``. A pulse is lost with ``lost_step_probability``. While the
    robot rolls, its own torques turn the wheel without a pulse in two ways: lasting steps
    (``spurious_*``, growing with the wheel angle, mostly back toward straight) and knocks
    (``kick_*``, at any angle): one step aside for ``kick_length`` metres, then the holding
    torque pulls the wheel back. The counter sees neither. Commanding the left stop homes the
    wheel: it is pulsed left until the limit switch closes and zeroes the counter.
    """

    model: RobotModel
    counter: int = 0
    true: int = 0
    target: int = 0
    homing: bool = False
    pending: float = 0.0          # fraction of a pulse carried to the next update
    pulses: int = 0
    lost: int = 0
    spurious: int = 0
    blocked: int = 0              # steps that met a hard stop
    kicks: int = 0                # knocks so far
    kick: int = 0                 # steps the wheel is knocked aside now (-1, 0, +1)
    kick_left: float = 0.0        # metres of roll until the knock is pulled back
    homings: int = 0              # times the limit switch zeroed the counter
    _centre: int = field(init=False)

    def __post_init__(self):
        self._centre = self.model.steer_max_steps
        self.zero()

    def angle_of(self, steps: int) -> float:
        """Wheel angle (rad, left positive) of a position in steps from the left stop."""
        return (self._centre - steps) * self.model.steer_step

    @property
    def counter_angle(self) -> float:
        """The steering angle the robot believes (rad)."""
        return self.angle_of(self.counter)

    @property
    def true_angle(self) -> float:
        """The wheel's real angle (rad), a knock included."""
        return self.angle_of(self.true)

    @property
    def held_angle(self) -> float:
        """The angle the wheel would have without the knock it is under (rad)."""
        return self.angle_of(self.true - self.kick)

    def zero(self) -> None:
        """Straight ahead with the counter in step (a reset: the wheel homed and centred)."""
        self.counter = self.true = self.target = self._centre
        self.homing, self.pending = False, 0.0
        self.kick, self.kick_left = 0, 0.0

    def command(self, angle: float) -> None:
        """Aim the wheel at ``angle`` (rad, left positive); the left stop or beyond homes it."""
        # clamp in angle first: a finite but huge target (1e308) overflows int() otherwise
        limit = self.model.steer_limit + self.model.steer_step
        angle = min(max(float(angle), -limit), limit)
        steps = int(round(self._centre - angle / self.model.steer_step))
        self.target = min(max(steps, 0), 2 * self._centre)
        self.homing = self.target == 0

    def _move_true(self, direction: int) -> None:
        moved = min(max(self.true + direction, 0), 2 * self._centre)
        if moved == self.true:
            self.blocked += 1
        self.true = moved
        if self.true == 0:
            if self.counter != 0 or self.homing:
                self.homings += 1
            self.counter = 0          # the left limit switch zeroes the counter
            self.homing = False
            self.kick, self.kick_left = 0, 0.0    # against the stop nothing is held aside

    def update(self, dt: float, ds: float, rng: np.random.Generator) -> None:
        """Pulse toward the target for ``dt``; add unpulsed steps for ``ds`` metres rolled."""
        m = self.model
        busy = self.homing or self.counter != self.target
        if busy:
            self.pending += dt * m.steer_pulse_rate
            while self.pending >= 1.0 and (self.homing or self.counter != self.target):
                self.pending -= 1.0
                direction = -1 if self.homing else (1 if self.target > self.counter else -1)
                self.counter = min(max(self.counter + direction, 0), 2 * self._centre)
                self.pulses += 1
                if m.lost_step_probability and rng.random() < m.lost_step_probability:
                    self.lost += 1
                else:
                    self._move_true(direction)
            if not (self.homing or self.counter != self.target):
                self.pending = 0.0
        if ds:
            self._roll(abs(ds), rng)

    def _roll(self, ds: float, rng: np.random.Generator) -> None:
        """Unpulsed steps for ``ds`` metres rolled: lasting ones, then knocks (2.2.1)."""
        m = self.model
        if self.kick:
            self.kick_left -= ds
            if self.kick_left <= 0.0:            # the holding torque pulls the wheel back
                direction, self.kick, self.kick_left = -self.kick, 0, 0.0
                self._move_true(direction)
        off = abs(self.true - self.kick - self._centre)
        rate = m.spurious_steps_per_m * off / self._centre
        if rate > 0:
            for _ in range(rng.poisson(rate * ds)):
                toward = rng.random() < m.spurious_toward_center
                side = 1 if self.true - self.kick < self._centre else -1
                self.spurious += 1
                self._move_true(side if toward else -side)
        if m.kick_per_m and not self.kick and rng.random() < -math.expm1(-m.kick_per_m * ds):
            direction = 1 if rng.random() < 0.5 else -1
            before = self.true
            self._move_true(direction)
            if self.true != before:
                self.kicks += 1
                self.kick, self.kick_left = direction, m.kick_length


@dataclass
class Drift:
    """Trending lateral drift (Figure 2.16, footnote 6 of section 2.6.1).

    The true heading carries an error psi = asin(bound(speed) * tanh(bias + z)): ``bias`` is
    drawn once per run (a bias in the steering, an uneven floor), ``z`` is an
    Ornstein-Uhlenbeck walk in distance travelled. Every steering command (and a placement)
    starts a new course; knocks of the steering wheel turn the robot too, and the caller passes
    the heading they have cost since (``knocked``). psi is kept so that the heading error since
    the course began, psi - ref + knocked, stays inside asin(bound): the sideways deviation per
    distance of any straight run never exceeds the bound of Figure 2.16, and errors keep their
    direction over metres.
    """

    model: RobotModel
    bias: float = 0.0
    z: float = 0.0
    psi: float = 0.0
    ref: float = 0.0              # psi when the current course began

    def new_course(self) -> None:
        """Start a new course (a steering command, a placement): drift is measured from now."""
        self.ref = self.psi

    @classmethod
    def draw(cls, model: RobotModel, rng: np.random.Generator) -> 'Drift':
        """Draw this run's drift trend."""
        return cls(model, bias=model.drift_bias_sd * rng.standard_normal())

    def update(self, ds: float, speed_class: float, rng: np.random.Generator,
               knocked: float = 0.0) -> float:
        """Advance the drift by ``ds`` metres of travel; return the change of heading error.

        ``knocked`` is the heading error (rad) the steering's knocks have added since the
        course began (their side-slip included).
        """
        ds = abs(ds)
        if ds == 0.0:
            return 0.0
        m = self.model
        if m.drift_walk_sd:
            decay = math.exp(-ds / m.drift_correlation_length)
            length = m.drift_correlation_length
            sd = m.drift_walk_sd * math.sqrt(0.5 * length * (1 - decay * decay))
            self.z = self.z * decay + sd * rng.standard_normal()
        bound = lateral_drift_bound(m, speed_class)
        goal = math.asin(bound * math.tanh(self.bias + self.z))
        new = self.psi + (goal - self.psi) * min(1.0, ds / m.drift_settle_length)
        limit = math.asin(bound) * (1.0 - KNOCK_MARGIN)
        new = min(max(new, self.ref - limit - knocked), self.ref + limit - knocked)
        change, self.psi = new - self.psi, new
        return change


@dataclass
class Head:
    """Sensor head: turns at a finite rate; its counter is right to a small error (2.2.1).

    Each move ends with the true angle off the counter by a fresh error (sd ``error_sd``) plus
    the slipped steps accumulated since the last homing (a walk of sd ``slip_sd`` a move: the
    head is an open-loop stepper too); turning to the left hard stop homes it exactly.
    """

    model: RobotModel
    counter: float = 0.0
    target: float = 0.0
    speed: float = 0.0
    error: float = 0.0
    slipped: float = 0.0          # accumulated slip since the last homing (rad)
    _from_error: float = 0.0
    _to_error: float = 0.0
    _span: float = 0.0

    @property
    def true_angle(self) -> float:
        """The head's real angle to the body (rad, left positive)."""
        lim = self.model.head_limit
        return min(max(self.counter + self.error, -lim), lim)

    @property
    def moving(self) -> bool:
        return self.counter != self.target

    def zero(self) -> None:
        """Straight ahead, counter exact (a reset)."""
        self.counter = self.target = self.error = self.slipped = 0.0
        self._from_error = self._to_error = self._span = 0.0

    def command(self, angle: float, speed: float, rng: np.random.Generator) -> None:
        """Turn toward ``angle`` (rad, clamped to the stops) at ``speed`` rad/s (<= max rate)."""
        m = self.model
        self.target = min(max(angle, -m.head_limit), m.head_limit)
        self.speed = m.head_rate if speed <= 0 else min(speed, m.head_rate)
        self._from_error = self.error
        homes = self.target >= m.head_limit
        if homes:
            self.slipped = self._to_error = 0.0
        else:
            if m.head_slip_sd:
                self.slipped += m.head_slip_sd * rng.standard_normal()
            self._to_error = self.slipped + m.head_error_sd * rng.standard_normal()
        self._span = abs(self.target - self.counter)
        if self._span == 0.0:
            self.error = self._to_error

    def update(self, dt: float) -> None:
        """Turn for ``dt`` seconds."""
        if self.counter == self.target:
            return
        gap = self.target - self.counter
        turn = self.speed * dt
        self.counter = self.target if abs(gap) <= turn else self.counter + math.copysign(turn,
                                                                                         gap)
        left = abs(self.target - self.counter)
        progress = 1.0 - left / self._span if self._span else 1.0
        self.error = self._from_error + (self._to_error - self._from_error) * progress


def sonar_reading(distance: float, model: RobotModel, rng: np.random.Generator) -> float:
    """Read a true echo distance with error sd epsilon = max(absolute, relative * range)."""
    sd = max(model.accuracy_absolute, model.accuracy_relative * distance)
    reading = distance + sd * rng.standard_normal()
    return min(max(reading, model.sonar_min_range), model.d_max)
