"""The pure-Python simulator as a :class:`RobotInterface`, and the run loop over it.

Unit tests and benchmarks run the executor here (no ROS, hundreds of times real time): each
simulation step, the counters and the readings go to the executor exactly as the
``robot_interpreter`` node hands over ``/robot/joint_states`` and ``/robot/sonar``. Only the
counters and the readings cross; the truth is recorded for the caller's plots and checks.
With a :class:`ControlTiming` the loop runs at the simulator node's coarser timing instead
(commands and messages once a tick, the counters at its ``state_rate``): the same world and
seed as a second, different run, as over DDS.
"""

from collections import deque
from dataclasses import dataclass, field
import math
from typing import List, Optional, Tuple

from bumpers_ros.interpret.executor import Executor, Outcome, Reading


class SimulationRobot:
    """Commands to a :class:`bumpers_ros.sim.simulation.Simulation` (the ``/robot/cmd`` topic).

    ``queued``: hold the commands and pings until :meth:`flush` (the node's next tick).
    """

    def __init__(self, sim, queued: bool = False):
        self.sim = sim
        self.pending: Optional[list] = [] if queued else None

    def command(self, drive=None, steering=None, head=None, head_speed: float = 0.0) -> None:
        """Forward one command to the simulation (the node's JointState semantics)."""
        cmd = dict(drive=drive, steering=steering, head=head, head_speed=head_speed)
        if self.pending is not None:
            self.pending.append(cmd)
        else:
            self.sim.command(**cmd)

    def ping(self) -> None:
        """Request one ping."""
        if self.pending is not None:
            self.pending.append(None)
        else:
            self.sim.ping()

    def flush(self) -> None:
        """Apply the held commands and pings in their order."""
        if self.pending is None:
            return
        held, self.pending = self.pending, []
        for cmd in held:
            self.sim.ping() if cmd is None else self.sim.command(**cmd)


@dataclass
class ControlTiming:
    """The simulator node's loop over DDS, replayed on the pure simulator (docs/simulator.md).

    The node applies commands and publishes once a tick, ``tick`` s of sim time
    (real_time_factor x wall_period: 0.04 s at RTF 10); the counters go out at
    ``state_rate`` Hz of sim time; robot_interpreter gives a reading the head angle of the
    last counters at or before it (a Range message has none). ``lag`` ticks each way
    replays a loaded machine: a command takes effect, and a message reaches the executor,
    that many ticks late (over DDS at RTF 10 the counters' median lag is about half a tick).
    """

    tick: float = 0.04
    state_rate: float = 20.0
    lag: int = 0                # ticks each way: a command takes effect, a message arrives late


@dataclass
class Run:
    """What one run produced: the outcome, the believed and true paths, the hits."""

    outcome: Outcome
    truth: List[Tuple[float, float]] = field(default_factory=list)
    final_truth: Optional[Tuple[float, float, float]] = None
    sim_time: float = 0.0
    collisions: int = 0


def run_simulation(sim, executor: Executor, timeout: float = 600.0,
                   record_every: float = 0.5, timing: Optional[ControlTiming] = None) -> Run:
    """Step ``sim`` and feed ``executor`` until the program ends or ``timeout`` sim seconds.

    Without ``timing`` the executor gets the readings, then the counters, every step. With
    it, at the node's timing: commands applied, readings and counters handed over once a
    tick, ``timing.lag`` ticks late (the executor's robot a ``SimulationRobot(sim,
    queued=True)``).
    """
    robot = executor.robot
    if timing is not None and (not isinstance(robot, SimulationRobot) or robot.pending is None):
        raise ValueError('a timed run needs the executor on SimulationRobot(sim, queued=True)')
    steps = 1 if timing is None else max(int(round(timing.tick / sim.dt)), 1)
    period = 0.0 if timing is None else 1.0 / timing.state_rate
    c = sim.counters()
    executor.on_counters(c.stamp, c.encoder, c.steering, c.head)
    heads = deque([(c.stamp, c.head)], maxlen=200)
    truth: List[Tuple[float, float]] = []
    collisions = 0
    next_record = next_state = 0.0
    t_end = sim.time + timeout
    lag = 0 if timing is None else timing.lag
    commands: deque = deque()           # the held commands of each tick, oldest first
    inbox: deque = deque()              # the messages of each tick, oldest first

    def deliver(batch):
        for kind, args in batch:
            if kind == 'reading':
                executor.on_reading(Reading(*args))
            elif kind == 'collision':
                executor.on_collision(*args)
            else:
                executor.on_counters(*args)
            if kind != 'counters' and timing is not None:
                executor.tick()

    while executor.tick() is None and sim.time < t_end:
        if timing is not None:
            commands.append(robot.pending)
            robot.pending = []
            if len(commands) > lag:
                robot.pending = commands.popleft()
                robot.flush()
        batch = []
        for _ in range(steps):
            for ev in sim.step():           # published as they come, within the tick
                if hasattr(ev, 'range'):
                    if timing is None:
                        head = ev.head_counter
                    else:                   # as robot_interpreter looks it up
                        head = next((h for t, h in reversed(heads) if t <= ev.stamp + 1e-6),
                                    heads[-1][1])
                    rng = math.inf if ev.kind == 'none' else ev.range
                    batch.append(('reading', (ev.stamp, rng, head, ev.max_range)))
                else:
                    collisions += 1
                    batch.append(('collision', (ev.stamp, ev.wall)))
                if timing is None:
                    deliver(batch)
                    batch = []
        if sim.time >= next_state - 1e-9:   # then the state, at most once a tick
            next_state = sim.time + period
            c = sim.counters()
            heads.append((c.stamp, c.head))
            batch.append(('counters', (c.stamp, c.encoder, c.steering, c.head)))
        inbox.append(batch)
        if len(inbox) > lag:
            deliver(inbox.popleft())
        if sim.time >= next_record:
            p = sim.truth().pose
            truth.append((p.x, p.y))
            next_record = sim.time + record_every
    if executor.outcome is None:
        executor._finish('plan_failed', f'no outcome within {timeout:g} s of sim time')
    if isinstance(robot, SimulationRobot):
        if robot.pending is not None:   # the stop sent at the end (held in a timed run)
            robot.pending = [cmd for held in commands for cmd in held] + robot.pending
        robot.flush()
    # let the robot coast to a stop so the final pose is where it comes to rest
    for _ in range(int(3.0 / sim.dt)):
        for ev in sim.step():
            if not hasattr(ev, 'range'):
                collisions += 1
    p = sim.truth().pose
    truth.append((p.x, p.y))
    return Run(executor.outcome, truth, (p.x, p.y, p.yaw), sim.time, collisions)
