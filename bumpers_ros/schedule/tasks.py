"""Tasks ("worms"), execution windows, duration intervals and status objects (sections 4.1-4.5).

A task carries a name, a utility, an execution window (a series of non-overlapping windows,
section 4.4), a duration interval, a state object (section 3.2) and its prerequisite objects
(section 4.3). Its current status object (CSO, section 4.5) lives in the SDA of each prefix.
Windows bound the task: it starts no earlier than a window opens and is done by its end.
"""

from dataclasses import dataclass, field
import enum
import math
from typing import Any, Optional, Sequence, Tuple

INF = math.inf
EPS = 1e-9


@dataclass(frozen=True)
class Interval:
    """A closed interval of time [lower, upper], e.g. a task's duration (T-INTERVAL)."""

    lower: float
    upper: float

    def __post_init__(self):
        if not (self.lower <= self.upper):
            raise ValueError(f'interval lower {self.lower} exceeds upper {self.upper}')

    def __add__(self, other: 'Interval') -> 'Interval':
        return Interval(self.lower + other.lower, self.upper + other.upper)


ZERO = Interval(0.0, 0.0)


@dataclass(frozen=True)
class ExecutionWindow:
    """A series of non-overlapping windows (start, end) in which a task may be done (4.4).

    Between windows the window reports the delay until the next one opens; past the end of
    the last window the task can no longer be scheduled (a deadline violation).
    """

    windows: Tuple[Tuple[float, float], ...] = ((0.0, INF),)

    def __post_init__(self):
        previous = -INF
        for lo, hi in self.windows:
            if not lo <= hi:
                raise ValueError(f'window [{lo}, {hi}] ends before it starts')
            if lo < previous:
                raise ValueError(f'window [{lo}, {hi}] overlaps the one before it')
            previous = hi

    @classmethod
    def make(cls, may_start: float = 0.0, deadline: float = INF,
             windows: Optional[Sequence[Sequence[float]]] = None) -> 'ExecutionWindow':
        """Build from MAY-START/DEADLINE absolute constraints or an explicit window list."""
        if windows:
            spans = sorted((float(lo), float(hi)) for lo, hi in windows)
            spans = [(max(lo, may_start), min(hi, deadline)) for lo, hi in spans]
            spans = tuple((lo, hi) for lo, hi in spans if lo <= hi)
            if not spans:
                raise ValueError('no window is left inside may_start..deadline')
            return cls(spans)
        return cls(((float(may_start), float(deadline)),))

    @property
    def opens(self) -> float:
        """When the first window opens."""
        return self.windows[0][0]

    @property
    def deadline(self) -> float:
        """The end of the last window: the task must be done by then."""
        return self.windows[-1][1]

    def earliest_start(self, ready: float, duration: float) -> Optional[float]:
        """Earliest start >= ready such that the task fits in one window; None if none."""
        for lo, hi in self.windows:
            begin = max(ready, lo)
            if begin + duration <= hi + EPS:
                return begin
        return None

    def deadline_for(self, start: float) -> float:
        """Return the end of the window a task started at ``start`` must be done in."""
        for lo, hi in self.windows:
            if start <= hi + EPS:
                return hi
        return -INF

    def tightened(self, may_start: float, deadline: float) -> 'ExecutionWindow':
        """Return the window clipped to [may_start, deadline] (temporal propagation, 7.2.1)."""
        spans = tuple((max(lo, may_start), min(hi, deadline)) for lo, hi in self.windows
                      if max(lo, may_start) <= min(hi, deadline))
        return ExecutionWindow(spans) if spans else self


class Status(enum.Enum):
    """The six states of a current status object (section 4.5)."""

    WAITING = 'waiting'
    SCHEDULABLE = 'schedulable'
    FINISHED = 'finished'
    LOOPING = 'looping'
    EVAPORATED = 'evaporated'
    FAILED = 'failed'


@dataclass
class Task:
    """A task ("worm", Appendix A): name, utility, window, duration, state object, POs."""

    name: str
    state: Any                                     # a StateObject (resources.py)
    window: ExecutionWindow = field(default_factory=ExecutionWindow)
    duration: Interval = ZERO
    utility: float = 0.0
    repeat: Optional[Tuple[int, int]] = None       # iteration bounds (min, max): loops (ch. 5)
    loop: Optional[str] = None                     # the loop it belongs to (loops.py)
    index: int = -1                                # position in the SDA, set by the SDA

    def __repr__(self):
        return f'Task({self.name!r})'
