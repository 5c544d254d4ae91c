"""Every number the simulator takes from ``config/robot.yaml``, checked once (docs/simulator.md).

The robot file is read through :class:`RobotConfig`; this module turns it into plain
dataclasses of SI values so the error models never parse YAML, and a bad entry is refused
with the file, the entry and the reason.
"""

from dataclasses import dataclass
import math
from typing import Dict, Mapping, Tuple

from bumpers_ros.world.robot import RobotConfig, RobotConfigError


@dataclass(frozen=True)
class Surface:
    """How one floor surface behaves: coasting deceleration and floor echo (2.2.1, 2.2.2)."""

    coast_deceleration: float
    floor_echo_probability: float


@dataclass(frozen=True)
class RobotModel:
    """The simulated robot's geometry and the parameters of each source of error."""

    radius: float
    height: float
    wheelbase: float
    speeds: Tuple[float, float, float]          # slow, medium, fast (m/s)
    acceleration: float
    coast_spread: float
    slip_bias_sd: float
    slip_noise_sd: float
    steer_max_steps: int                         # steps from straight to either stop
    steer_step: float                            # rad per pulse
    steer_pulse_rate: float                      # pulses per second
    lost_step_probability: float
    spurious_steps_per_m: float
    kick_per_m: float
    kick_length: float
    spurious_toward_center: float
    drift_bounds: Tuple[float, float, float]     # lateral drift per distance at slow/medium/fast
    drift_bias_sd: float
    drift_walk_sd: float
    drift_correlation_length: float
    drift_settle_length: float
    head_limit: float                            # rad either side of straight ahead
    head_rate: float                             # rad/s
    head_error_sd: float                         # rad
    head_slip_sd: float                          # rad per move, accumulating until homing
    sonar_height: float
    sonar_half_angle: float                      # phi (rad)
    sonar_min_range: float
    ping_time: float
    sonar_rays: int
    sonar_offset: float
    accuracy_relative: float
    accuracy_absolute: float
    specular_max_incidence: float                # rad
    surfaces: Mapping[str, Surface]

    @property
    def d_max(self) -> float:
        """D_max = H / sin(phi) (seed section 2.2.2)."""
        return self.sonar_height / math.sin(self.sonar_half_angle)

    @property
    def steer_limit(self) -> float:
        """Angle of the steering stops (rad): a whole number of steps from straight."""
        return self.steer_max_steps * self.steer_step

    def surface(self, name: str) -> Surface:
        """Look a floor surface up by name (unknown names were refused when building the world)."""
        return self.surfaces[name]


def robot_model(cfg: RobotConfig) -> RobotModel:
    """Read and check the simulator's parameters from a loaded robot file."""
    data = cfg.as_dict()
    src = cfg.source

    read = {'body.radius'}

    def num(entry: str, low: float = 0.0, high: float = math.inf, strict: bool = False):
        read.add(entry)
        node = data
        for key in entry.split('.'):
            if not isinstance(node, dict) or key not in node:
                raise RobotConfigError(src, entry, 'missing')
            node = node[key]
        v = node
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise RobotConfigError(src, entry, f'{v!r} is not a finite number')
        if v < low or v > high or (strict and v == low):
            rel = '>' if strict else '>='
            raise RobotConfigError(src, entry, f'{v!r} must be {rel} {low:g} and <= {high:g}')
        return float(v)

    speeds = tuple(num(f'drive.speeds.{k}', 0.0, strict=True) for k in ('slow', 'medium', 'fast'))
    if not speeds[0] < speeds[1] < speeds[2]:
        raise RobotConfigError(src, 'drive.speeds', 'must rise: slow < medium < fast')
    bounds = tuple(num(f'drift.bound.{k}', 0.0, 0.99)
                   for k in ('slow', 'medium', 'fast'))
    step = math.radians(num('steering.step_deg', 0.0, 90.0, strict=True))
    steer_max = math.radians(num('steering.max_angle_deg', 0.0, 89.0, strict=True))
    steps = int(round(steer_max / step))
    if steps < 1:
        raise RobotConfigError(src, 'steering.max_angle_deg', 'is less than one step')
    surfaces_raw = data.get('surfaces')
    if not isinstance(surfaces_raw, dict) or not surfaces_raw:
        raise RobotConfigError(src, 'surfaces', 'needs at least one floor surface (tile)')
    surfaces: Dict[str, Surface] = {}
    for name in surfaces_raw:
        surfaces[str(name)] = Surface(
            num(f'surfaces.{name}.coast_deceleration', 0.0, strict=True),
            num(f'surfaces.{name}.floor_echo_probability', 0.0, 1.0))
    rays = num('sonar.rays', 2.0, 1000.0)
    if rays != int(rays):
        raise RobotConfigError(src, 'sonar.rays', f'{rays!r} must be a whole number')
    model = RobotModel(
        radius=cfg.radius,
        height=num('body.height', 0.0, strict=True),
        wheelbase=num('body.wheelbase', 0.0, strict=True),
        speeds=speeds,
        acceleration=num('drive.acceleration', 0.0, strict=True),
        coast_spread=num('coasting.spread', 0.0, 0.5),
        slip_bias_sd=num('slip.bias_sd', 0.0, 0.5),
        slip_noise_sd=num('slip.noise_sd', 0.0, 1.0),
        steer_max_steps=steps,
        steer_step=step,
        steer_pulse_rate=num('steering.rate_deg', 0.0, strict=True) / math.degrees(step),
        lost_step_probability=num('steering.lost_step_probability', 0.0, 1.0),
        spurious_steps_per_m=num('steering.spurious_steps_per_m'),
        kick_per_m=num('steering.kick_per_m'),
        kick_length=num('steering.kick_length', 0.0, 10.0, strict=True),
        spurious_toward_center=num('steering.spurious_toward_center', 0.0, 1.0),
        drift_bounds=bounds,
        drift_bias_sd=num('drift.bias_sd'),
        drift_walk_sd=num('drift.walk_sd'),
        drift_correlation_length=num('drift.correlation_length', 0.0, strict=True),
        drift_settle_length=num('drift.settle_length', 0.0, strict=True),
        head_limit=math.radians(num('head.travel_deg', 0.0, 360.0, strict=True)) / 2,
        head_rate=math.radians(num('head.rate_deg', 0.0, strict=True)),
        head_error_sd=math.radians(num('head.error_sd_deg', 0.0, 10.0)),
        head_slip_sd=math.radians(num('head.slip_sd_deg', 0.0, 10.0)),
        sonar_height=num('sonar.height', 0.0, strict=True),
        sonar_half_angle=math.radians(num('sonar.half_angle_deg', 0.0, 89.0, strict=True)),
        sonar_min_range=num('sonar.min_range'),
        ping_time=num('sonar.ping_time', 0.0, 10.0),
        sonar_rays=int(rays),
        sonar_offset=num('sonar.offset', 0.0, 1.0),
        accuracy_relative=num('sonar.accuracy_relative', 0.0, 0.5),
        accuracy_absolute=num('sonar.accuracy_absolute', 0.0, 0.5),
        specular_max_incidence=math.radians(num('sonar.specular_max_incidence_deg', 0.0, 90.0)),
        surfaces=surfaces,
    )
    _refuse_unknown(data, read, src)
    return model


SECTIONS = ('body', 'drive', 'coasting', 'slip', 'steering', 'drift', 'head', 'sonar', 'surfaces')


def _refuse_unknown(data: dict, read: set, src: str) -> None:
    """Refuse a key the simulator does not read (a misspelt parameter would go unnoticed)."""
    def walk(node, prefix):
        for key, value in node.items():
            entry = f'{prefix}.{key}'
            if entry in read:
                continue
            if isinstance(value, dict) and any(r.startswith(entry + '.') for r in read):
                walk(value, entry)
                continue
            known = sorted(r[len(prefix) + 1:].split('.')[0] for r in read
                           if r.startswith(prefix + '.'))
            raise RobotConfigError(src, entry, 'unknown key (known: '
                                   f'{", ".join(dict.fromkeys(known))})')
    for section in SECTIONS:
        if isinstance(data.get(section), dict):
            walk(data[section], section)
