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
    deadline_horizon: float = 0.0   # approaching-deadline horizon in sampled steps (0: 3 x w)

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
    step: float = math.nan        # the sampled mean delay of a ready task (4.7.1)
    deadline_cost: float = math.nan   # slack taken from the approaching deadline (nan: none)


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
    full = 3.0 * w.approaching_deadline ** 2
    if not math.isnan(f.deadline_cost):      # measured on the approaching deadline
        score -= w.approaching_deadline * f.deadline_cost
    elif math.isfinite(f.deadline):
        slack = f.deadline - f.state_delay
        horizon = approaching_horizon(f, w)
        if abs(slack) <= EPS:
            score += DELAY_DEADLINE_SCORE
        elif horizon > slack:
            score += w.approaching_deadline * (horizon - slack) - full
        else:
            score -= full
    else:
        score -= full
    score -= w.ett * f.ett
    score += w.ett_trend * f.ett_trend
    return score


def approaching_horizon(f: Features, w: Weights) -> float:
    """Slack below which a deadline counts as approaching (Figure 6.1's ``3 x factor``).

    Figure 6.1 compares the slack with 3 x the factor in time units, which only suits the
    seed's time scale: on section 6.2's workstations (legs of ~50 units) every deadline within
    42 units is "approaching" and the rating follows the deadlines instead of the map. The
    horizon is therefore ``deadline_horizon`` sampled steps, scaled as the factor moves off its
    initial 14 (so the critics of Table 4.1 still widen it); ``deadline_horizon = 0`` gives
    the figure's fixed horizon.
    """
    if w.deadline_horizon <= 0.0 or not math.isfinite(f.step) or f.step <= EPS:
        return 3.0 * w.approaching_deadline
    return w.deadline_horizon * f.step * w.approaching_deadline / 14.0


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
