"""Rating prefixes and their expansions (section 4.7, Figure 6.1, Table 6.2).

Each expansion (a ready task appended to a prefix) is described by the numbers the SDA
computes for it: prerequisite delay left, state-transition delay, time till its closest
deadline, its RTT over the ready tasks, its dependents and the domain's score. The score is
Figure 6.1's ``schedule-default-score-function`` with the current dynamic weights, less
ten times the prefix's estimated total time (ETT, 4.7.1) corrected by the ETT's trend.
"""

from dataclasses import dataclass, fields
import math
from typing import Dict

EPS = 1e-6
DELAY_DEADLINE_SCORE = 9999999.0


@dataclass
class Weights:
    """The dynamic weighting factors; defaults are the initial values of Table 6.2."""

    task_weight: float = 8.0
    approaching_deadline: float = 14.0
    rtt: float = 11.0
    domain: float = 13.0
    zero_state_delay: float = 100.0
    waste_time: float = 8.0
    ett: float = 10.0            # Figure 6.1's (* 10 prefix-time-to-finish)
    ett_trend: float = 2.0       # 4.7.1: an ETT that keeps falling was pessimistic

    def as_dict(self) -> Dict[str, float]:
        """Return the weights by name (for traces and statistics)."""
        return {f.name: round(getattr(self, f.name), 6) for f in fields(self)}

    def lines(self):
        """Return the '-----Weights-----' block of Appendix A."""
        return ['-----Weights-----',
                f'The task weight factor is: {self.task_weight:g}',
                f'The approaching deadline factor is: {self.approaching_deadline:g}',
                f'The RTT factor is: {self.rtt:g}',
                f'The domain heuristics factor is: {self.domain:g}',
                f'The zero state delay factor is: {self.zero_state_delay:g}',
                f'The waste time factor is: {self.waste_time:g}',
                '-----End--Weights-----']


@dataclass(frozen=True)
class Features:
    """The numbers the SDA reports for one expansion (Appendix A's four numbers and more)."""

    prerequisite_delay: float     # delay left from POs and windows
    state_delay: float            # state-transition delay
    deadline: float               # time till the closest deadline, less the task's duration
    rtt: float                    # resource tour time over the ready tasks, from this task
    dependents: int               # tasks that depend on this one (task weight)
    domain: float                 # domain-specific score
    ett: float                    # estimated total time of the extended prefix
    ett_trend: float              # parent's ETT minus this one (> 0: falling)


def expansion_score(f: Features, w: Weights) -> float:
    """Figure 6.1, term by term, with the current weights."""
    score = 0.0
    if f.state_delay <= EPS and f.prerequisite_delay <= EPS:
        score += w.zero_state_delay * f.rtt
    score += w.domain * f.domain
    score += w.task_weight * f.dependents
    score -= w.rtt * f.rtt
    if f.prerequisite_delay > f.state_delay:
        score += w.waste_time * 2.0 * (f.state_delay - f.prerequisite_delay)
    if math.isfinite(f.deadline):
        slack = f.deadline - f.state_delay
        if abs(slack) <= EPS:
            score += DELAY_DEADLINE_SCORE
        elif 3.0 * w.approaching_deadline > slack:
            score += w.approaching_deadline * (f.state_delay - f.deadline)
        else:
            score -= 3.0 * w.approaching_deadline ** 2
    else:
        score -= 3.0 * w.approaching_deadline ** 2
    score -= w.ett * f.ett
    score += w.ett_trend * f.ett_trend
    return score


def estimated_total_time(end: float, start: float, done: int, remaining: int,
                         sampled_step: float) -> float:
    """ETT (4.7.1): time so far plus the remaining tasks at the sampled average step.

    The average step blends the prefix's own average (time per task so far) with the delays
    sampled from the SDA's ready tasks, which are better estimates early in the search.
    """
    own = (end - start) / done if done else sampled_step
    weight = done / (done + remaining) if done + remaining else 1.0
    step = weight * own + (1.0 - weight) * sampled_step
    return end + remaining * step
