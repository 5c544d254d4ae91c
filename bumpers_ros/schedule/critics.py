"""Critics: dead ends shift the rating weights, which decay back (section 4.7.3, Table 4.1).

Deadline (an SDA update pushes a remaining task past its deadline), impending-deadline (a
ready task's delays already exceed its deadline) and resource (no legal transition into any
ready task) critics re-balance the weights by the columns of Table 4.1 and make the search
re-score its front. The shifts are cumulative but decay by ``decay_amount`` steps every
``decay_delay`` iterations without reinforcement (Table 6.2). Potential-deadline and
delay-deadline critics prune expansions of one prefix instead.
"""

from dataclasses import dataclass, field, fields
from typing import Dict

from bumpers_ros.schedule.rating import Weights

# Table 4.1: +1 raises a factor, -1 lowers it, per kind of dead end.
TABLE_4_1 = {
    'absolute': {'task_weight': +1, 'approaching_deadline': +1, 'rtt': +1},
    'relative': {'task_weight': -1, 'approaching_deadline': +1, 'rtt': -1,
                 'zero_state_delay': -1, 'waste_time': -1},
    'resource': {'task_weight': +1, 'domain': +1, 'zero_state_delay': -1, 'waste_time': -1},
}
KINDS = ('deadline', 'impending-deadline', 'resource', 'potential-deadline', 'delay-deadline')


@dataclass
class CriticBoard:
    """Current weights = initial weights shifted by the critics' cumulative steps."""

    initial: Weights = field(default_factory=Weights)
    step: float = 0.25            # one step = this fraction of the factor's initial value
    decay_amount: float = 1.0     # Table 6.2
    decay_delay: int = 2          # Table 6.2
    steps: Dict[str, float] = field(default_factory=dict)
    fired: Dict[str, int] = field(default_factory=lambda: {k: 0 for k in KINDS})
    quiet: int = 0
    peak: Dict[str, float] = field(default_factory=dict)   # largest step each factor reached

    def weights(self) -> Weights:
        """Return the weights in force now."""
        w = Weights(**{f.name: getattr(self.initial, f.name) for f in fields(Weights)})
        for name, s in self.steps.items():
            base = getattr(self.initial, name)
            setattr(w, name, max(0.0, base * (1.0 + self.step * s)))
        return w

    def fire(self, kind: str, column: str = '') -> bool:
        """Record a critic; a rescoring critic shifts the weights. True if they changed."""
        self.fired[kind] = self.fired.get(kind, 0) + 1
        if kind in ('potential-deadline', 'delay-deadline') or column not in TABLE_4_1:
            return False
        for name, sign in TABLE_4_1[column].items():
            self.steps[name] = self.steps.get(name, 0.0) + sign
            self.peak[name] = max(self.peak.get(name, 0.0), self.steps[name])
        self.quiet = 0
        return True

    def peak_weights(self) -> Dict[str, float]:
        """Return each raised factor at the highest value the critics pushed it to."""
        return {name: round(getattr(self.initial, name) * (1.0 + self.step * s), 6)
                for name, s in sorted(self.peak.items()) if s > 0}

    def tick(self) -> bool:
        """One search iteration: decay unreinforced shifts. True if the weights changed."""
        self.quiet += 1
        if self.quiet < self.decay_delay or not any(self.steps.values()):
            return False
        self.quiet = 0
        for name, s in list(self.steps.items()):
            if s > 0:
                self.steps[name] = max(0.0, s - self.decay_amount)
            elif s < 0:
                self.steps[name] = min(0.0, s + self.decay_amount)
        return True
