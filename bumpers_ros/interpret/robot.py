"""The pure-Python simulator as a :class:`RobotInterface`, and the run loop over it.

Unit tests and benchmarks run the executor here (no ROS, hundreds of times real time): each
simulation step, the counters and the readings go to the executor exactly as the
``robot_interpreter`` node hands over ``/robot/joint_states`` and ``/robot/sonar``. Only the
counters and the readings cross; the truth is recorded for the caller's plots and checks.
"""

from dataclasses import dataclass, field
import math
from typing import List, Optional, Tuple

from bumpers_ros.interpret.executor import Executor, Outcome, Reading


class SimulationRobot:
    """Commands to a :class:`bumpers_ros.sim.simulation.Simulation` (the ``/robot/cmd`` topic)."""

    def __init__(self, sim):
        self.sim = sim

    def command(self, drive=None, steering=None, head=None, head_speed: float = 0.0) -> None:
        """Forward one command to the simulation (the node's JointState semantics)."""
        self.sim.command(drive=drive, steering=steering, head=head, head_speed=head_speed)

    def ping(self) -> None:
        """Request one ping."""
        self.sim.ping()


@dataclass
class Run:
    """What one run produced: the outcome, the believed and true paths, the hits."""

    outcome: Outcome
    truth: List[Tuple[float, float]] = field(default_factory=list)
    final_truth: Optional[Tuple[float, float, float]] = None
    sim_time: float = 0.0
    collisions: int = 0


def run_simulation(sim, executor: Executor, timeout: float = 600.0,
                   record_every: float = 0.5) -> Run:
    """Step ``sim`` and feed ``executor`` until the program ends or ``timeout`` sim seconds."""
    c = sim.counters()
    executor.on_counters(c.stamp, c.encoder, c.steering, c.head)
    truth: List[Tuple[float, float]] = []
    collisions = 0
    next_record = 0.0
    t_end = sim.time + timeout
    while executor.tick() is None and sim.time < t_end:
        for ev in sim.step():
            if hasattr(ev, 'range'):
                rng = math.inf if ev.kind == 'none' else ev.range
                executor.on_reading(Reading(ev.stamp, rng, ev.head_counter, ev.max_range))
            else:
                collisions += 1
                executor.on_collision(ev.stamp, ev.wall)
        c = sim.counters()
        executor.on_counters(c.stamp, c.encoder, c.steering, c.head)
        if sim.time >= next_record:
            p = sim.truth().pose
            truth.append((p.x, p.y))
            next_record = sim.time + record_every
    if executor.outcome is None:
        executor._finish('plan_failed', f'no outcome within {timeout:g} s of sim time')
    # let the robot coast to a stop so the final pose is where it comes to rest
    for _ in range(int(3.0 / sim.dt)):
        for ev in sim.step():
            if not hasattr(ev, 'range'):
                collisions += 1
    p = sim.truth().pose
    truth.append((p.x, p.y))
    return Run(executor.outcome, truth, (p.x, p.y, p.yaw), sim.time, collisions)
