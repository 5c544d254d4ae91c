"""The executor: runs a robot program closed-loop on the robot's own counters and sonar (1.3.2).

It is fed what the robot reports (:meth:`Executor.on_counters`, :meth:`on_reading`,
:meth:`on_collision`) and drives it through a :class:`RobotInterface` (the pure simulator in
unit tests, the simulator node over ROS). It never sees the true pose: the belief pose comes
from the encoder and the steering counter and is corrected by every reading that matches the
map (section 2.6.1's 45-degree wall look among them). Loops end on their run-time events
(section 5.4): the n-th opening on a side, a far wall, a position, the goal. An opening seen
moves the rest of the route with the uncertain group it belongs to, so the robot turns where
the corridor really is. A loop whose bounds pass without its event runs its contingency (by
default: drive off, ``plan_failed``). Progress is compared with the itinerary's lower / safe /
upper times (section 4.6).
"""

from dataclasses import dataclass, field, replace
import math
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Protocol, Sequence, Tuple

import numpy as np

from bumpers_ros.interpret.belief import Belief, BeliefSettings, Correction, no_echo
from bumpers_ros.interpret.geometry import Polyline, pure_pursuit, WallSet
from bumpers_ros.interpret.program import Instruction, instruction_text, Loop, Program
from bumpers_ros.interpret.relocate import best_pose, extra_looks, Look, RelocateSettings
from bumpers_ros.sim.tricycle import wrap
from bumpers_ros.world.map import Map

SIDE_HEAD = {'left': math.pi / 2, 'right': -math.pi / 2, 'ahead': 0.0}
EXTENSION_STEP = 0.15       # m between the looks of a loop that runs on to its window's end
FAR_WALL_CONFIRM = 0.25     # m driven between the two looks that must both see a far wall
CREEP_UNSEEN = 0.3          # m past the map's far wall: a creep's look ahead says it is not there
CREEP_UNSEEN_LOOKS = 3      # such looks in a row, the creep spent: the goal is not here
WIDE_LOOKS = 5              # looks a stop needs for its match to search wide (_relocate)
FAR_WALL_AWAY = math.radians(12.0)  # the look that decides a far wall a side wall may fake
POSITION_EXTENSION = 1.0    # m a position loop whose iterations are spent may drive on to it
GOAL_REGAIN = 0.15          # m the goal's distance may grow by a reading before it is passed
TRAVEL_GAP = 1.0            # s of sim time between a travel's steps that restarts its stall clock
EDGE_SLACK = 0.05           # m an edge may lie outside its two looks (the cone, the head's error)


class RobotInterface(Protocol):
    """What the executor may tell the robot (the simulator's /robot/cmd and /robot/ping)."""

    def command(self, drive: Optional[float] = None, steering: Optional[float] = None,
                head: Optional[float] = None, head_speed: float = 0.0) -> None:
        """Drive speed (m/s, 0 = off), steering and head targets (rad), head speed (rad/s)."""

    def ping(self) -> None:
        """Request one sonar reading."""


@dataclass
class RobotLimits:
    """The robot numbers the executor needs (config/robot.yaml), SI units."""

    wheelbase: float = 0.25
    radius: float = 0.2286
    speeds: Tuple[float, float, float] = (0.06096, 0.12192, 0.3048)
    acceleration: float = 0.3
    coast_deceleration: float = 0.3
    steer_limit: float = math.radians(59.4)
    steer_step: float = math.radians(1.8)
    head_rate: float = math.radians(18.0)
    d_max: float = 2.591
    half_angle: float = math.radians(10.0)
    rays: int = 21
    surfaces: Dict[str, float] = field(default_factory=lambda: {'tile': 0.3})
    coast_spread: float = 0.1       # relative sd of one coast's length

    @classmethod
    def from_model(cls, m) -> 'RobotLimits':
        """Take the numbers from a :class:`bumpers_ros.sim.model.RobotModel`."""
        decel = min(s.coast_deceleration for s in m.surfaces.values())
        return cls(m.wheelbase, m.radius, tuple(m.speeds), m.acceleration, decel,
                   m.steer_limit, m.steer_step, m.head_rate, m.d_max, m.sonar_half_angle,
                   m.sonar_rays, {k: v.coast_deceleration for k, v in m.surfaces.items()},
                   m.coast_spread)


@dataclass
class Reading:
    """One sonar reading as the interpreter gets it: inf (or max_range) = no echo."""

    stamp: float
    range: float
    head: float                 # head counter angle at emission (rad)
    max_range: float


@dataclass
class Outcome:
    """How a run ended (bumpers/result/1)."""

    outcome: str                # arrived | collided | plan_failed | cancelled
    reason: str
    time: float
    distance: float
    belief: Tuple[float, float, float]
    instructions: int


@dataclass
class _Frame:
    nodes: Sequence[Any]
    loop: Optional[Loop] = None
    i: int = 0
    iterations: int = 0
    started_at: float = 0.0
    watch: Optional['_Watch'] = None
    contingency: bool = False
    iter_encoder: float = 0.0
    extended: bool = False          # iterations spent: looking on to the window's end
    look: bool = False              # a stop-and-look: its looks outlive the loop it cut short
    looks: List[Look] = field(default_factory=list)     # the readings it took at rest
    relooked: bool = False          # a look disagreed: more were added, then a relocation


class _FarWallCandidate(NamedTuple):
    """A far-wall look a side wall met at a slant may have given, awaiting its decision."""

    range: float                # m read
    odometer: float             # m driven when read
    away: Optional[float]       # the head turned off the side wall that decides (None: none)
    errors: List[float]         # heading errors (rad) at which a side wall reads ``range``


@dataclass
class _Watch:
    """State of one loop's UNTIL event detector."""

    until: Dict[str, Any]
    seen: bool = False
    count: int = 0
    open_now: bool = False
    first_open: Optional[Tuple[float, float]] = None     # (stamp, position) of the run
    detail: Dict[str, Any] = field(default_factory=dict)


# The executor's settings a user may tune (the robot_interpreter node's parameters of the same
# names): name -> (default, what it is). Numbers are SI and must not be negative.
TUNABLES: Dict[str, Tuple[Any, str]] = {
    'goal_tolerance': (0.5, 'm the belief may be from the goal when the program ends'),
    'autocorrect': (0.1, 'm between servo corrections while an op blocks (0: none)'),
    'door_check': (True, 'stop where the turn into a door starts: home, look, find the jamb'),
    'door_lead': (0.6, "m before the turn's start the door check stops"),
    'door_creep': (0.8, "m the jamb creep may go on past the turn's start"),
    'door_approach': (0.55, "m before the door's line the turn stops for its looks (0: none)"),
    'home_dwell': (0.4, 's of pulses on at the left stop, for the limit switch to close'),
    'idle_ping_every': (0.15, 'm between pings where the head rests (0: none)'),
    'passing_openings': (True, 'openings counted on the way place the belief along it'),
    'room_look_every': (0.2, "m between looks at the goal stretch's nearer side wall (0: none)"),
    'relocate': (True, 'the belief lost (a look at a stop, or readings in a row, outside the '
                 'gate): stop, look around, match all the looks'),
    'relook_misfit': (0.3, 'm a look at a stop the filter takes may be off the map before more '
                      'looks are taken and all matched'),
    'lost_stop_every': (1.0, 'm driven at least between two stops for a belief lost on the way'),
    'doubt_stop_heading_deg': (20.0, 'deg of heading sd past which a robot that took no '
                               'reading for doubt_stop_unread stops to look and match the '
                               'looks, as for a belief lost (0: never)'),
    'doubt_stop_unread': (2.0, 'm driven with no reading the filter took, for that stop'),
    'jump_stop_deg': (20.0, 'deg one reading (not a look at a stop) may turn the belief before '
                      'the robot stops to look and match the looks, as for a belief lost '
                      '(0: never)'),
    'unexplained_stops': (2, 'stops in a row whose looks no pose near the belief explains '
                          'before the run ends plan_failed, lost (0: never)'),
    'goal_creep': (0.6, 'm at most a goal a little before a far wall the sonar only just '
                   'reaches is crept past, at SLOW and looking ahead, until that wall reads '
                   "the goal's distance (0: none)"),
}


def check_tunables(values: Dict[str, Any]) -> Dict[str, Any]:
    """Return ``values`` as the types of TUNABLES; raise ValueError naming a bad one."""
    out = {}
    for name, value in values.items():
        if name not in TUNABLES:
            raise ValueError(f'{name}: not a setting of the executor')
        default = TUNABLES[name][0]
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f'{name}: {value!r} must be true or false')
            out[name] = value
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f'{name}: {value!r} must be a number') from None
        if isinstance(value, bool) or not math.isfinite(number) or number < 0:
            raise ValueError(f'{name}: {value!r} must be a number >= 0')
        if isinstance(default, int):
            if not number.is_integer():
                raise ValueError(f'{name}: {value!r} must be a whole number >= 0')
            number = int(number)
        out[name] = number
    return out


class Executor:
    """Run one :class:`Program` against a robot; feed it counters and readings, call tick()."""

    def __init__(self, program: Program, nominal: Map, robot: RobotInterface,
                 limits: Optional[RobotLimits] = None, log: Optional[Callable] = None):
        self.program = program
        self.map = nominal
        self.robot = robot
        self.lim = limits or RobotLimits()
        self.log = log or (lambda *a: None)
        route = program.route
        self.segments: List[dict] = list(route.get('segments', []))
        starts, acc = [], 0.0
        for s in self.segments:
            starts.append(float(s.get('start', acc)))
            acc = starts[-1] + float(s.get('length', 0.0))
        self.seg_start = starts
        self.route_length = float(route.get('length', acc))
        start = route.get('start_pose') or self._entry(0)
        self.belief = Belief.at(BeliefSettings(
            wheelbase=self.lim.wheelbase, half_angle=self.lim.half_angle, d_max=self.lim.d_max,
            rays=self.lim.rays, step=self.lim.steer_step), *start)
        self.nominal_walls = WallSet(nominal)   # the map as drawn (no group moved)
        self.walls = self.nominal_walls
        self.offset = np.zeros(2)       # how far observed landmarks moved the route's rest
        self.anchored_segment = -1
        self.amounts: Dict[str, float] = {}
        self.placement_sd: Dict[str, float] = {}    # how well each amount is known (m)
        self._certain_walls: Optional[Tuple[Optional[tuple], WallSet]] = None  # _side_walls
        self.stack: List[_Frame] = [_Frame(program.body)]
        self.now: Optional[float] = None
        self.t0: Optional[float] = None
        self.encoder: Optional[float] = None
        self.encoder0 = 0.0
        self.steer_counter = 0.0
        self.head_counter = 0.0
        self.speed = self.lim.speeds[-1]
        self.drive_on = False
        self.steer_cmd = 0.0
        self.head_target = 0.0
        self.head_due = 0.0             # when the head reaches its target at its rate (s)
        self.segment = 0
        self.path: Optional[Polyline] = None
        self.path_s = 0.0
        self.position = 0.0
        self.executed = 0
        self.current: Optional[Instruction] = None
        self.block: Optional[Dict[str, Any]] = None
        self.outcome: Optional[Outcome] = None
        self.trace: List[Tuple[float, float, float]] = []       # believed path
        self.hits: List[Tuple[float, float]] = []               # sonar hits on the belief
        self.events: List[Dict[str, Any]] = []
        self.awaiting_reading = False
        for name, (default, _) in TUNABLES.items():     # the node's parameters may override
            setattr(self, name, default)
        self._goal_closest = math.inf
        self.turn_radius = 0.6         # m, fillet between two wall-following courses
        self._rounded: set = set()     # segments whose course is rounded onto the next one
        self.door_radius = 0.45        # m, the turn into a door (a 1 m gap leaves 0.27 m)
        self.door_doubt = math.radians(8.0)     # heading sd the door check's looks start from
        self.door_edge_head = math.radians(70)  # the jamb look: 20 deg forward of abeam
        self._turn_start: Dict[int, Tuple[np.ndarray, np.ndarray]] = {}
        self._door_checked: set = set()     # the door segments checked
        self._idle_at: Optional[float] = None
        self._idle_t = -math.inf
        self._door_approached: set = set()  # the doors whose approach was checked
        self._room_looked_at: Optional[float] = None
        self._lost_seen = 0             # the belief's lost count a stop has answered
        self._jumped = False            # a reading turned the belief by jump_stop_deg
        self._lost_stop_at = -math.inf  # odometer at the last stop for a lost belief
        self._unexplained = 0           # stops in a row whose looks no pose explained
        self._recheck = False           # the last stop's did not: stop again further on
        self._read_at = 0.0             # odometer at the last reading the filter took
        self.safety_margin = 0.25      # m beyond the body radius: a look ahead this near stops
        self.path_scale = 1.0
        self._corrected_at = 0.0
        self.landmark_encoder = 0.0     # encoder reading when the last landmark was seen
        self.seen_events: set = set()   # the UNTIL events already seen (_event_key)
        self.wheel_speed = 0.0          # m/s the wheel is expected to turn (the drive model)
        self.coast_length = 0.0         # m the current coast is expected to run (uncounted)
        self.odometer = 0.0             # m driven by the counters and the coasts (no landmarks)
        self._follow(0)

    # --- feedback from the robot -------------------------------------------------------
    def on_counters(self, stamp: float, encoder: float, steering: float, head: float) -> None:
        """Take the robot's counters (joint_states): move the belief by the encoder."""
        if self.t0 is None:
            self.t0 = stamp
            self.encoder0 = self.landmark_encoder = encoder
        if self.encoder is not None:
            coast = self._coast(stamp)
            var = self.lim.coast_spread ** 2 * coast * self.coast_length
            self.odometer += encoder - self.encoder + coast
            self.belief.predict(encoder - self.encoder + coast, self.steer_counter, stamp,
                                along_var=var)
        else:
            self.belief.predict(0.0, steering, stamp)
        self.encoder, self.steer_counter, self.head_counter = encoder, steering, head
        self.now = stamp
        self._update_position()
        if self.block is not None and self.drive_on and self.autocorrect > 0 and \
                self.block['kind'] in ('measure', 'wait', 'travel', 'scan', 'turn', 'goal',
                                       'stop_near_wall', 'position', 'door_edge') and \
                encoder - self._corrected_at >= self.autocorrect:
            self._correct()
        self._room_look(encoder)
        self._idle_ping(encoder)
        if not self.trace or math.hypot(self.trace[-1][0] - self.belief.x,
                                        self.trace[-1][1] - self.belief.y) > 0.05:
            self.trace.append((self.belief.x, self.belief.y, stamp))

    def _coast(self, stamp: float) -> float:
        """Travel the encoder will not count since the last counters: the coast (2.2.1).

        The wheel's speed follows the drive model (ramped at the acceleration while powered,
        slowed at the floor's coasting rate once off); while the motor is off, what it covers
        is added to the belief, as the seed's robot must guess how far it coasted.
        """
        dt = max(stamp - (self.now if self.now is not None else stamp), 0.0)
        v = self.wheel_speed
        if self.drive_on:
            target = self.speed
            rate = self.lim.acceleration
            self.wheel_speed = min(v + rate * dt, target) if v < target else \
                max(v - rate * dt, target)
            return 0.0
        if v <= 0.0:
            return 0.0
        decel = self._floor_deceleration()
        t = min(dt, v / max(decel, 1e-3))
        self.wheel_speed = max(v - decel * t, 0.0)
        return v * t - 0.5 * decel * t * t

    def _floor_deceleration(self) -> float:
        """Return the coasting deceleration of the floor the belief is on (m/s^2)."""
        return self.lim.surfaces.get(self.map.surface_at(self.belief.x, self.belief.y),
                                     self.lim.coast_deceleration)

    def _drive(self, on: bool) -> None:
        """Switch the drive on at the set speed or off (the coast starts: see _coast)."""
        if not on and self.drive_on:
            decel = self._floor_deceleration()
            self.coast_length = self.wheel_speed ** 2 / (2.0 * max(decel, 1e-3))
        self.drive_on = bool(on)
        self.robot.command(drive=self.speed if self.drive_on else 0.0)

    def on_reading(self, r: Reading) -> None:
        """One sonar reading: correct the belief, feed the loop events, unblock a measure."""
        if self.outcome is not None:
            return
        empty = no_echo(r.range, r.max_range)
        value = math.inf if empty else float(r.range)
        if not empty:
            past = self.belief.pose_at(r.stamp)
            d = past[2] + r.head
            self.hits.append((past[0] + value * math.cos(d), past[1] + value * math.sin(d)))
        # every reading, in a turn's 3F stretch too: there the scans read the walls beyond
        # the corner (the hallway's past a corridor's mouth), the only ones that show a
        # heading the turn's lost pulses have changed; no echo where the map has a wall well
        # inside D_max says as much (a censored reading). Wall ends and cone edges the
        # filter leaves out itself
        yaw = self.belief.yaw
        c = self.belief.update(self.walls, value, r.head, r.stamp, placement=self.placement_sd)
        if c.used:
            self._read_at = self.odometer
            if self.jump_stop_deg and \
                    abs(wrap(self.belief.yaw - yaw)) >= math.radians(self.jump_stop_deg):
                self._jumped = True
        self._note_look(value, r.head, c)
        self._update_position()
        for frame in self.stack:
            if frame.watch is not None and not frame.watch.seen:
                self._watch_reading(frame, value, r)
        if self.drive_on and abs(wrap(r.head)) < math.radians(25) and \
                value < self.lim.radius + self.safety_margin:
            # the last line of defence: a wall right ahead whatever the plan says
            self._finish('plan_failed', f'a wall {value:.2f} m ahead: stopped short of it')
            return
        b = self.block
        if b and b.get('kind') == 'goal' and b.get('wall') is not None:
            ahead = abs(wrap(r.head)) < math.radians(20)
            if ahead and value <= float(b['wall']) + 0.02:
                b['wall_read'] = value      # the far wall at the goal's distance, or nearer
            elif ahead and b.get('creep_until') is not None:
                # in the creep the wall nears: a look past it by CREEP_UNSEEN says not there
                wall = float(b['wall']) - (self.odometer - b['creep_from'])
                b['unseen'] = b.get('unseen', 0) + 1 if value > wall + CREEP_UNSEEN else 0
            b['pinged'] = -math.inf         # a reading back: a creep pings again at once
        if self.block and self.block.get('kind') in ('measure', 'stop_near_wall', 'scan',
                                                     'door_edge'):
            self.block['reading'] = value
            self.block['stamp'] = r.stamp
        self.awaiting_reading = False

    def on_collision(self, stamp: float, wall: str = '') -> None:
        """End the run: the body touched a wall (the bumper switch)."""
        self._finish('collided', f'touched {wall or "a wall"} at sim time {stamp:.1f} s')

    def cancel(self) -> None:
        """Stop the robot and end the run as cancelled."""
        self._finish('cancelled', 'cancelled on request')

    def fail(self, reason: str) -> None:
        """End the run as plan_failed for a cause outside the program (the robot restarted)."""
        self._finish('plan_failed', reason)

    # --- the interpreter loop ----------------------------------------------------------
    def tick(self) -> Optional[Outcome]:
        """Run instructions until one blocks; return the outcome once the program ended."""
        if self.outcome is not None or self.now is None:
            return self.outcome
        if self._door_check_due():
            self._start_door_check()
        elif self._door_approach_due():
            self._start_door_approach()
        elif self._lost_stop_due():
            self._start_lost_stop()
        if self._goal_before_landmark():
            self.block = None
        for _ in range(200):
            if self.block is not None and not self._blocked_done():
                break
            if self.block is not None:
                self.block = None
                self._after_instruction()
            if self.outcome is not None:
                break
            node = self._next()
            if node is None:
                if self.outcome is None:
                    off = self._goal_off()
                    if off <= self.goal_tolerance:
                        self._finish('arrived', f'at the goal ({off:.2f} m by the belief)')
                    else:
                        self._finish('plan_failed', f'the program ended {off:.2f} m from the '
                                     'goal by the belief')
                break
            if isinstance(node, Loop):
                self._enter(node)
                continue
            self.current = node
            self.executed += 1
            self._start(node)
            if self.block is None:
                self._after_instruction()
        return self.outcome

    # --- program counter ---------------------------------------------------------------
    def _next(self):
        while self.stack:
            f = self.stack[-1]
            if f.i < len(f.nodes):
                node = f.nodes[f.i]
                f.i += 1
                return node
            if f.loop is None or f.contingency:
                self.stack.pop()
                if not self.stack:
                    return None
                continue
            f.iterations += 1
            if self._loop_over(f):
                continue
            f.i = 0
            if f.loop.every and not f.extended:
                # WHEN (CHANGE 'position d): the next iteration starts d after this one did
                due = max(f.iter_encoder + f.loop.every, self.encoder)
                f.iter_encoder = due
                if due - self.encoder > 1e-4 and self.drive_on:
                    return Instruction('wait', {'distance': due - self.encoder})
        return None

    def _enter(self, loop: Loop) -> None:
        if loop.until and _event_key(loop.until) in self.seen_events:
            # the scheduler split one loop in two (the bounded run and its remainder, 5.3):
            # the event the first one ended on is the second's too
            self.log(f'loop (segment {loop.segment}) skipped: its event was seen already')
            return
        watch = _Watch(dict(loop.until)) if loop.until else None
        frame = _Frame(loop.body, loop, started_at=self.now or 0.0, watch=watch,
                       iter_encoder=self.encoder or 0.0)
        if watch is not None and watch.until.get('event') == 'opening':
            watch.count = self._openings_passed(watch.until)
        self.stack.append(frame)
        self.log(f'enter loop (segment {loop.segment}) until {loop.until}')

    def _after_instruction(self) -> None:
        """After each instruction: end a loop whose event was seen, or whose bounds passed."""
        for k in range(len(self.stack) - 1, 0, -1):
            f = self.stack[k]
            if f.loop is None or f.contingency:
                continue
            if f.watch is not None and self._event_seen(f):
                self.log(f'loop event {f.watch.until.get("event")} seen at '
                         f'{self.position:.2f} m')
                looks = [g for g in self.stack[k + 1:] if g.look]
                del self.stack[k:]
                for g in looks:
                    # a look of the check may be the event itself: the check's other looks
                    # still run, but not the resume into the loop just ended
                    g.nodes = list(g.nodes[:g.i]) + [n for n in g.nodes[g.i:]
                                                     if n.op != 'resume']
                    self.stack.append(g)
                self._on_event(f)
                return
            reason = self._overdue(f)
            if reason:
                self._contingency(k, reason)
                return

    def _loop_over(self, f: _Frame) -> bool:
        """Decide at an iteration's end whether the loop is done or has failed."""
        if f.watch is not None and self._event_seen(f):
            self.stack.pop()
            self._on_event(f)
            return True
        times = f.loop.times
        if times and times[1] is not None and f.iterations >= times[1]:
            if f.watch is None:
                self.stack.pop()
                return True
            if self._continued_by_next(f):
                self.stack.pop()            # the remainder loop awaits the same event
                return True
            extension = self._extension(f)
            if extension:
                f.nodes = extension
                return False
            self._contingency(len(self.stack) - 1,
                              f'{times[1]} iterations passed without {_event_name(f.watch)}')
            return True
        if f.watch is None and times and times[1] is None and f.iterations >= times[0]:
            self.stack.pop()
            return True
        reason = self._overdue(f)
        if reason:
            self._contingency(len(self.stack) - 1, reason)
            return True
        return False

    def _continued_by_next(self, f: _Frame) -> bool:
        """Tell whether the loop after ``f`` awaits the same event (a loop split in two, 5.3)."""
        if len(self.stack) < 2 or f.watch is None:
            return False
        parent = self.stack[-2]
        nxt = parent.nodes[parent.i] if parent.i < len(parent.nodes) else None
        return isinstance(nxt, Loop) and bool(nxt.until) and \
            _event_key(nxt.until) == _event_key(f.watch.until)

    def _extension(self, f: _Frame) -> Optional[List[Instruction]]:
        """Return the looks to run once the iterations are spent but the window is not (5.4).

        The scheduler bounds a loop by its iterations at the planned spacing; the event may
        still come anywhere up to the end of its window (plus the margin), so the robot keeps
        driving and looking there, every ``EXTENSION_STEP`` m, before the contingency runs.
        """
        u = f.watch.until
        if u.get('event') == 'position':
            # the belief moved back (a landmark, a relocation): drive on to the position, if
            # it is not further than a stop's correction could have moved it
            short = float(u.get('at', 0.0)) - self.position
            if not 0.0 < short <= POSITION_EXTENSION:
                return None
            f.extended = True
            return [Instruction('set_drive', {'on': True}),
                    Instruction('wait', {'distance': short + 0.02})]
        _, hi = _window(u)
        if hi is None or u.get('event') not in ('far_wall', 'opening') or \
                self.position > hi + self._margin(u):
            return None
        head = 0.0 if u['event'] == 'far_wall' else SIDE_HEAD.get(u.get('side'), math.pi / 2)
        if f.extended:
            return f.nodes
        f.extended = True
        return [Instruction('set_drive', {'on': True}),
                Instruction('wait', {'distance': EXTENSION_STEP}),
                Instruction('measure_distance', {'head': head})]

    def _margin(self, u: Dict[str, Any]) -> float:
        """Return how far past its window an event may still come (m).

        The plan's margin, or what the encoder's per-run slip bias may add up to since the last
        landmark seen (3 sd), whichever is more.
        """
        run = (self.encoder or 0.0) - self.landmark_encoder
        return max(float(u.get('margin', 0.5)),
                   3.0 * self.belief.settings.slip_sd * max(run, 0.0))

    def _overdue(self, f: _Frame) -> str:
        if f.watch is None:
            return ''
        u = f.watch.until
        win = u.get('window')
        if isinstance(win, (list, tuple)) and len(win) == 2 and win[1] is not None:
            margin = self._margin(u)
            if self.position > float(win[1]) + margin:
                return (f'passed {float(win[1]) + margin:.2f} m along the route (the end of '
                        f'the window {float(win[0]):.2f}..{float(win[1]):.2f} m) without '
                        f'{_event_name(f.watch)}')
        upper = f.loop.upper
        if upper is not None and self.t0 is not None:
            slack = float(u.get('time_slack', 1.5))
            if self.now - self.t0 > slack * float(upper) + 10.0:
                return (f'the loop ran past {slack:g} x its upper time {float(upper):.1f} s '
                        f'without {_event_name(f.watch)}')
        return ''

    def _contingency(self, k: int, reason: str) -> None:
        f = self.stack[k]
        del self.stack[k:]
        self.log(f'contingency: {reason}')
        self.events.append({'kind': 'contingency', 'reason': reason, 'position': self.position})
        body = list(f.loop.contingency) or [Instruction('stop'),
                                            Instruction('fail', {'reason': reason})]
        if not any(isinstance(x, Instruction) and x.op == 'fail' for x in body):
            body.append(Instruction('fail', {'reason': reason}))
        self.stack.append(_Frame(body, f.loop, contingency=True))
        self._fail_reason = reason

    # --- events --------------------------------------------------------------------------
    def _event_seen(self, f: _Frame) -> bool:
        w = f.watch
        if w.seen:
            return True
        ev = w.until.get('event')
        if ev == 'position':
            w.seen = self.position >= float(w.until.get('at', 0.0))
        elif ev == 'goal':
            w.seen = self._at_goal(float(w.until.get('distance', 0.0)))
        elif ev == 'far_wall':
            w.seen = self._unconfirmed_far_wall(w)
        elif ev == 'opening' and self._through_door():
            # steered into the map's door before a look abeam could see it: being in its
            # gap untouched is the door found
            w.seen = True
            w.detail.update({'through_door': True, 'position': self.position})
            self.log(f'through the door at {self.position:.2f} m: taken as seen')
        return w.seen

    def _goal_before_landmark(self) -> bool:
        """End the route at the goal when the robot gets there before the far wall it awaits.

        Only where the goal's place is known (no group it lies in is still to be placed), no
        landmark is left on the way, and the wall lies beyond what the sonar surely reads
        from the goal (``no_echo_margin`` inside D_max): a goal that near the edge of the
        reach (second_left's lab, 2.5 m before its corridor's end) comes before the wall is
        read, or as it is, and a reading a little late came past it. Where the wall reads
        from the goal, a goal reached without it says the belief is ahead: the loop goes on.
        """
        if not self.segments or not any(
                f.watch is not None and not f.contingency and not f.watch.seen
                and f.watch.until.get('event') == 'far_wall' for f in self.stack[1:]):
            return False
        if any((self.segments[j].get('landmark') or {}).get('kind') in ('opening', 'far_wall')
               for j in range(self.segment + 1, len(self.segments))):
            return False
        g = self._nominal_goal()
        if any(grp.contains(g) and grp.name not in self.amounts for grp in self.map.uncertain):
            return False
        if not self._at_goal(0.05):
            return False
        wall, creep = self._goal_wall()
        if wall <= self.lim.d_max - self.belief.settings.no_echo_margin:
            return False        # the wall reads from the goal: not read, the robot is short
        self.log(f'at the goal before the far wall ({self.position:.2f} m): the route ends here'
                 + (f'; creep on up to {creep:.2f} m for the wall ({wall:.2f} m from the goal)'
                    if creep else ''))
        self.events.append({'kind': 'goal_before_far_wall', 'position': self.position,
                            'wall': round(wall, 3) if math.isfinite(wall) else None,
                            'creep': creep})
        args = {'tolerance': 0.05}
        if creep:
            args.update({'wall': wall, 'creep': creep})
        self._end_at_goal(args)
        return True

    def _end_at_goal(self, args: Dict[str, Any]) -> None:
        """Drop what the plan had left: the program ends with the 'goal' op (``args``) here."""
        self.stack = [_Frame([Instruction('goal', args)])]

    def _goal_wall(self) -> Tuple[float, float]:
        """Return the wall ahead of the goal (m from it, inf: none) and how far to creep for it.

        A wall the sonar reaches from a little past the goal, not from the goal itself (within
        ``no_echo_margin`` of D_max), places the stop along the way better than the counters
        do: at the goal by the belief with no reading of it, the robot creeps on until the
        wall reads the goal's distance, at most ``goal_creep`` (0: no creep).
        """
        gx, gy = self.goal_point()
        lim = self.lim
        heading = self.path.at(self.path.project(gx, gy)[0])[2] if self.path else \
            self.belief.yaw
        wall = self.walls.fan(gx, gy, heading, lim.half_angle, 2.0 * lim.d_max, lim.rays)
        sure = lim.d_max - self.belief.settings.no_echo_margin
        creep = self.goal_creep if sure < wall and wall - self.goal_creep < lim.d_max - 0.05 \
            else 0.0
        return wall, creep

    def _through_door(self) -> bool:
        """Tell whether the belief is in the gap of the door the current course turns into."""
        door = self._door(self.segment)
        if door is None or self.segment not in self._rounded:
            return False
        centre, n = door
        return float(np.dot(np.array([self.belief.x, self.belief.y]) - centre, n)) > 0.05

    def _watch_reading(self, f: _Frame, value: float, r: Reading) -> None:
        w, u = f.watch, f.watch.until
        ev = u.get('event')
        if ev == 'opening':
            side = u.get('side', 'left')
            if abs(wrap(r.head - SIDE_HEAD.get(side, math.pi / 2))) > math.radians(20):
                return
            wall = float(u.get('wall_distance', 2.0))
            limit = min(wall + float(u.get('depth', 0.5)), self.lim.d_max - 0.05)
            is_open = value > limit
            # closed only where the side wall is about where the plan has it (a slant of
            # up to 20 deg): a cone that grazes a corridor's own walls is neither
            is_closed = value < min(limit - 0.1, wall / math.cos(math.radians(20)) + 0.2)
            pos = self._position_at(r.stamp)
            lo = self._count_from(u)
            if is_open and not w.open_now:
                w.open_now = True
                if lo is None or pos >= lo - self._margin(u) - 1.0:
                    w.count += 1
                    # the edge lies between the last closed look and this one
                    closed = w.detail.get('closed')
                    bracketed = closed is not None and pos - closed < 0.6
                    edge = 0.5 * (closed + pos) if bracketed else pos - 0.25
                    w.first_open = (r.stamp, pos)
                    if bracketed and w.count < int(u.get('n', 1)):
                        self._anchor_passing_opening(u, closed, pos)
                    if w.count >= int(u.get('n', 1)):
                        w.seen = True
                        w.detail = {'position': edge, 'stamp': r.stamp, 'head': r.head,
                                    'bracketed': bracketed, 'look': pos, 'closed': closed}
            elif is_closed:
                w.open_now = False
                w.detail['closed'] = pos
        elif ev == 'far_wall':
            if abs(wrap(r.head)) > math.radians(20):
                return
            first = w.detail.get('candidate')
            if first is not None and first.away is not None and \
                    abs(wrap(r.head - first.away)) < math.radians(3):
                self._far_wall_away_look(w, first, value, r)
                return
            if value <= float(u.get('distance', 1.0)):
                # the far wall, not a side wall met at a slant: where the landmark may be
                v = self.belief.pose_at(r.stamp)
                d = v[2] + r.head
                hit = (v[0] + value * math.cos(d), v[1] + value * math.sin(d))
                if self.map.uncertain and self._group_at(hit) is None and \
                        not self._on_landmark_wall(hit):
                    return
                pos = self._position_at(r.stamp)
                if self._slanted_side_wall(v, r.head, value):
                    # a wall across the way comes nearer as fast as the robot drives; a side
                    # wall met at a slant does not: a second look, further on, must agree. Driven
                    # by the counters: a reading that moved the belief between them moved no
                    # wall. Met at a slant along its cone's edge, a side wall comes nearer as
                    # fast too: then the second look turns away from it (_far_wall_candidate)
                    if first is None or self.odometer - first.odometer < FAR_WALL_CONFIRM:
                        if first is None:
                            w.detail['candidate'] = self._far_wall_candidate(v, r.head, value)
                            self._far_wall_at_goal(w.detail['candidate'], r.head,
                                                   r.stamp)
                        return
                    moved = self.odometer - first.odometer
                    if abs((first.range - value) - moved) > 0.05 + 0.3 * moved:
                        w.detail['candidate'] = self._far_wall_candidate(v, r.head, value)
                        return
                    if first.away is not None:
                        return                  # the look turned away decides
                w.seen = True
                w.detail = {'position': pos, 'range': value, 'head': r.head, 'stamp': r.stamp}

    def _far_wall_at_goal(self, first: _FarWallCandidate, head: float, stamp: float) -> bool:
        """End the route at a far-wall look that, taken as the wall, puts the robot past the goal.

        Where the goal lies just before a far wall at the edge of the sonar's reach (the
        creep's geometry, ``_goal_wall``), a look a side wall may have given waits for its
        confirming look while the robot drives on past the goal. Read at the goal's distance
        from the wall or nearer, it is taken as the wall when that is the likelier of the
        two: the belief behind along the beam by fewer of its sds than the heading must be
        off, in sds, for a side wall to give it. The belief then moves along the beam and the
        robot stops at the goal.
        """
        if not self.segments or not first.errors:
            return False
        wall, creep = self._goal_wall()
        if not creep or first.range > wall + 0.02:
            return False
        v, lim = self.belief.pose_at(stamp), self.lim
        d = v[2] + head
        expected = self.walls.fan(v[0], v[1], d, lim.half_angle, 2.0 * lim.d_max, lim.rays)
        u = np.array([math.cos(d), math.sin(d)])
        behind = expected - first.range
        if not math.isfinite(expected) or behind < 0.0:
            return False
        slant = min(abs(e) for e in first.errors) / max(self.belief.sd()[2], 1e-6)
        if behind / max(self.belief.sd_along(u), 1e-6) >= slant:
            return False
        self.belief.shift(behind * u[0], behind * u[1])
        self._update_position()
        self.events.append({'kind': 'far_wall_at_goal', 'position': self.position,
                            'range': round(first.range, 3), 'moved': round(behind, 3)})
        self.log(f'far wall look at {first.range:.2f} m, the goal {wall:.2f} m from it: '
                 f'belief moved {behind:+.2f} m along the beam, stop at the goal')
        # at the goal along the beam; what the belief has left is across it, which driving
        # on does not mend (and with the drive off for a look, would end the run short):
        # stop here, and the program's end weighs that offset against goal_tolerance
        self._end_at_goal({'tolerance': max(0.05, self._goal_off() + 0.01)})
        self.block = None
        return True

    def _far_wall_candidate(self, v, head: float, value: float) -> _FarWallCandidate:
        """Return a far-wall look a side wall may have given, and how to decide it.

        ``errors`` are the heading errors at which a side wall gives the reading; ``away`` a
        head turned 12 or 18 deg off (None: none) from which, at each of those errors, the
        side wall reads well apart from ``value`` while a far wall across the way still
        reads about it (its cone's nearest ray meets it near square).
        """
        errors = self._side_wall_offsets(v, head, value)
        walls, lim = self._side_walls(), self.lim
        away = None
        for turn in (FAR_WALL_AWAY, -FAR_WALL_AWAY, 1.5 * FAR_WALL_AWAY, -1.5 * FAR_WALL_AWAY):
            h = wrap(head + turn)
            if abs(h) >= math.radians(20):
                continue
            if all(abs(walls.fan(v[0], v[1], v[2] + h + e, lim.half_angle, lim.d_max,
                                 lim.rays) - value) > 0.3 for e in errors):
                away = h
                break
        return _FarWallCandidate(value, self.odometer, away, errors)

    def _far_wall_away_look(self, w: _Watch, first: _FarWallCandidate, value: float,
                            r: Reading) -> None:
        """Decide a far-wall candidate by the look turned away: the nearer explanation wins."""
        moved = self.odometer - first.odometer
        expect = first.range - moved
        v, lim = self.belief.pose_at(r.stamp), self.lim
        far = abs(value - expect) if math.isfinite(value) else math.inf
        walls = self._side_walls()
        side = min((abs(walls.fan(v[0], v[1], v[2] + r.head + e, lim.half_angle, lim.d_max,
                                  lim.rays) - value)
                    if math.isfinite(value) else 0.0 for e in first.errors), default=math.inf)
        if far <= 0.05 + 0.03 * expect + 0.3 * moved and far < side:
            w.seen = True
            w.detail = {'position': self._position_at(r.stamp), 'range': value,
                        'head': r.head, 'stamp': r.stamp}
            return
        del w.detail['candidate']       # a side wall met at a slant: look on
        self.log(f'far wall candidate ({first.range:.2f} m) not seen turned away '
                 f'({value:.2f} m): a side wall at a slant')

    def _unconfirmed_far_wall(self, w: _Watch) -> bool:
        """Take a far wall still awaiting its confirming look once its window is past.

        The map bounds where the wall may be: past them it must be the wall that was read
        (within the last metre), not a side wall met at a slant.
        """
        first = w.detail.get('candidate')
        hi = _window(w.until)[1]
        if first is None or hi is None or self.position <= hi + self._margin(w.until):
            return False
        moved = self.odometer - first.odometer
        if moved > 1.0:
            return False
        w.detail = {'position': self.position, 'range': max(first.range - moved, 0.0)}
        self.log(f'far wall at the end of its window, taken unconfirmed ({first.range:.2f} m '
                 f'{moved:.2f} m ago)')
        return True

    def _slanted_side_wall(self, v, head: float, value: float) -> bool:
        """Tell whether a side wall could give a reading ahead of ``value``.

        That is a wall the map is sure of, other than the segment's landmark wall, read from
        a heading a little off the belief's: the followed wall met at a slant when the
        heading has drifted.
        """
        return bool(self._side_wall_offsets(v, head, value))

    def _side_walls(self) -> WallSet:
        """Return the walls a look ahead may meet at a slant: those the map is sure of.

        Those of no uncertain group; and where the route's goal lies before the far wall at
        the edge of the sonar's reach (the robot creeps to it, ``_goal_wall``), those of the
        groups a landmark placed too: there a far wall taken early ends the search before
        the goal, and the corridor the robot turned into, placed by its opening, explains
        such echoes (its side wall met at a slant).
        """
        placed = self.segments and self._goal_wall()[1] > 0
        key = tuple(sorted(self.amounts.items())) if placed else None
        if self._certain_walls is None or self._certain_walls[0] != key:
            sure = [w for w in self.map.walls
                    if not any(all(g.contains(p) for p in w.points) and
                               (key is None or g.name not in self.amounts)
                               for g in self.map.uncertain)]
            self._certain_walls = (key, WallSet(replace(self.map, walls=tuple(sure)),
                                                self.amounts if placed else None))
        return self._certain_walls[1]

    def _side_wall_offsets(self, v, head: float, value: float) -> List[float]:
        """Return the heading errors (rad) at which a side wall reads ``value`` from ``v``."""
        seg = self.segments[self.segment] if self.segments else {}
        landmark = ((seg.get('landmark') or {}).get('wall') or {}).get('id')
        walls, lim = self._side_walls(), self.lim
        # met at a slant the range changes fast with the heading (0.5 m a degree at 2.5 m
        # and 20 deg): a fine sweep over what the heading may be off by, at most 20 deg
        reach = min(max(math.radians(10.0), 3.0 * self.belief.sd()[2]), math.radians(20.0))
        found = []
        for d in np.linspace(-reach, reach, 2 * int(math.ceil(reach / math.radians(1.0))) + 1):
            direction = v[2] + head + d
            r = walls.fan(v[0], v[1], direction, lim.half_angle, lim.d_max, lim.rays)
            if abs(r - value) < 0.2 and walls.hit_wall(v[0], v[1], direction, lim.half_angle,
                                                       lim.d_max, lim.rays) != landmark:
                found.append(float(d))
        return found

    def _on_landmark_wall(self, hit: Tuple[float, float], tol: float = 1.0) -> bool:
        """Tell whether ``hit`` lies on the segment's landmark wall (a far wall the map knows)."""
        seg = self.segments[self.segment] if self.segments else {}
        g = ((seg.get('landmark') or {}).get('wall') or {}).get('geometry') or []
        for (ax, ay), (bx, by) in zip(g, g[1:]):
            dx, dy = bx - ax, by - ay
            n2 = dx * dx + dy * dy
            t = 0.0 if n2 < 1e-12 else \
                max(0.0, min(1.0, ((hit[0] - ax) * dx + (hit[1] - ay) * dy) / n2))
            if math.hypot(hit[0] - ax - t * dx, hit[1] - ay - t * dy) <= tol:
                return True
        return False

    def _count_from(self, u: Dict[str, Any]) -> Optional[float]:
        """Return where openings start to count: the event's window or an earlier opening's."""
        lo = _window(u)[0]
        if lo is None:
            return None
        seg = self.segments[self.segment] if self.segments else {}
        side = u.get('side', 'left')
        base = self.seg_start[self.segment] if self.seg_start else 0.0
        for o in ((seg.get('landmark') or {}).get('openings') or []):
            if o.get('side', side) == side and int(o.get('n', 0)) < int(u.get('n', 1)):
                b = o.get('bounds') or [o.get('distance', 0.0)] * 2
                lo = min(lo, base + float(b[0]) - float(o.get('width', 0.0)) / 2.0)
        return lo

    def _openings_passed(self, u: Dict[str, Any]) -> int:
        """Count the openings on the side that the route puts behind the robot already."""
        seg = self.segments[self.segment] if self.segments else {}
        side = u.get('side', 'left')
        ops = ((seg.get('landmark') or {}).get('openings')
               or (seg.get('openings') or {}).get(side) or [])
        base = self.seg_start[self.segment] if self.seg_start else 0.0
        n = 0
        for o in ops:
            if o.get('side', side) != side or int(o.get('n', 0)) >= int(u.get('n', 1)):
                continue
            hi = (o.get('bounds') or [o.get('distance', 0.0)] * 2)[1]
            if base + float(hi) + 0.5 < self.position:
                n += 1
        return n

    def _on_event(self, f: _Frame) -> None:
        w = f.watch
        ev = w.until.get('event')
        self.seen_events.add(_event_key(w.until))
        if ev in ('opening', 'far_wall'):
            self.landmark_encoder = self.encoder or 0.0
        self.events.append({'kind': ev, **w.detail, 'position_now': self.position})
        if ev == 'opening' and not w.detail.get('through_door'):
            self._anchor_opening(w)
        elif ev == 'far_wall' and 'range' in w.detail:
            self._anchor_wall(float(w.detail['range']), w.detail.get('head'),
                              w.detail.get('stamp'))

    def _anchor_opening(self, w: _Watch) -> None:
        """Landmark seen: move the rest of the route by how far it lies from the plan (2.6.1)."""
        u = w.until
        side = u.get('side', 'left')
        head = SIDE_HEAD.get(side, math.pi / 2)
        path = self.path
        lo, hi = _window(u)
        base = path.start
        seen_s = (w.detail['position'] - base) / self.path_scale
        _, off = path.project(self.belief.x, self.belief.y)
        limit = float(u.get('wall_distance', 2.0)) + float(u.get('depth', 0.5))
        nominal = self._nominal_open_start(path, off, head, limit, u)
        if nominal is None:
            self.log('opening seen where the map has none: route not moved')
            return
        delta = seen_s - nominal
        x0, y0, hd = path.at(nominal)
        dx, dy = delta * math.cos(hd), delta * math.sin(hd)
        centre = u.get('centre') or (x0 - off * math.sin(hd), y0 + off * math.cos(hd))
        group = None
        for g in self.map.uncertain:
            if g.contains(centre) or g.contains((x0 + 2.0 * math.cos(hd + head),
                                                 y0 + 2.0 * math.sin(hd + head))):
                group = g
                break
        if group is None:
            # no part of the map may lie elsewhere: the opening is where the map has it, and
            # the belief is what is off along the way (a guessed edge says too little)
            why = '' if w.detail.get('bracketed') else 'at a guessed edge'
            if not why:
                c = (w.detail['closed'] - base) / self.path_scale
                o = (w.detail['look'] - base) / self.path_scale
                # looks from a bend (the turn into a door begun) are not along the way
                if max(abs(wrap(path.at(c)[2] - hd)),
                       abs(wrap(path.at(o)[2] - hd))) >= math.radians(10):
                    why = 'from a bend'
                elif abs(wrap(self.belief.yaw - hd)) >= math.radians(15):
                    why = 'heading off the path'
            if not why:
                # the edge lies between the two looks, the belief's own doubt along the way
                # weighs where: the mean of that doubt cut to the bracket, not its middle
                sd = max(self.belief.sd_along(np.array([math.cos(hd), math.sin(hd)])), 1e-3)
                delta = _bracket_mean(c - nominal - EDGE_SLACK, o - nominal + EDGE_SLACK, sd)
                dx, dy = delta * math.cos(hd), delta * math.sin(hd)
                self.belief.shift(-dx, -dy)
                self._update_position()
                self.log(f'opening {side} seen {delta:+.2f} m from the plan: belief moved '
                         f'({-dx:+.2f}, {-dy:+.2f}) m')
            else:
                self.log(f'opening {side} seen {delta:+.2f} m from the plan {why}: nothing moved')
            self.events[-1].update({'moved': [0.0, 0.0], 'group': None})
            return
        self.offset = self.offset + np.array([dx, dy])
        self.anchored_segment = self.segment
        if group is not None:
            sx, sy = group.shift
            n2 = sx * sx + sy * sy
            a = (dx * sx + dy * sy) / n2 if n2 else 0.0
            self.amounts[group.name] = self.amounts.get(group.name, 0.0) + a
            # the edge lies between two looks (or is a guess): that is how well it is placed
            self.placement_sd[group.name] = 0.1 if w.detail.get('bracketed') else 0.25
            self.walls = WallSet(self.map, self.amounts)
        self.events[-1].update({'moved': [dx, dy], 'group': group.name if group else None})
        if not w.detail.get('bracketed'):
            self.log('the first look to the side was already open: the edge is a guess')
        moved = f', {group.name} = {self.amounts[group.name]:+.2f}' if group else ''
        self.log(f'opening {side} seen {delta:+.2f} m from the plan: route moved '
                 f'({dx:+.2f}, {dy:+.2f}) m{moved}')

    def _anchor_wall(self, reading: float, head: Optional[float] = None,
                     stamp: Optional[float] = None) -> None:
        """Move a wall seen ahead where the map has it elsewhere, and what moves with it.

        ``head`` and ``stamp``: the reading's (default: the head now, the belief now).
        """
        v = self.belief.state if stamp is None else self.belief.pose_at(stamp)
        direction = v[2] + (self.head_counter if head is None else head)
        c, sn = math.cos(direction), math.sin(direction)
        hit = (v[0] + reading * c, v[1] + reading * sn)
        group = self._group_at(hit)
        if group is None:
            # a wall the map is sure of: the belief is what is off, along the beam (a reading
            # at D_max's edge is no echo to the filter, so the event moves it); not where the
            # believed cone meets a wall's end or the landmark wall is not its nearest return:
            # the expected reading is then another wall's, or jumps with a degree of heading
            lim = self.lim
            expected = self.walls.fan(v[0], v[1], direction, lim.half_angle, 2.0 * lim.d_max,
                                      lim.rays)
            seg = self.segments[self.segment] if self.segments else {}
            landmark = ((seg.get('landmark') or {}).get('wall') or {}).get('id')
            wall = self.walls.hit_wall(v[0], v[1], direction, lim.half_angle, 2.0 * lim.d_max,
                                       lim.rays)
            if landmark and wall != landmark or \
                    self.walls.near_corner(v[0], v[1], direction, lim.half_angle,
                                           2.0 * lim.d_max, lim.rays) or \
                    self.belief.at_cone_edge(self.walls, v, direction - v[2], expected):
                self.log(f'wall ahead at {reading:.2f} m: the map has a wall end or another '
                         'wall there, belief not moved')
                return
            delta = expected - reading
            if math.isfinite(expected) and abs(delta) <= 1.0:
                self.belief.shift(delta * c, delta * sn)
                self._update_position()
                self.log(f'wall ahead {-delta:+.2f} m from the belief: belief moved')
            return
        # where the beam's line meets the group's walls as placed now (ahead or behind)
        best = None
        nominal = self.nominal_walls
        for e in range(len(self.walls.a)):
            a0, b0 = self.walls.a[e], self.walls.b[e]
            if not (group.contains(nominal.a[e]) or group.contains(nominal.b[e])):
                continue
            ex, ey = b0[0] - a0[0], b0[1] - a0[1]
            den = c * ey - sn * ex
            if abs(den) < 1e-9:
                continue
            t = ((a0[0] - v[0]) * ey - (a0[1] - v[1]) * ex) / den
            u = ((a0[0] - v[0]) * sn - (a0[1] - v[1]) * c) / den
            if -0.05 <= u <= 1.05 and (best is None or abs(t - reading) < abs(best - reading)):
                best = t
        if best is None:
            return
        delta = reading - best
        dx, dy = delta * c, delta * sn
        sx, sy = group.shift
        n2 = sx * sx + sy * sy
        if n2 < 1e-12 or abs(c * sx + sn * sy) < 0.5 * math.sqrt(n2):
            return      # a beam across the group's shift says nothing of where it lies
        a = (dx * sx + dy * sy) / n2
        lo, hi = group.range
        old = self.amounts.get(group.name, 0.0)
        a = min(max(old + a, lo), hi) - old         # the map bounds where the group may lie
        self.amounts[group.name] = old + a
        self.placement_sd[group.name] = min(self.placement_sd.get(group.name, 0.5), 0.15)
        self.walls = WallSet(self.map, self.amounts)
        self.offset = self.offset + np.array([a * sx, a * sy])
        self.anchored_segment = self.segment
        self.log(f'wall ahead {delta:+.2f} m from the plan: {group.name} = '
                 f'{self.amounts[group.name]:+.2f}')

    def _group_at(self, hit: Tuple[float, float]):
        """Return the uncertain group whose walls may lie at ``hit`` (None: none may)."""
        for g in self.map.uncertain:
            lo, hi = g.range
            if any(g.contains((hit[0] - a * g.shift[0], hit[1] - a * g.shift[1]))
                   for a in np.linspace(lo, hi, 21)):
                return g
        return None

    def _anchor_passing_opening(self, u: Dict[str, Any], closed: float, opened: float) -> None:
        """Place the belief along the way by an opening counted before the awaited one (2.6.1).

        Its edge lies between the last closed look and the first open one. Where the map has
        one such edge near, on a part of the map that cannot lie elsewhere, the belief is off
        along the way by at least the gap between that bracket and the map's edge: it moves by
        that much, no more (the plan's looks are a few decimetres apart).
        """
        path = self.path
        if path is None or not self.passing_openings:
            return
        s_now, off = path.project(self.belief.x, self.belief.y)
        hd = path.at(s_now)[2]
        if abs(wrap(self.belief.yaw - hd)) > math.radians(15):
            return
        side = u.get('side', 'left')
        head = SIDE_HEAD.get(side, math.pi / 2)
        limit = float(u.get('wall_distance', 2.0)) + float(u.get('depth', 0.5))
        base = path.start
        c, o = (closed - base) / self.path_scale, (opened - base) / self.path_scale
        t = np.array([math.cos(hd), math.sin(hd)])
        gate = float(np.clip(3.0 * self.belief.sd_along(t), 0.3, 1.0))
        first = max(c - gate, 0.0)
        # edges: where a closed look turns open (a stretch open from the first look is none)
        edges = [r0 for r0, _ in self._open_runs(self.walls, path, off, head, limit, first,
                                                 o + gate) if r0 > first]
        if len(edges) != 1:
            return                      # none, or more than one: which one is not known
        nominal = edges[0]
        x0, y0, h0 = path.at(nominal)
        centre = (x0 + 1.0 * math.cos(h0 + head), y0 + 1.0 * math.sin(h0 + head))
        if any(g.contains(centre) for g in self.map.uncertain):
            return                      # a part that may lie elsewhere: no landmark
        # the belief is off by e with c - nominal <= e <= o - nominal: the least such move
        lo, hi = c - nominal, o - nominal
        e = lo if lo > 0 else hi if hi < 0 else 0.0
        if e == 0.0:
            return
        d = e * self.path_scale
        self.belief.shift(-d * t[0], -d * t[1])
        self._update_position()
        self.events.append({'kind': 'opening_passed', 'side': side, 'moved': -d,
                            'position': self.position})
        self.log(f'opening {side} passed {e:+.2f} m from the map: belief moved {-d:+.2f} m '
                 'along the way')

    def _open_runs(self, walls: WallSet, path: Polyline, off: float, head: float,
                   limit: float, a: float, b: float) -> List[Tuple[float, float]]:
        """Return the stretches of ``path`` from ``a`` to ``b`` where a look reads open.

        The look at ``head`` from the path offset by ``off``, every 0.02 m, reads open beyond
        ``limit`` (or nothing) on ``walls``; a stretch open at ``a`` starts at ``a``.
        """
        runs, start = [], None
        for s in np.arange(a, b, 0.02):
            x, y, hd = path.at(s)
            x, y = x - off * math.sin(hd), y + off * math.cos(hd)
            r = walls.fan(x, y, hd + head, self.lim.half_angle, self.lim.d_max, self.lim.rays)
            is_open = r > min(limit, self.lim.d_max - 0.05)
            if is_open and start is None:
                start = float(s)
            elif not is_open and start is not None:
                runs.append((start, float(s)))
                start = None
        if start is not None:
            runs.append((start, b))
        return runs

    def _nominal_open_start(self, path: Polyline, off: float, head: float, limit: float,
                            u: Dict[str, Any]) -> Optional[float]:
        """Where, on the map, a look to the side from this offset first reads open."""
        lo, hi = _window(u)
        base = path.start
        a = (lo - base if lo is not None else 0.0) - 2.0
        b = (hi - base if hi is not None else path.length) + 2.0
        target = u.get('distance')
        walls = self.walls if not self.amounts else self.nominal_walls
        runs = self._open_runs(walls, path, off, head, limit, max(a, 0.0), b)
        if not runs:
            return None
        ref = (float(target) - base) if target is not None else 0.5 * (a + b)
        best = min(runs, key=lambda rn: 0.0 if rn[0] <= ref <= rn[1] else
                   min(abs(ref - rn[0]), abs(ref - rn[1])))
        return best[0]

    # --- instructions --------------------------------------------------------------------
    def _start(self, ins: Instruction) -> None:
        a, op, lim = ins.args, ins.op, self.lim
        if op == 'set_speed':
            self.speed = min(abs(float(a['speed'])), lim.speeds[-1])
            if self.drive_on:
                self.robot.command(drive=self.speed)
        elif op == 'set_drive':
            self._drive(bool(a['on']))
        elif op == 'stop':
            was = self.speed if self.drive_on else 0.0
            self._drive(False)
            coast = was / max(lim.coast_deceleration, 1e-3) * 1.3 + 0.1
            self.block = {'kind': 'wait', 'until': self.now + coast}
        elif op == 'set_head':
            self._head(_angle(a['angle']))
        elif op == 'set_head_speed':
            pass                # the head always turns at its full rate here (18 deg/s)
        elif op == 'set_steering':
            self._steer(_angle(a['angle']))
        elif op == 'home_steering':
            self._drive(False)
            # the wheel goes to its left stop once the robot has coasted to rest
            self.block = {'kind': 'homing', 'phase': -1, 'since': self.now}
        elif op == 'measure_distance':
            if 'head' in a:
                self._head(_angle(a['head']))
            self.block = {'kind': 'measure', 'phase': 0, 'since': self.now}
        elif op == 'steering_correction':
            self._correct(a.get('lookahead'))
        elif op == 'wait':
            if 'seconds' in a:
                self.block = {'kind': 'wait', 'until': self.now + float(a['seconds'])}
            elif 'position' in a:
                # a loop's body carries its first iteration's positions: iteration k is
                # k x every further along the route (robot_domain.md)
                f = self.stack[-1] if self.stack else None
                shift = f.iterations * f.loop.every if f and f.loop is not None and \
                    f.loop.every and not f.contingency else 0.0
                self.block = {'kind': 'position', 'at': float(a['position']) + shift,
                              'since': self.now}
            else:
                self.block = {'kind': 'travel', 'until': self.encoder + float(a['distance']),
                              'since': self.now, 'course': bool(a.get('course'))}
        elif op == 'follow':
            k = int(a['segment'])
            self._follow(k)
        elif op == 'stop_near_wall':
            self._head(_angle(a.get('head', 0.0)))
            self.block = {'kind': 'stop_near_wall', 'phase': 0, 'since': self.now,
                          'distance': float(a['distance']), 'max': a.get('max'),
                          'head': _angle(a.get('head', 0.0)), 'check': a.get('check'),
                          'every': float(a.get('every', 1.0)),
                          'checked_at': self.encoder or 0.0, 'checking': False}
        elif op == 'turn':
            if 'speed' in a:
                self.speed = min(abs(float(a['speed'])), lim.speeds[-1])
            if not self.drive_on:           # a turn is driven: at a speed a turn allows
                self.speed = min(self.speed, lim.speeds[1])
                self._drive(True)
            self.block = {'kind': 'turn', 'phase': 0, 'since': self.now,
                          'until': (self.encoder or 0.0) + max(float(a.get('after', 0.0)), 0.0),
                          'yaw': a.get('yaw'), 'angle': a.get('angle')}
        elif op == 'goal':
            self.block = {'kind': 'goal', 'since': self.now,
                          'tolerance': float(a.get('tolerance', 0.05)),
                          'wall': a.get('wall'), 'creep': float(a.get('creep', 0.0))}
        elif op == 'scan':
            lo, hi = _angle(a['from']), _angle(a['to'])
            step = abs(float(a.get('step', math.radians(30)))) or math.radians(30)
            n = max(int(math.floor(abs(hi - lo) / step + 1e-9)) + 1, 1)
            angles = [lo + math.copysign(step, hi - lo) * k for k in range(n)]
            head = self.head_target if self.head_target is not None else 0.0
            if abs(wrap(angles[-1] - head)) < abs(wrap(angles[0] - head)):
                # the same looks from the end the head is at: no swing back before the first
                # (after a drive the first look is abeam, where the side wall echoes)
                angles.reverse()
            self.block = {'kind': 'scan', 'angles': angles, 'k': 0, 'phase': 0,
                          'since': self.now, 'readings': []}
        elif op == 'fail':
            self._finish('plan_failed', str(a['reason']))
        elif op == 'relocate':          # the executor's own: match a stop's looks together
            self._relocate()
        elif op == 'resume':            # the executor's own: back to the op a check cut short
            self.block = a['block']         # (a travel's stall clock starts again itself)
        elif op == 'door_edge':         # the executor's own: creep on until the jamb is seen
            p, u = self._turn_start[self.segment]
            bearing = math.atan2(u[1], u[0]) + _angle(a['head'])
            self._head(wrap(bearing - self.belief.yaw))
            # after a long run the belief may be well ahead of the robot: creep on past the
            # turn's start by its doubt along the way (3 sd, at most door_creep) if need be
            extra = float(np.clip(3.0 * self.belief.sd_along(u) - 0.3, 0.0, self.door_creep))
            self.block = {'kind': 'door_edge', 'phase': 1, 'since': self.now,
                          'head': _angle(a['head']), 'bearing': bearing, 'p': p, 'u': u,
                          'speed': self.speed, 'closed': None, 'extra': extra,
                          'until': (self.encoder or 0.0) + self.door_lead + 0.5 + extra}
            self.speed = self.lim.speeds[0]

    def _blocked_done(self) -> bool:
        b, now = self.block, self.now
        kind = b['kind']
        if self.outcome is not None:
            return True
        if kind == 'wait':
            return now >= b['until'] - 1e-9
        if kind == 'travel':
            if self.encoder >= b['until'] - 1e-9:
                return True
            if b.get('course') and self.segments and \
                    self.segment == len(self.segments) - 1 and self._at_goal(0.05):
                return True                 # a course onto the goal ends at the goal
            if not self.drive_on or self.speed <= 0:
                return True
            # progress check: the time the rest of the travel needs at the set speed, measured
            # from the last time the encoder was seen to move (a stalled wheel stops it).
            # Only time the travel was stepped through counts: after a gap (a stop's looks
            # cut it short, or the executor was busy matching looks while the simulator ran
            # on and the next counters came much later) the clock starts again
            last, b['stepped_at'] = b.get('stepped_at'), now
            if last is None or now - last > TRAVEL_GAP or \
                    self.encoder > b['moved_enc'] + 1e-3:
                b['moved_enc'], b['moved_at'] = self.encoder, now
            expected = (b['until'] - self.encoder) / max(self.speed, 1e-3)
            if now - b['moved_at'] > min(3.0 * expected + 20.0, 30.0):
                self._finish('plan_failed', 'the drive is on but the encoder does not count')
                return True
            return False
        if kind == 'position':
            return self.position >= b['at'] - 0.02 or not self.drive_on or self.speed <= 0
        if kind in ('measure', 'stop_near_wall', 'scan'):
            return self._measure_step(b)
        if kind == 'door_edge':
            return self._door_edge_step(b)
        if kind == 'homing':
            if b['phase'] == -1:
                if self.wheel_speed > 0.0 and now - b['since'] < 10.0:
                    return False
                self._steer(math.pi / 2, homing=True)
                b['phase'], b['since'] = 0, now
                return False
            if b['phase'] == 0:
                if self.steer_counter >= self.lim.steer_limit - 1e-3:
                    # the counter stops at the left stop before a wheel that lags it does: the
                    # pulses go on until the limit switch closes; give them time to
                    b['phase'], b['at_stop'] = 0.5, now
                elif now - b['since'] > 5.0:
                    return True
                return False
            if b['phase'] == 0.5:
                if now - b['at_stop'] < self.home_dwell:
                    return False
                b['phase'] = 1
                self.belief.homed()
                self._steer(0.0)
                return False
            return abs(self.steer_counter) < 1e-3 or now - b['since'] > 8.0
        if kind == 'turn':
            if b['phase'] == 0:
                if self.encoder < b['until'] - 1e-9 and self.drive_on:
                    return False
                b['phase'] = 1
                start_yaw = self.belief.yaw
                if self.segment + 1 < len(self.segments):
                    self._follow(self.segment + 1)
                if b['yaw'] is not None:
                    b['target'] = float(b['yaw'])
                elif b['angle'] is not None:
                    b['target'] = wrap(start_yaw + float(b['angle']))
                else:
                    b['target'] = (self.segments[self.segment].get('exit') or {}).get(
                        'yaw', start_yaw)
                b['limit'] = self.position + 3.0 + float(
                    self.segments[self.segment].get('max_length', 3.0))
                self._correct()
                return False
            if abs(wrap(self.belief.yaw - float(b['target']))) < math.radians(15):
                return True
            if self.position > b['limit'] or not self.drive_on:
                self._finish('plan_failed', 'the turn did not reach its heading '
                             f'{math.degrees(float(b["target"])):.0f} deg')
                return True
            return False
        if kind == 'goal' and b.get('creep_until') is not None:
            if b.get('wall_read') or self.odometer >= b['creep_until'] or not self.drive_on:
                crept = self.odometer - b['creep_from']
                self.log(f'crept {crept:.2f} m past the goal: '
                         + (f'the wall reads {b["wall_read"]:.2f} m' if b.get('wall_read')
                            else 'no wall read'))
                self.events.append({'kind': 'goal_creep', 'position': self.position,
                                    'crept': round(crept, 3), 'wall': b.get('wall_read'),
                                    'unseen': b.get('unseen', 0)})
                if not b.get('wall_read') and b.get('unseen', 0) >= CREEP_UNSEEN_LOOKS:
                    # the looks ahead all ran past where the map has the wall, well inside
                    # the sonar's reach: the robot is not before it (a belief gone wrong)
                    self._finish('plan_failed', f'no far wall ahead in {crept:.2f} m past the '
                                 'goal by the counters: not where the map has the goal')
                    return True
                # at the goal by the wall (or past it: the first look ahead came late), or
                # the creep spent past the goal by the counters: the robot stops here
                self._drive(False)
                b.update({'kind': 'wait', 'creep_until': None, 'wall': None,
                          'until': self.now + self.speed / max(self.lim.coast_deceleration,
                                                               1e-3) * 1.3})
                return False
            if self.now - b.get('pinged', -math.inf) > 0.3:
                b['pinged'] = self.now
                self.robot.ping()
            return False
        if kind == 'goal':
            if self._at_goal(b['tolerance']) and b.get('wall') is not None and \
                    not b.get('wall_read'):
                # the counters say the goal; the far wall does not read yet: on at SLOW,
                # looking ahead, until it reads the goal's distance (or the creep is spent)
                b['creep_until'] = self.odometer + b['creep']
                b['creep_from'] = self.odometer
                self._head(0.0)
                self.speed = self.lim.speeds[0]
                self._drive(True)
                return False
            if self._at_goal(b['tolerance']):
                self._drive(False)
                b['kind'] = 'wait'
                b['until'] = now + self.speed / max(self.lim.coast_deceleration, 1e-3) * 1.3
                return False
            if self.position > self.route_length + 2.0 or not self.drive_on:
                self._finish('plan_failed', 'the goal was not reached: '
                             f'{self.position:.2f} m along a route of '
                             f'{self.route_length:.2f} m')
                return True
            return False
        return True

    def _measure_step(self, b: Dict[str, Any]) -> bool:
        kind, now = b['kind'], self.now
        if kind == 'scan' and b['phase'] == 0:
            self._head(b['angles'][b['k']])
            b['phase'] = 1
        if b['phase'] in (0, 1) and kind != 'scan' or (kind == 'scan' and b['phase'] == 1):
            if abs(self.head_counter - self.head_target) < math.radians(0.5) \
                    or now >= self.head_due or now - b['since'] > 25.0:
                self.robot.ping()
                b['phase'] = 2
                b['pinged'] = now
                b['reading'] = None
            return False
        if b.get('reading') is None:
            if now - b['pinged'] > 1.0:     # a reading lost on the way: ask again
                b['phase'] = 1
            return False
        value = b['reading']
        if kind == 'measure':
            return True
        if kind == 'scan':
            b['readings'].append(value)
            b['k'] += 1
            if b['k'] >= len(b['angles']) or self._scan_ends_before_door():
                return True
            b['phase'] = 0
            return False
        # stop_near_wall: keep looking until the wall is within the distance; with
        # ``check``, a look at the followed wall every ``every`` m keeps the course
        if b['checking']:
            b['checking'] = False
            self._correct()
            self._head(b['head'])
            b['phase'], b['since'] = 1, now
            return False
        if b.get('check') is not None and value > b['distance'] + 0.5 and \
                self.encoder - b['checked_at'] >= b['every']:
            b['checking'], b['checked_at'] = True, self.encoder
            self._head(_angle(b['check']))
            b['phase'], b['since'] = 1, now
            return False
        if value <= b['distance']:
            self._drive(False)
            self.events.append({'kind': 'wall_near', 'range': value,
                                'position': self.position})
            self._anchor_wall(value)
            return True
        mx = b.get('max')
        if mx is not None and self.position > float(mx):
            self._finish('plan_failed', f'no wall within {b["distance"]:.2f} m by '
                         f'{float(mx):.2f} m along the route')
            return True
        self.robot.ping()
        b['pinged'] = now
        b['reading'] = None
        return False

    # --- the check before a door --------------------------------------------------------
    def _door_check_due(self) -> bool:
        """Tell whether the robot is ``door_lead`` before the start of its turn into the door."""
        k = self.segment
        if not self.door_check or k not in self._turn_start or k in self._door_checked or \
                not self.drive_on or self.outcome is not None:
            return False
        if self.block is not None and self.block['kind'] in ('homing', 'turn', 'goal',
                                                             'stop_near_wall'):
            return False
        p, u = self._turn_start[k]
        ahead = float(np.dot(np.subtract((self.belief.x, self.belief.y), p), u))
        coast = self._coast_ahead()
        if ahead > 0.2:                 # well past it (a landmark moved the course): no check
            self._door_checked.add(k)
            return False
        return ahead >= -(self.door_lead + coast + 0.02)

    def _start_door_check(self) -> None:
        """Stop before the turn into the door, home, look at its wall, find its jamb (2.6.1).

        The turn into a 1 m gap leaves the body 0.27 m either side: heading, place along the
        way and the steering's offset must be right. Stopped ``door_lead`` before the turn,
        the wheel is homed (its lost pulses and the belief's guess of them both reset, 2.2.1);
        two looks at the door's wall behind the gap, at different angles, give the distance
        and the heading; a creep with a look forward of abeam finds the near jamb, the place
        along the way. Then the plan goes on where the check cut it short.
        """
        k = self.segment
        self._door_checked.add(k)
        looks, edge = self._door_looks(k)
        self._stop_and_look(looks, ('position', 'travel'),
                            [Instruction('door_edge', {'head': edge})] if edge is not None
                            else [])
        self.events.append({'kind': 'door_check', 'position': self.position,
                            'looks': [round(math.degrees(h), 1) for h in looks],
                            'jamb_look': None if edge is None else round(math.degrees(edge), 1)})
        heads = looks[:1] + looks + ([edge] if edge is not None else [])
        self.log(f'door check at {self.position:.2f} m: home, look at '
                 f'{[round(math.degrees(h)) for h in heads]}')

    def _stop_and_look(self, looks: List[float], resumable: Tuple[str, ...],
                       then: Sequence[Instruction] = (), doubt: bool = True,
                       relocate: bool = False, home: bool = True) -> None:
        """Cut the plan short: stop, home, widen the heading's doubt, look, then go on.

        The head swings to the first look while the robot coasts and (if ``home``) the wheel
        homes; after the looks (matched together first if ``relocate``) and ``then``
        the plan resumes at the block it was in, if of a ``resumable`` kind (a look or scan
        cut short is dropped).
        """
        saved = self.block if self.block is not None and \
            self.block['kind'] in resumable else None
        nodes = [Instruction('set_head', {'angle': h}) for h in looks[:1]]
        nodes += [Instruction('stop')] + ([Instruction('home_steering')] if home else [])
        nodes += [Instruction('measure_distance', {'head': h}) for h in looks]
        nodes += [Instruction('relocate')] if relocate else []
        nodes += [Instruction('steering_correction'), *then,
                  Instruction('set_drive', {'on': True})]
        if saved is not None:
            nodes.append(Instruction('resume', {'block': saved}))
        self.block = None
        self.stack.append(_Frame(nodes, look=True, relooked=relocate))
        if doubt and self.door_doubt > 0:
            self.belief.doubt_heading(self.door_doubt)

    def _lost_stop_due(self) -> bool:
        """Tell whether the belief is lost, or its heading too doubtful, to drive on unlooked.

        The filter widens a belief that keeps disagreeing with the map (Belief.lost), but
        on the move each reading comes from another pose and a heading far off is not
        found again that way; stopped, the looks are matched together (relocate.py). A
        heading whose doubt grew past ``doubt_stop_heading_deg`` while no reading was taken
        for ``doubt_stop_unread`` (all left out at wall ends and door gaps) is stopped for
        the same way: nothing on the move will bring it back. So is a reading (not a stop's
        look) that turned the belief by ``jump_stop_deg`` or more: a heading that far off (a turn
        at FAST that lost a pulse or two) is likely off by more still, closing on a wall.
        So is the last stop's match that left a look unexplained (``_relocate``).
        """
        lost = self.belief.lost
        doubtful = bool(self.doubt_stop_heading_deg) and \
            self.odometer - self._read_at >= self.doubt_stop_unread and \
            self.belief.P[2, 2] > math.radians(self.doubt_stop_heading_deg) ** 2 and \
            not self._in_a_window()
        if self._jumped and self._in_a_window():
            self._jumped = False            # the loop's own looks there: as for the doubt
        recheck = self._recheck and not self._in_a_window()
        if lost <= self._lost_seen and not doubtful and not self._jumped and not recheck or \
                self.outcome is not None:
            return False
        if not self.relocate or any(f.look for f in self.stack) or \
                self.odometer - self._lost_stop_at < self.lost_stop_every:
            self._lost_seen = lost          # a stop is looking already, or was just made
            self._jumped = False
            return False
        if not self.drive_on or self.block is not None and \
                self.block['kind'] in ('homing', 'turn', 'stop_near_wall', 'door_edge'):
            return False                    # after the op that cannot be cut short
        return True

    def _in_a_window(self) -> bool:
        """Tell whether a loop awaits its landmark here, inside the window the plan gave it.

        There the loop's own looks are the search: a stop's looks in the middle of it would
        be taken for the landmark's edges, or make the loop miss them.
        """
        for f in self.stack:
            if f.watch is None or f.watch.seen:
                continue
            lo, hi = _window(f.watch.until)
            if lo is not None and self.position >= lo - 0.5 and \
                    (hi is None or self.position <= hi + self._margin(f.watch.until)):
                return True
        return False

    def _start_lost_stop(self) -> None:
        """Stop where the belief was lost, look where the map has walls, match the looks."""
        why = 'lost' if self.belief.lost > self._lost_seen else \
            'jump' if self._jumped else 'unexplained' if self._recheck else 'doubtful'
        self._lost_seen = self.belief.lost
        self._jumped = self._recheck = False
        b = self.belief
        heads = extra_looks(self.walls, (b.x, b.y, b.yaw), [], self._relocate_settings(),
                            count=5, head=self.head_target)
        if len(heads) < 3:
            if why != 'lost':               # no walls to look at here: ask again further on
                self._lost_stop_at = self.odometer
                self._recheck = why == 'unexplained'
            return
        self._lost_stop_at = self.odometer
        # homing costs the 33 pulses back from the left stop, and each may be lost: for a
        # doubtful heading, only where the wheel itself is doubtful by a step or more
        home = bool(why in ('lost', 'unexplained') or b.P[3, 3] >= self.lim.steer_step ** 2)
        self._stop_and_look(heads, ('position', 'travel', 'goal'), doubt=False, relocate=True,
                            home=home)
        sd = math.degrees(math.sqrt(b.P[2, 2]))
        self.events.append({'kind': 'lost', 'why': why, 'home': home, 'position': self.position,
                            'heading_sd': round(sd, 1),
                            'looks': [round(math.degrees(h), 1) for h in heads]})
        self.log(f'belief {why} at {self.position:.2f} m (heading sd {sd:.0f} deg): stop, '
                 f'look at {[round(math.degrees(h)) for h in heads]}')

    def _note_look(self, value: float, head: float, c: Correction) -> None:
        """Keep a reading taken at rest in a stop-and-look; one off the map adds looks.

        A look the filter gates out at a stop, or takes though it is ``relook_misfit`` off
        the map, says the belief is off by more than it allows for: more looks spread
        around, then all of them matched together (relocate.py), before the plan goes on.
        """
        f = self.stack[-1] if self.stack and self.stack[-1].look else None
        if f is None or self.drive_on or self.wheel_speed > 0.0:
            return
        f.looks.append(Look(head, value))
        if not self.relocate or f.relooked:
            return
        if math.isfinite(value) and math.isfinite(c.predicted):
            off = abs(value - c.predicted)
        else:       # no echo, or none expected: off if the other is well inside the reach
            off = math.inf if min(value, c.predicted) < self.lim.d_max - 0.3 else 0.0
        if c.reason != 'outside the gate' and not (c.used and off > self.relook_misfit):
            return                      # (a wall end or a cone edge says nothing of the pose)
        f.relooked = True
        b = self.belief
        heads = extra_looks(self.walls, (b.x, b.y, b.yaw), [k.head for k in f.looks],
                            self._relocate_settings(), head=head)
        # then a look where the stop had the head: the plan goes on once the head is back
        f.nodes = list(f.nodes[:f.i]) + \
            [Instruction('measure_distance', {'head': h}) for h in heads] + \
            [Instruction('relocate'), Instruction('measure_distance', {'head': head})] + \
            list(f.nodes[f.i:])
        self.log(f'a look at {math.degrees(head):.0f} deg is off the map: look at '
                 f'{[round(math.degrees(h)) for h in heads]} too')

    def _relocate_settings(self) -> RelocateSettings:
        lim = self.lim
        return RelocateSettings(half_angle=lim.half_angle, d_max=lim.d_max, rays=lim.rays)

    def _relocate(self) -> None:
        """Move the belief to the pose that fits the stop's looks best, if clearly better.

        A match that leaves a look unexplained, searched wide too, asks for another stop
        further on; ``unexplained_stops`` such stops in a row end the run ``plan_failed``.
        """
        f = self.stack[-1] if self.stack and self.stack[-1].look else None
        if f is None or len(f.looks) < 3:
            return
        b, s = self.belief, self._relocate_settings()
        pose, score, here = best_pose(self.walls, (b.x, b.y, b.yaw), f.looks, s)
        taken = here - score >= s.better
        wide, enough = False, len(f.looks) >= WIDE_LOOKS
        if score >= s.cap and enough:
            # a look still unexplained, the match taken or not: the pose may lie beyond the
            # search's reach (a heading lost by 30-40 deg in a turn carries the place half a
            # metre off as well); every heading's places searched, with enough looks that a
            # wrong pose cannot fit them all (four fit one 14 deg the wrong way at
            # second_left's corridor mouth)
            reach, step = math.radians(60.0), math.radians(5.0)
            w = replace(s, yaw_reach=reach, yaw_step=step,
                        yaws_kept=2 * int(round(reach / step)) + 1,     # every heading
                        xy_reach=0.9, xy_step=0.15, prior_yaw=math.radians(45.0), prior_xy=0.6)
            far_pose, far_score, far_here = best_pose(self.walls, (b.x, b.y, b.yaw), f.looks, w)
            if far_here - far_score >= s.better and far_score < s.cap:
                pose, score, here, taken, wide = far_pose, far_score, far_here, True, True
        unexplained = score >= s.cap and enough
        dx, dy, dyaw = pose[0] - b.x, pose[1] - b.y, wrap(pose[2] - b.yaw)
        self.events.append({'kind': 'relocated' if taken else 'relocation_kept',
                            'moved': [round(dx, 3), round(dy, 3)],
                            'turned': round(math.degrees(dyaw), 1),
                            'misfit': [round(here, 2), round(score, 2)],
                            'looks': len(f.looks), 'position': self.position,
                            'unexplained': unexplained})
        if taken:
            b.relocate(*pose)
            self._update_position()
        self.log(f'{len(f.looks)} looks matched{" (searched wide)" if wide else ""}: '
                 f'misfit {here:.1f} -> {score:.1f}, '
                 f'{"moved" if taken else "kept"} ({dx:+.2f}, {dy:+.2f}) m, '
                 f'{math.degrees(dyaw):+.1f} deg')
        self._unexplained = self._unexplained + 1 if unexplained else 0
        if not unexplained:
            return
        if self.unexplained_stops and self._unexplained >= self.unexplained_stops:
            # a claim of arrival on such a belief may be metres off: better to say so
            self._finish('plan_failed', f'lost: the looks of {self._unexplained} stops in a '
                         'row fit no pose near the belief')
        else:
            self._recheck = True            # a wrong pose that fits most looks: look again

    def _coast_ahead(self) -> float:
        """Return how far the robot rolls if the drive goes off now (m, the floor's rate)."""
        v = max(self.wheel_speed, 0.0)
        return v * v / (2.0 * max(self._floor_deceleration(), 1e-3))

    def _door_approach_due(self) -> bool:
        """Tell whether the turn into the door has come ``door_approach`` before its line."""
        if not self.door_approach or not self.drive_on or self.outcome is not None or \
                not self.segments:
            return False
        k = len(self.segments) - 2
        if self.segment < k or k in self._door_approached or k not in self._door_checked:
            return False
        if self.block is not None and self.block['kind'] in ('homing', 'turn',
                                                             'stop_near_wall', 'door_edge'):
            return False
        door = self._door(k)
        if door is None:
            return False
        centre, n = door
        coast = self._coast_ahead()
        before = float(np.dot(centre - (self.belief.x, self.belief.y), n))
        if before < 0.2:                # at the gap already: too late to look
            self._door_approached.add(k)
            return False
        return before <= self.door_approach + coast

    def _start_door_approach(self) -> None:
        """Stop in the turn before the door's line, home, look at the door's wall (2.6.1).

        The turn itself loses steering pulses and its wheel slips off its counter: 1.8 deg
        at the wheel is some 3 deg of heading over the arc, and a few of them carry the body
        onto a jamb. Stopped half a metre before the gap, the wheel is homed, and looks at
        the door's wall either side of the gap give the heading and the distance to the gap
        while there is still room to steer.
        """
        k = len(self.segments) - 2
        self._door_approached.add(k)
        looks = self._approach_looks(k)
        centre, n = self._door(k)
        before = float(np.dot(centre - (self.belief.x, self.belief.y), n))
        self._stop_and_look(looks, ('position', 'travel', 'goal'), doubt=bool(looks))
        self.events.append({'kind': 'door_approach', 'position': self.position,
                            'before': round(before, 3),
                            'pose': [round(self.belief.x, 3), round(self.belief.y, 3),
                                     round(self.belief.yaw, 4)],
                            'looks': [round(math.degrees(h), 1) for h in looks]})
        self.log(f'door approach at {self.position:.2f} m: home, look at '
                 f'{[round(math.degrees(h)) for h in looks]}')

    def _approach_looks(self, k: int) -> List[float]:
        """Return two looks at the door's wall from where the approach stops, apart.

        From the belief's pose after the coast: bearings whose cone meets the door's wall
        clear of its ends, one each side of the gap if the wall allows, else the two furthest
        apart on one side.
        """
        door = self._door(k)
        if door is None:
            return []
        b, lim = self.belief, self.lim
        coast = self._coast_ahead()
        x, y = b.x + coast * math.cos(b.yaw), b.y + coast * math.sin(b.yaw)
        centre, n = door
        t = np.array([-n[1], n[0]])
        sides: Dict[int, List[float]] = {-1: [], 1: []}
        for deg in range(-150, 155, 5):
            head = math.radians(deg)
            d = b.yaw + head
            r, hit = self.walls.fan_hit(x, y, d, lim.half_angle, 2.2, lim.rays)
            if hit is None or not self._on_door_wall(door, x, y, d) or \
                    b.at_cone_edge(self.walls, np.array([x, y, b.yaw, 0.0]), head, r):
                continue
            sides[1 if float(np.dot(np.subtract(hit, centre), t)) > 0 else -1].append(head)
        if sides[-1] and sides[1]:
            # the look of each side nearest square to the wall: the least grazing
            return [max(sides[-1], key=lambda h: math.cos(b.yaw + h - math.atan2(n[1], n[0]))),
                    max(sides[1], key=lambda h: math.cos(b.yaw + h - math.atan2(n[1], n[0])))]
        one = sides[-1] or sides[1]
        if len(one) >= 2 and abs(one[-1] - one[0]) >= math.radians(20):
            return [one[0], one[-1]]
        return one[:1]

    def _door_edge_step(self, b: Dict[str, Any]) -> bool:
        """Creep on, looking forward of abeam, until the near jamb: then place the belief.

        The look keeps its bearing while the course bends; the creep ends where the turn
        begins. The map says where, from the belief's pose, the look turns open; where it
        really does, the robot is: the belief moves along the way by the difference.
        """
        now, u = self.now, b['u']
        if b['phase'] == 1:
            if abs(self.head_counter - self.head_target) >= math.radians(0.5) and \
                    now - b['since'] < 25.0:
                return False
            self._drive(True)
            b['phase'] = 2
        ahead = float(np.dot(np.subtract((self.belief.x, self.belief.y), b['p']), u))
        done = (self.encoder or 0.0) >= b['until'] or ahead > 0.1 + b['extra']
        if b['phase'] == 2 and not done:
            # the look keeps its bearing while the course bends toward the turn
            self._head(wrap(b['bearing'] - self.belief.yaw))
            self.robot.ping()
            b['phase'], b['pinged'], b['reading'] = 3, now, None
            return False
        if b['phase'] == 3:
            if b.get('reading') is None:
                if now - b['pinged'] > 1.0:
                    b['phase'] = 2
                return done
            value, b['phase'] = b['reading'], 2
            closed = b['closed']
            if math.isfinite(value) and (closed is None or value < closed + 0.4):
                b['closed'] = value
            elif closed is not None:
                past = self.belief.pose_at(b.get('stamp', now))
                reach = 0.6 + b['extra']
                back = past[:2] - reach * u
                d = self._edge_offset(back, math.atan2(u[1], u[0]), b['head'], 2.0 * reach)
                if d is not None:
                    delta = d - reach       # the robot is this far on from where it believed
                    self.belief.shift(delta * u[0], delta * u[1])
                    self._update_position()
                    self.events.append({'kind': 'door_jamb', 'moved': delta,
                                        'position': self.position})
                    self.log(f'door jamb seen: belief moved {delta:+.2f} m along the way')
                done = True
        if done:
            self.speed = b['speed']
            if self.drive_on:
                self.robot.command(drive=self.speed)
            return True
        return False

    def _in_room(self) -> bool:
        """Tell whether the robot is on the goal's stretch, in the door it turned into or past."""
        k = self.segment
        if k != len(self.segments) - 1 or k - 1 not in self._turn_start:
            return False
        centre, n = self._door(k - 1)
        return float(np.dot(np.array([self.belief.x, self.belief.y]) - centre, n)) > 0.05

    def _last_stretch_unwatched(self) -> bool:
        """Tell whether the robot is on the goal's stretch (not a door's) with no event awaited.

        There the plan has no look left (a hallway's end wall seen, the goal short of it):
        the head rests ahead, and a look ahead at a wall across the way says nothing of the
        heading, which a wheel out of step turns 7 deg a metre per step.
        """
        k = self.segment
        if k != len(self.segments) - 1 or k - 1 in self._turn_start:
            return False
        return not any(f.watch is not None and not f.watch.seen for f in self.stack)

    def _room_look(self, encoder: float) -> None:
        """In the room (or on a last stretch awaiting nothing), look abeam at the nearer wall.

        The plan has no reading behind the door; the room's walls are the map's, so each
        look corrects the belief's place across the way and, one after another, its heading.
        Only while the robot drives on a stretch no look of the plan's is waiting on.
        """
        # the cheap checks first: this runs on every counters message
        if not self.room_look_every or not self.drive_on or self.outcome is not None or \
                self.block is None or \
                self.block['kind'] not in ('travel', 'goal', 'position', 'wait') or \
                self.block.get('creep_until') is not None:
            return                          # (a creep for the far wall looks ahead only)
        if self._room_looked_at is not None and \
                encoder - self._room_looked_at < self.room_look_every:
            return
        if not self._in_room() and not self._last_stretch_unwatched():
            return
        b, lim, walls = self.belief, self.lim, self.walls
        best = None
        for side in (math.pi / 2, -math.pi / 2):
            d = b.yaw + side
            r = walls.fan(b.x, b.y, d, lim.half_angle, lim.d_max, lim.rays)
            # a side wall met square enough, not the door's wall grazed from inside the gap
            if r < lim.d_max - 0.3 and (best is None or r < best[0]) and \
                    walls.incidence(b.x, b.y, d, lim.d_max) < math.radians(40) and \
                    not walls.near_corner(b.x, b.y, d, lim.half_angle, lim.d_max, lim.rays):
                best = (r, side)
        if best is None:
            return
        self._room_looked_at = encoder
        self._head(best[1])
        self.robot.ping()

    def _idle_ping(self, encoder: float) -> None:
        """Ping where the head already points, every ``idle_ping_every`` m it rests.

        Between the plan's looks the sonar is idle; a reading where the head rests costs no
        head time, brackets an opening's edge more closely and keeps the belief on the wall.
        Only where the map has a wall within reach there.
        """
        if not self.idle_ping_every or not self.drive_on or self.outcome is not None or \
                self.block is None or \
                self.block['kind'] not in ('travel', 'goal', 'position', 'wait'):
            return
        if abs(self.head_counter - self.head_target) > math.radians(0.5) or \
                self.now - self._idle_t < 0.3:
            return
        far = [f.watch for f in self.stack
               if f.watch is not None and f.watch.until.get('event') == 'far_wall']
        if far:
            # the far wall ends the goal's stretch where the plan's looks find it: a ping
            # between them would end it early, short of the goal; but a look that waits for
            # its confirming one gets it as soon as it is due, not at the plan's next look
            first = far[-1].detail.get('candidate')
            if first is not None and abs(wrap(self.head_counter)) < math.radians(20) and \
                    self.odometer - first.odometer >= FAR_WALL_CONFIRM:
                if first.away is not None and abs(wrap(self.head_target - first.away)) > 1e-3:
                    self._head(first.away)      # turn away from the side wall first
                    return
                self._idle_t = self.now
                self.robot.ping()
            return
        if self._idle_at is not None and encoder - self._idle_at < self.idle_ping_every:
            return
        b, lim = self.belief, self.lim
        if not self.walls.fan(b.x, b.y, b.yaw + self.head_counter, lim.half_angle, lim.d_max,
                              lim.rays) < lim.d_max - 0.3:
            return
        self._idle_at, self._idle_t = encoder, self.now
        self.robot.ping()

    def _scan_ends_before_door(self) -> bool:
        """Tell whether a scan must end: its loop's position is reached and a door turn is next.

        A scan takes seconds; driving on through it would carry the robot past the start of
        the turn into the door, which the door check must stop at.
        """
        if not self.door_check or self._door(self.segment + 1) is None:
            return False
        return any(f.watch is not None and f.watch.until.get('event') == 'position' and
                   self.position >= float(f.watch.until.get('at', 0.0)) for f in self.stack)

    def _door_looks(self, k: int) -> Tuple[List[float], Optional[float]]:
        """Return the check's looks: two for the heading, one forward for the near jamb.

        From where the check stops (and 0.15 m either side of it), on the door's side, from
        abeam backwards: the first look whose cone meets the door's wall clear of its ends
        is the distance, the last the heading (the larger the incidence, the more a heading
        error changes the reading). The jamb look is ``door_edge_head`` forward of abeam, if
        its cone meets the wall there and the gap further on.
        """
        p, u = self._turn_start[k]
        door = self._door(k)
        if door is None:
            return [], None
        centre, n = door
        side = 1.0 if float(u[0] * (centre[1] - p[1]) - u[1] * (centre[0] - p[0])) > 0 \
            else -1.0
        yaw = math.atan2(u[1], u[0])

        def on_door_wall(x, y, head):
            return self._on_door_wall(door, x, y, yaw + head)

        stop = p - self.door_lead * u
        edge = side * self.door_edge_head if self.door_edge_head else None
        if edge is not None and not (on_door_wall(stop[0], stop[1], edge) and self._edge_offset(
                stop, yaw, edge, self.door_lead + 0.4) is not None):
            edge = None
        good = []
        for deg in range(90, 155, 5):
            head = side * math.radians(deg)
            ok = all(on_door_wall(*(stop + d * u), head) for d in (-0.15, 0.0, 0.15))
            if ok:
                good.append(head)
        if len(good) < 2 or abs(good[-1] - good[0]) < math.radians(20):
            return good[:1], edge
        return [good[0], good[-1]], edge

    def _on_door_wall(self, door, x: float, y: float, direction: float) -> bool:
        """Tell whether a look's nearest return lies on the door's wall, clear of its ends."""
        lim, walls = self.lim, self.walls
        _, hit = walls.fan_hit(x, y, direction, lim.half_angle, 2.2, lim.rays)
        return hit is not None and abs(float(np.dot(np.subtract(hit, door[0]), door[1]))) < 0.05 \
            and not walls.near_corner(x, y, direction, lim.half_angle, 2.2, lim.rays, margin=0.2)

    def _edge_offset(self, at, yaw: float, head: float, reach: float) -> Optional[float]:
        """Return how far on from ``at`` the map's look at ``head`` turns open (m), if in reach.

        The cone's nearest return: open once no ray meets the wall before the gap, more than
        0.4 m beyond the wall's reading where the look starts.
        """
        lim, walls = self.lim, self.walls
        c, sn = math.cos(yaw), math.sin(yaw)
        first = walls.fan(at[0], at[1], yaw + head, lim.half_angle, lim.d_max, lim.rays)
        if not math.isfinite(first):
            return None
        for i in range(1, int(reach / 0.01) + 1):
            d = 0.01 * i
            r = walls.fan(at[0] + d * c, at[1] + d * sn, yaw + head, lim.half_angle,
                          lim.d_max, lim.rays)
            if r > first + 0.4:
                return d
        return None

    # --- motion helpers ------------------------------------------------------------------
    def _head(self, angle: float) -> None:
        self.head_target = angle
        # at its rate from where the counter last was: a look pings then, not once the
        # counters say so (they come late over DDS: each look would wait two trips more)
        self.head_due = (self.now or 0.0) + abs(angle - self.head_counter) / self.lim.head_rate
        self.robot.command(head=angle)

    def _steer(self, angle: float, homing: bool = False) -> None:
        lim = self.lim
        if not homing:
            angle = float(np.clip(angle, -lim.steer_limit, lim.steer_limit))
            angle = round(angle / lim.steer_step) * lim.steer_step
        if abs(angle - self.steer_cmd) < 1e-9 and not homing:
            return
        pulses = int(round(abs(min(angle, lim.steer_limit) - self.steer_cmd) / lim.steer_step))
        self.belief.steering_commanded(pulses)
        self.steer_cmd = min(angle, lim.steer_limit)
        self.robot.command(steering=angle)

    def _correct(self, lookahead: Optional[float] = None) -> None:
        """Make-steering-correction: steer for the active path's look-ahead point (2.6.1)."""
        if self.path is None:
            return
        self._corrected_at = self.encoder or 0.0
        seg = self.segments[self.segment] if self.segments else {}
        fast = self.lim.speeds[-1]
        if lookahead:
            ld = float(lookahead)
        elif seg.get('feedback') == 'follow_wall' and not (
                self.segment in self._rounded and self.path.length - self.path_s < 2.5):
            ld = 0.6 + 1.4 * self.speed / fast
        else:
            ld = 0.5
        target = self.path_s + ld
        if self.segment == len(self.segments) - 1:
            target = min(target, self.path.length)      # aim at the goal, not past it
        x, y, _ = self.path.at(target)
        alpha = pure_pursuit(self.belief.x, self.belief.y, self.belief.yaw, (x, y),
                             self.lim.wheelbase, self.lim.steer_limit)
        want = alpha - self.belief.beta
        # every pulse may be lost: leave a wheel within a step of what is wanted alone
        if abs(want - self.steer_cmd) < 1.5 * self.lim.steer_step and abs(alpha) < 0.2:
            return
        self._steer(want)

    def _entry(self, k: int) -> Tuple[float, float, float]:
        if not self.segments:
            return (0.0, 0.0, 0.0)
        e = self.segments[k].get('entry') or {}
        return (float(e.get('x', 0.0)), float(e.get('y', 0.0)), float(e.get('yaw', 0.0)))

    def _follow(self, k: int) -> None:
        """Make segment ``k``'s path the one corrections steer to (moved by landmarks seen)."""
        if not self.segments:
            return
        k = max(0, min(int(k), len(self.segments) - 1))
        seg = self.segments[k]
        pts = self._course(k)
        lm = seg.get('landmark') or {}
        plain = Polyline(np.array(pts, dtype=float))
        if lm.get('kind') in ('opening', 'far_wall'):
            # the segment ends on an uncertain landmark: keep going straight past its end
            extra = float(seg.get('max_length', seg.get('length', 0.0))) - \
                float(seg.get('length', 0.0)) + 3.0
            (x0, y0), (x1, y1) = pts[-2], pts[-1]
            d = math.hypot(x1 - x0, y1 - y0) or 1.0
            pts = pts + [(x1 + extra * (x1 - x0) / d, y1 + extra * (y1 - y0) / d)]
        self.segment = k
        self.path = Polyline(np.array(pts, dtype=float), self.seg_start[k])
        # positions are the route's: a course shorter or longer than the route's stretch
        # (a fillet instead of the planner's corners) is scaled to the segment's length
        length = float(seg.get('length', plain.length) or plain.length)
        along = plain.length
        x = seg.get('exit') or {}
        if 'x' in x and k in self._rounded:
            # rounded onto the next course: the stretch ends abeam of the route's exit
            along = plain.project(float(x['x']), float(x['y']))[0]
        self.path_scale = float(np.clip(length / along, 0.5, 2.0)) if along > 0.05 else 1.0
        s, _ = self.path.project(self.belief.x, self.belief.y)
        self.path_s = s
        self.position = self.path.start + s * self.path_scale

    def _line(self, j: int) -> Optional[List[Tuple[float, float]]]:
        """Segment ``j``'s wall-following course, moved if it lies past the anchor."""
        if not 0 <= j < len(self.segments):
            return None
        seg = self.segments[j]
        pts = _wall_path(seg)
        if pts and seg.get('type') == '1F':
            # a narrow 1F corridor (two walls): keep to its middle, clear of both walls
            mx, my, hd, side = _across(pts, seg)
            walls = self.nominal_walls
            toward = walls.width_across(mx, my, hd - side * math.pi / 2, 2 * self.lim.d_max)
            away = walls.width_across(mx, my, hd + side * math.pi / 2, 2 * self.lim.d_max)
            if math.isfinite(toward) and math.isfinite(away) and toward + away < 2.5:
                shift = 0.5 * (toward + away) - toward      # + moves away from the wall
                nx, ny = -math.sin(hd) * side, math.cos(hd) * side
                pts = [(p[0] + shift * nx, p[1] + shift * ny) for p in pts]
        if pts and j > self.anchored_segment >= 0:
            pts = [(p[0] + self.offset[0], p[1] + self.offset[1]) for p in pts]
        return pts

    def _door(self, j: int) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """Return (centre, normal into the room) of the door segment ``j`` ends at, if any.

        Only for a door of the map's (its gap in the landmark) just before the last stretch,
        the goal's: the normal points to the goal's side of the gap.
        """
        if j != len(self.segments) - 2 or j < 0:
            return None
        lm = self.segments[j].get('landmark') or {}
        gap = (lm.get('door') or {}).get('geometry') if lm.get('kind') == 'door' else None
        if not gap or len(gap) != 2:
            return None
        a, b = np.asarray(gap[0], float), np.asarray(gap[1], float)
        width = float(np.hypot(*(b - a)))
        if width < 1e-6:
            return None
        n = np.array([a[1] - b[1], b[0] - a[0]]) / width
        centre = 0.5 * (a + b)
        if float(np.dot(np.subtract(self.goal_point(), centre), n)) < 0:
            n = -n
        if j + 1 > self.anchored_segment >= 0:
            centre = centre + self.offset
        return centre, n

    def _door_line(self, j: int) -> Optional[List[Tuple[float, float]]]:
        """Return the line square through that door: 1 m before its gap to 0.6 m into the room."""
        door = self._door(j)
        if door is None:
            return None
        centre, n = door
        return [tuple(centre - 1.0 * n), tuple(centre + 0.6 * n)]

    def _course(self, k: int) -> List[Tuple[float, float]]:
        """Return the path to steer along in segment ``k`` (2.6.1's activities).

        A wall-following segment: its wall offset by the distance held. A landmark segment
        between two of them: the fillet joining their courses (a straight join when they are
        parallel), so the turn is made where the landmark was seen. Otherwise the route's
        path, its end rounded onto the next wall's course. Into the door the goal lies
        behind: the wall's course rounded onto the line square through the door. Parts past
        the last landmark seen are moved with it.
        """
        seg = self.segments[k]
        own = self._line(k)
        door = self._door_line(k)
        if own and door:
            # a wall followed to the door the goal lies behind: turn into it where the map
            # has it, before the look abeam can see it (the robot cannot back up)
            fillet = _fillet(own, door, self.door_radius)
            if fillet and len(fillet) > 2:
                self._rounded.add(k)
                u = np.subtract(own[-1], own[0])
                # where the arc begins: after the course's own end if the corner lies beyond
                start = fillet[1] if len(fillet) == 11 else fillet[0]
                self._turn_start[k] = (np.asarray(start, float),
                                       u / (float(np.hypot(*u)) or 1.0))
                return [own[0]] + fillet + [door[-1]]
        if own:
            return own
        prev, nxt = self._line(k - 1), self._line(k + 1)
        door = self._door(k - 1)
        if prev and door:
            line = self._door_line(k - 1)
            fillet = _fillet(prev, line, self.door_radius)
            if fillet and len(fillet) > 2:
                # through the door square to its wall, then the route's path in the room
                inside = [tuple(p) for p in (seg.get('path') or [])
                          if float(np.dot(np.subtract(p, line[-1]), door[1])) > 0.05]
                self._rounded.add(k)
                return fillet + [line[-1]] + inside
        if prev and nxt:
            fillet = _fillet(prev, nxt, self.turn_radius)
            if fillet:
                return fillet
        pts = [tuple(p) for p in (seg.get('path') or [])]
        if len(pts) < 2:
            e, x = seg.get('entry') or {}, seg.get('exit') or {}
            pts = [(e.get('x', 0.0), e.get('y', 0.0)), (x.get('x', 0.0), x.get('y', 0.0))]
        if k > self.anchored_segment >= 0:
            pts = [(p[0] + self.offset[0], p[1] + self.offset[1]) for p in pts]
        if nxt:
            # the route's path, its last leg rounded onto the next course: the robot comes
            # out of the stretch along the wall it is to follow, not across it
            j = len(pts) - 2                # the last leg, not a sliver at its end
            while j > 0 and math.dist(pts[j], pts[-1]) < 0.3:
                j -= 1
            fillet = _fillet([pts[j], pts[-1]], nxt, self.turn_radius)
            if fillet and len(fillet) > 2:      # a corner, not a straight join
                self._rounded.add(k)
                a, u = np.asarray(pts[j], float), np.subtract(pts[-1], pts[j])
                ahead = [q for q in fillet if float(np.dot(np.subtract(q, a), u)) > 0.05]
                pts = pts[:j + 1] + ahead
        return pts

    def _update_position(self) -> None:
        if self.path is None:
            return
        s, _ = self.path.project(self.belief.x, self.belief.y, self.path_s - 0.5,
                                 self.path_s + 2.0)
        self.path_s = s
        self.position = self.path.start + s * self.path_scale

    def _position_at(self, stamp: float) -> float:
        v = self.belief.pose_at(stamp)
        if self.path is None:
            return self.position
        s, _ = self.path.project(v[0], v[1], self.path_s - 1.0, self.path_s + 1.0)
        return self.path.start + s * self.path_scale

    def _nominal_goal(self) -> Tuple[float, float]:
        """Return the goal as the plan has it (the last segment's exit if it has none)."""
        g = self.program.route.get('goal')
        if isinstance(g, dict):
            g = (g.get('x', 0.0), g.get('y', 0.0))
        if g is None:
            x = (self.segments[-1].get('exit') or {}) if self.segments else {}
            g = (x.get('x', 0.0), x.get('y', 0.0))
        return (float(g[0]), float(g[1]))

    def goal_point(self) -> Tuple[float, float]:
        """Return the goal as the plan has it, moved by the landmarks seen."""
        g = self._nominal_goal()
        if self.anchored_segment >= 0 and self.anchored_segment < len(self.segments) - 1:
            g = (g[0] + self.offset[0], g[1] + self.offset[1])
        return g

    def _goal_off(self) -> float:
        """Return the belief's distance from the goal (m), the goal moved by its landmarks."""
        gx, gy = self.goal_point()
        return math.hypot(self.belief.x - gx, self.belief.y - gy)

    def _at_goal(self, distance: float) -> bool:
        """Within ``distance`` (plus the coast) of the goal, or the goal fell behind nearby."""
        gx, gy = self.goal_point()
        coast = (self.speed ** 2) / (2 * max(self.lim.coast_deceleration, 1e-3))
        d = self._goal_off()
        if d <= max(distance, 0.0) + coast:
            return True
        bearing = abs(wrap(math.atan2(gy - self.belief.y, gx - self.belief.x)
                           - self.belief.yaw))
        # closest approach passed: the goal fell behind (driving, the distance grows only
        # then), or it grew by more than a reading moves the belief while the goal lies well
        # aside (circling a goal inside the turning circle); a smaller growth with the goal
        # ahead is a reading that moved the belief back: the robot drives on to it
        closest = self._goal_closest
        self._goal_closest = min(closest, d)
        passed = bearing >= math.pi / 2 or d > closest + GOAL_REGAIN and \
            bearing > math.radians(45)
        return d < self.goal_tolerance and passed

    def _finish(self, outcome: str, reason: str) -> None:
        if self.outcome is not None:
            return
        self._drive(False)
        t = (self.now - self.t0) if (self.now is not None and self.t0 is not None) else 0.0
        dist = (self.encoder - self.encoder0) if self.encoder is not None else 0.0
        self.outcome = Outcome(outcome, reason, t, dist,
                               (self.belief.x, self.belief.y, self.belief.yaw), self.executed)
        self.log(f'{outcome}: {reason}')

    # --- status ----------------------------------------------------------------------------
    def status(self) -> Dict[str, Any]:
        """Return the bumpers/status/1 fields."""
        ins = self.current
        t = (self.now - self.t0) if (self.now is not None and self.t0 is not None) else 0.0
        fin = self.program.finish or {}
        eta = {k: (None if fin.get(k) is None else max(float(fin[k]) - t, 0.0))
               for k in ('lower', 'safe', 'upper')}
        return {
            'phase': 'done' if self.outcome else ('running' if self.now is not None
                                                  else 'waiting'),
            'instruction': {'index': self.executed,
                            'text': instruction_text(ins) if ins else ''},
            'segment': self.segment,
            'belief': {'x': self.belief.x, 'y': self.belief.y, 'yaw': self.belief.yaw},
            'position': self.position,
            'progress': min(max(self.position / self.route_length, 0.0), 1.0)
            if self.route_length > 0 else 0.0,
            'eta': eta, 'time': t,
        }


def _wall_path(seg: Dict[str, Any]) -> Optional[List[Tuple[float, float]]]:
    """Return a wall-following course: the wall offset by the distance held (2.6.1)."""
    wall = seg.get('wall') if isinstance(seg.get('wall'), dict) else {}
    geom = wall.get('geometry')
    d = seg.get('wall_distance', wall.get('distance'))
    side = seg.get('side', wall.get('side'))
    e, x = seg.get('entry') or {}, seg.get('exit') or {}
    if seg.get('feedback') != 'follow_wall' or not geom or len(geom) != 2 or d is None or \
            side not in ('left', 'right') or 'x' not in e or 'x' not in x:
        return None
    a, b = np.asarray(geom[0], float), np.asarray(geom[1], float)
    length = float(np.hypot(*(b - a)))
    if length < 1e-6:
        return None
    u = (b - a) / length
    p0, p1 = np.array([e['x'], e['y']], float), np.array([x['x'], x['y']], float)
    if float(np.dot(p1 - p0, u)) < 0:
        a, u = b, -u
    n = np.array([-u[1], u[0]])                 # left of the direction of travel
    base = a + n * float(d) * (1.0 if side == 'right' else -1.0)
    t0, t1 = float(np.dot(p0 - base, u)), float(np.dot(p1 - base, u))
    if t1 - t0 < 0.1:
        return None
    return [tuple(base + u * t0), tuple(base + u * t1)]


def _across(pts: List[Tuple[float, float]], seg: Dict[str, Any]
            ) -> Tuple[float, float, float, float]:
    """Return a wall course's middle, heading and side sign (+1: the wall on the right)."""
    (x0, y0), (x1, y1) = pts
    side = 1.0 if seg.get('side', 'right') == 'right' else -1.0
    return 0.5 * (x0 + x1), 0.5 * (y0 + y1), math.atan2(y1 - y0, x1 - x0), side


def _fillet(a: List[Tuple[float, float]], b: List[Tuple[float, float]],
            radius: float) -> Optional[List[Tuple[float, float]]]:
    """Join the end of course ``a`` to course ``b``: a rounded corner, or a straight join."""
    a0, a1 = np.asarray(a[0], float), np.asarray(a[-1], float)
    b0, b1 = np.asarray(b[0], float), np.asarray(b[-1], float)
    ua, ub = a1 - a0, b1 - b0
    la, lb = float(np.hypot(*ua)), float(np.hypot(*ub))
    if la < 1e-6 or lb < 1e-6:
        return None
    ua, ub = ua / la, ub / lb
    cross = ua[0] * ub[1] - ua[1] * ub[0]
    if abs(cross) < math.sin(math.radians(20)):
        return [tuple(a1), tuple(b0)]
    # corner: where the two courses' lines meet
    w = b0 - a0
    t = float((w[0] * ub[1] - w[1] * ub[0]) / cross)
    c = a0 + ua * t
    p0, p1 = c - ua * radius, c + ub * radius
    out = [tuple(a1)] if float(np.dot(p0 - a1, ua)) > 0.05 else []
    for k in range(9):                  # a quadratic Bezier: close to a circular arc
        f = k / 8.0
        q = (1 - f) ** 2 * p0 + 2 * f * (1 - f) * c + f ** 2 * p1
        out.append(tuple(q))
    out.append(tuple(b0) if float(np.dot(b0 - p1, ub)) > 0.05 else tuple(p1 + ub * 0.5))
    return out


def _angle(v) -> float:
    if isinstance(v, str):
        return {'left': math.pi / 2, 'right': -math.pi / 2, 'straight': 0.0}[v]
    return float(v)


def _bracket_mean(lo: float, hi: float, sd: float) -> float:
    """Return the mean of a normal N(0, sd) cut to [lo, hi]: an error a bracket bounds."""
    a, b = lo / sd, hi / sd
    mass = 0.5 * (math.erf(b / math.sqrt(2.0)) - math.erf(a / math.sqrt(2.0)))
    if mass < 1e-9:
        return lo if lo > 0 else hi     # far in one tail: the bracket's end nearest zero
    dens = (math.exp(-0.5 * a * a) - math.exp(-0.5 * b * b)) / math.sqrt(2.0 * math.pi)
    return float(np.clip(sd * dens / mass, lo, hi))


def _window(u: Dict[str, Any]) -> Tuple[Optional[float], Optional[float]]:
    w = u.get('window')
    if isinstance(w, (list, tuple)) and len(w) == 2:
        return (None if w[0] is None else float(w[0]), None if w[1] is None else float(w[1]))
    return None, None


def _event_key(until: Dict[str, Any]) -> str:
    """Return a loop event's identity: the same landmark awaited by two loops is one event."""
    keep = ('event', 'side', 'n', 'window', 'at', 'distance')
    return repr(sorted((k, repr(until.get(k))) for k in keep if k in until))


def _event_name(w: _Watch) -> str:
    u = w.until
    if u.get('event') == 'opening':
        return f'opening {u.get("n", 1)} on the {u.get("side", "left")}'
    return str(u.get('event'))
