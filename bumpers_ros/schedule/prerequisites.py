"""Prerequisite objects: inter-task delays and relative deadlines (section 4.3).

A PO belongs to its dependent task. Once its prerequisite is on the schedule it counts down:
the dependent may start ``delay`` after the prerequisite ends (MAY-START / PRECEDES) and must
be done within ``deadline`` of it (relative DEADLINE). The countdown is kept as the absolute
times it expires, so that no per-step decrement is needed; :meth:`countdown` gives the seed's
view (delay and deadline left at a given time). POs that start deactivated are switched on
by an IF-SCHEDULED constraint (disjunctive and conjunctive sets). Resettable POs restart their
countdown each time a looping prerequisite is scheduled again (chapter 5).
"""

from dataclasses import dataclass
import math
from typing import Tuple

INF = math.inf


@dataclass(frozen=True)
class PrerequisiteObject:
    """``dependent`` may start ``delay`` after ``prerequisite`` ends; done within ``deadline``."""

    prerequisite: str
    dependent: str
    delay: float = 0.0
    deadline: float = INF
    active: bool = True          # False: waits for an IF-SCHEDULED trigger (disjunctive sets)
    resettable: bool = True      # restart the countdown on each loop iteration (chapter 5)
    origin: str = 'precedes'     # precedes | may-start | deadline | disjunctive | conjunctive
    #                              | implied (temporal propagation, section 7.2.1)

    def __post_init__(self):
        if self.prerequisite == self.dependent:
            raise ValueError(f'{self.dependent} cannot be its own prerequisite')
        if not self.delay <= self.deadline:
            raise ValueError(f'{self.prerequisite} -> {self.dependent}: delay {self.delay} '
                             f'exceeds deadline {self.deadline}')

    def ready_at(self, prerequisite_end: float) -> float:
        """When the delay countdown reaches zero."""
        return prerequisite_end + self.delay

    def due_at(self, prerequisite_end: float) -> float:
        """When the deadline countdown reaches zero (the dependent must be done)."""
        return prerequisite_end + self.deadline

    def countdown(self, prerequisite_end: float, now: float) -> Tuple[float, float]:
        """(delay left, deadline left) at ``now``: the seed's countdown counters."""
        return (max(0.0, self.ready_at(prerequisite_end) - now),
                self.due_at(prerequisite_end) - now)

    def describe(self) -> str:
        """One line for traces: 'It must be done at least 40 after a is finished'."""
        bound = '' if self.deadline == INF else f' and within {self.deadline:g}'
        state = '' if self.active else ' (inactive until triggered)'
        return f'at least {self.delay:g} after {self.prerequisite} is finished{bound}{state}'


@dataclass(frozen=True)
class RepeatPrerequisiteObject(PrerequisiteObject):
    """An RPO: a resettable PO inside a loop (section 5.2).

    ``lag`` 0: the dependent's iteration n needs the prerequisite's iteration n (the POs
    inside a loop); ``lag`` 1: it needs iteration n - 1 (the cycle-RPO closing the loop,
    absent from the SDA until the first iteration, then quiescent until the prerequisite
    goes on again). It counts down from the prerequisite's latest iteration and is
    quiescent while that iteration is missing.
    """

    lag: int = 0
    loop: str = ''

    def __post_init__(self):
        if self.prerequisite == self.dependent and self.lag < 1:
            raise ValueError(f'{self.dependent} cannot be its own prerequisite')
        if not self.delay <= self.deadline:
            raise ValueError(f'{self.prerequisite} -> {self.dependent}: delay {self.delay} '
                             f'exceeds deadline {self.deadline}')

    def describe(self) -> str:
        """One line for traces, with the iteration the RPO waits for."""
        which = 'the previous iteration of ' if self.lag else 'the same iteration of '
        bound = '' if self.deadline == INF else f' and within {self.deadline:g}'
        return f'at least {self.delay:g} after {which}{self.prerequisite}{bound} (RPO)'
