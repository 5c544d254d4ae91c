"""The robot's belief about its pose, from its own counters and sonar only (seed 2.2, 2.6.1).

An extended Kalman filter over (x, y, yaw, steering offset) of the body centre: the shaft
encoder and the steering counter move it (tricycle kinematics), Figure 2.16's lateral drift
and the lost steering pulses widen it, and each sonar reading that matches the map within a
gate pulls it back. The steering offset is the wheel's angle off its counter (lost pulses,
section 2.2.1): the wall readings make it observable, so a wheel out of step is corrected
from the heading drift it causes, as the seed's robot does between homings.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional, Tuple

import numpy as np

from bumpers_ros.interpret.geometry import WallSet
from bumpers_ros.sim.tricycle import advance, TricyclePose, wrap


@dataclass
class BeliefSettings:
    """Noise figures of the filter (SI units; the executor fills in the robot's own figures)."""

    wheelbase: float = 0.25
    half_angle: float = math.radians(10.0)
    d_max: float = 2.591
    rays: int = 21
    drift_per_m: float = 0.10        # rad sd of heading walk per sqrt(m) (Figure 2.16 trend)
    slip_sd: float = 0.02            # relative sd of the encoder (per-run bias)
    lateral_sd: float = 0.01         # m per sqrt(m) of unmodelled sideways slip
    step: float = math.radians(1.8)  # one steering pulse
    lost_p: float = 0.02             # chance a commanded pulse is lost
    knock_per_m: float = 1.0         # knocks per metre (a transient steering step)
    beta_walk: float = 0.3           # steps per sqrt(m) the wheel may slip off its counter
    lost_weight: float = 3.0         # a lost pulse is a jump: widen more than its variance
    sonar_rel: float = 0.01          # sonar error, relative
    sonar_abs: float = 0.003         # sonar error, absolute (m)
    sonar_model: float = 0.03        # m sd added for the head error and the map's tolerance
    gate: float = 3.0                # innovation gate, standard deviations
    gate_floor: float = 0.15         # ... but at least this many metres
    two_wall_margin: float = 0.15    # m: two walls across in the cone read within it: ambiguous
    lost_after: int = 3              # readings in a row outside the gate: widen the belief
    uncertain_longer: float = 0.25   # m a reading into a map part not placed may be longer
    nearer_gate: float = 0.6         # m a reading of a placed wall may be nearer than believed
    beta_max_steps: float = 6.0      # the wheel is never believed further off its counter
    edge_angle: float = math.radians(3.0)   # a cone this much wider or narrower must agree
    edge_jump: float = 0.1           # ... within this many metres, or the reading is ambiguous
    no_echo_margin: float = 0.3      # m inside D_max the map's wall must be for no echo to count
    no_echo_yaw_sd: float = math.radians(40.0)  # ... and the heading known this well (a
    #                                  censored reading is far from linear in a wide heading)


@dataclass
class Correction:
    """One sonar reading compared with the map: used (or why not), innovation."""

    stamp: float
    used: bool
    reading: float
    predicted: float
    reason: str = ''


@dataclass
class Belief:
    """EKF state: x, y, yaw of the body centre, steering offset (rad); covariance P."""

    settings: BeliefSettings
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    beta: float = 0.0
    P: np.ndarray = field(default_factory=lambda: np.diag([1e-4, 1e-4, 1e-4, 1e-6]))
    history: List[Tuple[float, np.ndarray]] = field(default_factory=list)
    corrections: int = 0
    rejected: int = 0
    gated: int = 0                   # readings in a row outside the gate
    lost: int = 0                    # times the belief was widened after losing track
    relocated: int = 0               # times a match of looks at rest moved it
    _placements: Dict[tuple, tuple] = field(default_factory=dict, repr=False)

    @classmethod
    def at(cls, settings: BeliefSettings, x: float, y: float, yaw: float,
           sd_xy: float = 0.05, sd_yaw: float = math.radians(2.0)) -> 'Belief':
        """Start a belief at a known pose with the given uncertainty."""
        return cls(settings, x, y, yaw, 0.0, np.diag([sd_xy ** 2, sd_xy ** 2, sd_yaw ** 2,
                                                      (0.5 * settings.step) ** 2]))

    @property
    def state(self) -> np.ndarray:
        return np.array([self.x, self.y, self.yaw, self.beta])

    def _set(self, v: np.ndarray) -> None:
        self.x, self.y, self.yaw, self.beta = float(v[0]), float(v[1]), wrap(float(v[2])), \
            float(v[3])

    def predict(self, ds: float, steering: float, stamp: float,
                along_var: float = 0.0) -> None:
        """Roll ``ds`` m of travel at the counter's steering angle (tricycle model).

        ``ds`` is the encoder's travel, plus the coast the executor expects while the motor is
        off (the encoder does not count it, 2.2.1); ``along_var`` (m^2) is that part's doubt.
        """
        s = self.settings
        if ds:
            L = s.wheelbase
            alpha = steering + self.beta
            moved = advance(TricyclePose(self.x, self.y, self.yaw), ds, alpha, L)
            half = 0.5 * L
            c, sn = math.cos(self.yaw), math.sin(self.yaw)
            dth = ds * math.sin(alpha) / L
            mid = self.yaw + 0.5 * dth
            dr = ds * math.cos(alpha)
            th = self.yaw + dth
            # Jacobian of the motion (midpoint rule, numerically small terms kept simple)
            F = np.eye(4)
            F[0, 2] = -dr * math.sin(mid) + half * (sn - math.sin(th))
            F[1, 2] = dr * math.cos(mid) - half * (c - math.cos(th))
            dth_db = ds * math.cos(alpha) / L
            F[2, 3] = dth_db
            F[0, 3] = -ds * math.sin(alpha) * math.cos(mid) - half * math.sin(th) * dth_db
            F[1, 3] = -ds * math.sin(alpha) * math.sin(mid) + half * math.cos(th) * dth_db
            a = abs(ds)
            # the slip is a per-run bias: its error grows with the distance since the last
            # fix along the way (sd = slip_sd x distance), not as white noise
            c2, s2 = math.cos(mid), math.sin(mid)
            sd_along = math.sqrt(max(c2 * c2 * self.P[0, 0] + 2 * c2 * s2 * self.P[0, 1]
                                     + s2 * s2 * self.P[1, 1], 0.0))
            along = 2.0 * s.slip_sd * sd_along * a + (s.slip_sd * a) ** 2 + 1e-6 * a + \
                along_var
            side = s.lateral_sd ** 2 * a
            Q = np.zeros((4, 4))
            Q[0, 0] = along * math.cos(mid) ** 2 + side * math.sin(mid) ** 2
            Q[1, 1] = along * math.sin(mid) ** 2 + side * math.cos(mid) ** 2
            Q[0, 1] = Q[1, 0] = (along - side) * math.cos(mid) * math.sin(mid)
            knock = s.step * 0.03 / L          # heading a knock leaves (3 cm held aside)
            Q[2, 2] = s.drift_per_m ** 2 * a + s.knock_per_m * a * knock ** 2
            Q[3, 3] = (s.beta_walk * s.step) ** 2 * a   # lasting unpulsed steps
            self.P = F @ self.P @ F.T + Q
            self.x, self.y, self.yaw = moved.x, moved.y, moved.theta
        self.history.append((stamp, self.state))
        if len(self.history) > 400:
            del self.history[:200]

    def steering_commanded(self, pulses: int) -> None:
        """Widen the offset's variance: a steering move of ``pulses`` steps may lose some."""
        s = self.settings
        self.P[3, 3] += abs(int(pulses)) * s.lost_p * s.lost_weight * s.step ** 2

    def doubt_heading(self, sd: float) -> None:
        """Widen the heading's variance to at least ``sd`` (rad): the next readings decide it."""
        if self.P[2, 2] < sd * sd:
            scale = sd / math.sqrt(max(self.P[2, 2], 1e-12))
            self.P[2, :] *= scale
            self.P[:, 2] *= scale

    def homed(self) -> None:
        """Reset the offset: the limit switch put wheel and counter back in step."""
        self.beta = 0.0
        self.P[3, :] = self.P[:, 3] = 0.0
        self.P[3, 3] = 1e-6

    def pose_at(self, stamp: float) -> np.ndarray:
        """Return the belief state at an earlier time (a reading's emission), or now."""
        for t, v in reversed(self.history):
            if t <= stamp + 1e-9:
                return v
        return self.state

    def predict_reading(self, walls: WallSet, v: np.ndarray, head: float) -> float:
        """Predict the reading from state ``v`` with the head at ``head`` (inf: no echo)."""
        s = self.settings
        return walls.fan(v[0], v[1], v[2] + head, s.half_angle, s.d_max, s.rays)

    def update(self, walls: WallSet, reading: float, head: float, stamp: float,
               placement: Optional[Dict[str, float]] = None) -> Correction:
        """Correct the belief with one reading taken at ``stamp`` with the head at ``head``.

        An echo is compared with the map's predicted reading. No echo (inf, or within 5 cm
        of D_max) says the cone's walls lie beyond D_max: where the map puts a wall well
        inside it, that is a censored reading and moves the belief too (see _no_echo).
        ``placement``: sd (m) of the amount of each uncertain group the walls were placed by
        from a landmark seen: a reading of those walls is only as good as their placement.
        """
        s = self.settings
        echo = math.isfinite(reading) and reading < s.d_max - 0.05
        past = self.pose_at(stamp)
        predicted = self.predict_reading(walls, past, head)
        if not echo and (not math.isfinite(predicted) or
                         predicted >= s.d_max - 0.05 - s.no_echo_margin or
                         self.P[2, 2] > s.no_echo_yaw_sd ** 2):
            return Correction(stamp, False, reading, predicted, 'no echo')
        # a cone reaching into a map part not placed yet may see walls elsewhere: only a
        # reading that agrees closely with the map (a wall that only slides along itself)
        uncertain = walls.fan_uncertain(past[0], past[1], past[2] + head, s.half_angle,
                                        s.d_max, s.rays)
        if walls.near_corner(past[0], past[1], past[2] + head, s.half_angle, s.d_max, s.rays):
            self.rejected += 1
            return Correction(stamp, False, reading, predicted, 'a wall end')
        if not math.isfinite(predicted) or predicted >= s.d_max - 0.05:
            self.rejected += 1
            return Correction(stamp, False, reading, predicted, 'no wall expected')
        if self.at_cone_edge(walls, past, head, predicted):
            self.rejected += 1
            return Correction(stamp, False, reading, predicted, 'a wall end at the cone edge')
        if not echo and (uncertain or self._specular(walls, past, head)):
            # no echo from a map part not placed yet (its opening may be here) or from a
            # specular wall (met above its incidence limit it returns nothing) says nothing
            self.rejected += 1
            return Correction(stamp, False, reading, predicted, 'no echo, walls unsure')
        H = np.zeros(4)
        for i, eps in ((0, 1e-3), (1, 1e-3), (2, 1e-3)):
            v = past.copy()
            v[i] += eps
            h = self.predict_reading(walls, v, head)
            if not math.isfinite(h):
                v[i] -= 2 * eps
                h2 = self.predict_reading(walls, v, head)
                H[i] = (predicted - h2) / eps if math.isfinite(h2) else 0.0
            else:
                H[i] = (h - predicted) / eps
        R = (max(s.sonar_abs, s.sonar_rel * (reading if echo else s.d_max)) ** 2 +
             s.sonar_model ** 2)
        doubt = dict(placement or {})
        if uncertain:
            # a group not placed yet may lie anywhere in its range: a reading of its walls is
            # only as good as that (none, of a wall that moves across the beam)
            doubt.update({g.name: (g.range[1] - g.range[0]) / math.sqrt(12.0)
                          for g in walls.map.uncertain if g.name not in walls.amounts})
        for name, sd in doubt.items():
            if sd > 0:
                h = self.predict_reading(self._nudged(walls, name), past, head)
                if math.isfinite(h):
                    R += (sd * (h - predicted) / 0.05) ** 2
        S = float(H @ self.P @ H + R)
        if not echo:
            return self._no_echo(walls, past, head, stamp, reading, predicted, H, S)
        innovation = reading - predicted
        gate = max(s.gate * math.sqrt(S), s.gate_floor)
        if uncertain and innovation > max(s.uncertain_longer, 2.0 * math.sqrt(R)) and \
                self._longer_placed(walls, past, head, predicted + 0.5 * innovation):
            # a map part not placed yet: a reading longer than the map says may look into
            # an opening that lies elsewhere; a shorter one cannot (walls only slide). Only
            # if some placement of it reads that far: a wall that slides along itself
            # (a hallway's side wall whose end wall is not placed) reads the same at all
            self.rejected += 1
            return Correction(stamp, False, reading, predicted, 'longer, uncertain walls')
        if innovation < 0 and not uncertain:
            # nearer than believed: with walls that do not move, only the belief can be off
            gate = max(gate, s.nearer_gate)
        if abs(innovation) > gate:
            return self._gated(stamp, reading, predicted)
        if self._two_walls(walls, past, head, predicted, innovation):
            self.rejected += 1
            return Correction(stamp, False, reading, predicted, 'two walls in the cone')
        self.gated = 0
        self._correct(H, S, innovation, S)
        return Correction(stamp, True, reading, predicted)

    def _two_walls(self, walls: WallSet, past: np.ndarray, head: float, predicted: float,
                   innovation: float) -> bool:
        """Tell whether a wall across the predicted one, in the cone, reads about as it does.

        The step is linear about one wall's return; where a second wall at an angle to it
        (a hallway's end and its side wall near their corner) returns within
        ``two_wall_margin`` of it, a reading further off than that may be either one's, and
        the step, taken on the one, can turn the belief tens of degrees to make that one
        read it. A wall in line with the predicted one (a piece of the same wall between
        doors) reads as it does.
        """
        s = self.settings
        if abs(innovation) <= s.two_wall_margin:
            return False
        returns = walls.returns_by_wall(past[0], past[1], past[2] + head, s.half_angle,
                                        s.d_max, s.rays)
        if len(returns) < 2:
            return False
        _, along = min(returns.values())
        for r, d in returns.values():
            across = abs(math.remainder(d - along, math.pi)) > math.radians(20.0)
            if across and abs(r - predicted) <= s.two_wall_margin:
                return True
        return False

    def _no_echo(self, walls: WallSet, past: np.ndarray, head: float, stamp: float,
                 reading: float, predicted: float, H: np.ndarray, S: float) -> Correction:
        """Correct the belief by a reading known only to lie beyond D_max (a censored one).

        The predicted reading's Gaussian is cut at D_max and replaced by the cut part's
        mean and variance (the inverse Mills ratio): the step that moves the belief so far
        that the map's wall falls out of the cone's reach. Where the prediction jumps (a
        jamb the cone clears) the map's wall falls out of reach after part of that step,
        so only that part is taken. A wall far inside the reach (beyond the gate) is the
        belief lost, as for an echo outside the gate.
        """
        s = self.settings
        sd = math.sqrt(S)
        limit = s.d_max - 0.05
        alpha = (limit - predicted) / sd
        if alpha > s.gate and alpha * sd > s.gate_floor:
            return self._gated(stamp, reading, predicted)
        self.gated = 0
        tail = 0.5 * math.erfc(alpha / math.sqrt(2.0))
        mills = math.exp(-0.5 * alpha * alpha) / math.sqrt(2.0 * math.pi) / max(tail, 1e-300)
        shift = sd * mills
        var = S * max(1.0 + alpha * mills - mills * mills, 1e-6)
        step = self.P @ H / S * shift
        part = 1.0
        for t in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9):
            if self.predict_reading(walls, past + t * step, head) >= limit:
                part = t
                break
        self._correct(H, S, part * shift, part * (S - var))
        return Correction(stamp, True, reading, predicted, 'no echo: beyond D_max')

    def _gated(self, stamp: float, reading: float, predicted: float) -> Correction:
        """Reject a reading outside the gate; after ``lost_after`` in a row, widen the belief."""
        s = self.settings
        self.rejected += 1
        self.gated += 1
        if self.gated >= s.lost_after:
            # readings keep disagreeing: the belief is lost; widen it to take them again
            self.P[0, 0] += 0.3 ** 2
            self.P[1, 1] += 0.3 ** 2
            self.P[2, 2] += math.radians(20) ** 2
            self.P[3, 3] = min(self.P[3, 3] + (3 * s.step) ** 2,
                               (s.beta_max_steps * s.step) ** 2)
            self.gated = 0
            self.lost += 1
        return Correction(stamp, False, reading, predicted, 'outside the gate')

    def _correct(self, H: np.ndarray, S: float, innovation: float, reduction: float) -> None:
        """Apply one scalar Kalman step: gain P H / S, the reading's variance cut by ``reduction``.

        An echo cuts all of it (``reduction`` = S); a censored reading only what the cut
        Gaussian loses.
        """
        s = self.settings
        K = self.P @ H / S
        v = self.state + K * innovation
        # lost pulses put the wheel a few steps off its counter, never tens of degrees: a
        # larger offset is the filter explaining a wrong pose by the wheel
        bound = s.beta_max_steps * s.step
        v[3] = min(max(v[3], -bound), bound)
        self._set(v)
        self.P = self.P - (reduction / S) * np.outer(K, H @ self.P)
        self.P = 0.5 * (self.P + self.P.T)
        # readings already queued were taken from the old estimate: shift the history too
        shift = K * innovation
        self.history = [(t, v + shift) for t, v in self.history[-50:]]
        self.corrections += 1

    def _specular(self, walls: WallSet, v: np.ndarray, head: float) -> bool:
        """Tell whether the cone's predicted return comes from a wall marked specular."""
        wid = walls.hit_wall(v[0], v[1], v[2] + head, self.settings.half_angle,
                             self.settings.d_max, self.settings.rays)
        return wid is not None and wid in walls.specular

    def at_cone_edge(self, walls: WallSet, v: np.ndarray, head: float,
                     predicted: float) -> bool:
        """Tell whether a jamb or corner lies just outside (or inside) the cone's edge.

        The head's and the heading's errors turn the true cone a degree or two: a wall end
        that lies at the believed cone's edge may be in the true one or not, and the reading
        jumps by metres either way (a look past a jamb into a gap). Such a reading says
        nothing reliable about the pose.
        """
        s = self.settings
        if s.edge_angle <= 0:
            return False
        _, edge = walls.fan_edge(v[0], v[1], v[2] + head, s.half_angle, s.d_max, s.rays)
        for half in (s.half_angle + s.edge_angle, max(s.half_angle - s.edge_angle, 0.0)):
            r, other = walls.fan_edge(v[0], v[1], v[2] + head, half, s.d_max, s.rays)
            # another wall's return, well apart: a slanted wall's return only slides along it
            if not math.isfinite(r) or abs(r - predicted) > s.edge_jump and other != edge:
                return True
        return False

    def _longer_placed(self, walls: WallSet, v: np.ndarray, head: float,
                       reading: float) -> bool:
        """Tell whether a placement of a group not placed yet has the cone read ``reading``.

        Each such group is tried across its range, a quarter metre apart, the others as
        they are: an opening of the group's slides past the cone somewhere in it. A
        placement that puts a wall across the last metre the robot drove is not one.
        """
        back = np.array([v[0] - math.cos(v[2]), v[1] - math.sin(v[2])])
        for g in walls.map.uncertain:
            if g.name in walls.amounts:
                continue
            lo, hi = float(g.range[0]), float(g.range[1])
            n = max(int(math.ceil((hi - lo) / 0.25)), 1) + 1
            for amount in np.linspace(lo, hi, n):
                placed = self._placed(walls, g.name, round(float(amount), 4))
                if float(placed.rays(back[0], back[1], np.array([v[2]]), 1.0).min()) < 1.0:
                    continue
                if self.predict_reading(placed, v, head) >= reading:
                    return True
        return False

    def _placed(self, walls: WallSet, name: str, amount: float) -> WallSet:
        """Return ``walls`` with group ``name`` at ``amount`` (cached while ``walls`` lives)."""
        key = (id(walls), name, amount)
        if key not in self._placements:
            if len(self._placements) > 256:
                self._placements.clear()
            self._placements[key] = (walls, WallSet(walls.map, {**walls.amounts,
                                                                name: amount}))
        return self._placements[key][1]

    def _nudged(self, walls: WallSet, name: str) -> WallSet:
        """Return ``walls`` with group ``name`` moved 5 cm further (kept while amounts hold)."""
        return self._placed(walls, name, walls.amounts.get(name, 0.0) + 0.05)

    def relocate(self, x: float, y: float, yaw: float, sd_xy: float = 0.08,
                 sd_yaw: float = math.radians(4.0)) -> None:
        """Put the belief at a pose matched from a stop's looks, with the match's doubt."""
        d = np.array([x - self.x, y - self.y, wrap(yaw - self.yaw), 0.0])
        self.x, self.y, self.yaw = float(x), float(y), wrap(float(yaw))
        beta = self.P[3, 3]
        self.P = np.diag([sd_xy ** 2, sd_xy ** 2, sd_yaw ** 2, beta])
        self.gated = 0
        self.relocated += 1
        self.history = [(t, v + d) for t, v in self.history[-50:]]

    def shift(self, dx: float, dy: float) -> None:
        """Move the belief (a landmark placed it), keeping its uncertainty."""
        self.x += dx
        self.y += dy
        self.history = [(t, v + np.array([dx, dy, 0.0, 0.0])) for t, v in self.history[-50:]]

    def sd_along(self, u: np.ndarray) -> float:
        """Return the sd (m) of the position along the unit vector ``u`` (along the way)."""
        return math.sqrt(max(float(u @ self.P[:2, :2] @ u), 0.0))

    def sd(self) -> Tuple[float, float, float]:
        """Return the standard deviations of x, y and yaw."""
        d = np.sqrt(np.maximum(np.diag(self.P), 0.0))
        return float(d[0]), float(d[1]), float(d[2])


def no_echo(reading: Optional[float], max_range: float) -> bool:
    """Tell a reading meaning 'nothing in range': +inf (REP 117), NaN, or max_range."""
    return reading is None or not math.isfinite(reading) or reading >= max_range - 1e-6
