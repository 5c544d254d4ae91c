"""Temporal constraint propagation for end-coordinated problems (beyond the seed, 7.2.1).

The seed's scheduler cannot solve the dinner of Figure 7.1: it starts the rice as early as
it can and never learns that it must kill time. Section 7.2.1 proposes running the partial
order through a time map that makes the implicit constraints explicit, e.g. ``(MAY-START
start-rice-simmering 90 put-roast-in-oven)``. This module does that with a simple temporal
network: every task has a start and an end time point; durations, execution windows, PO
delays (start after end) and relative deadlines (end within) are distance-graph edges;
all-pairs shortest paths (Floyd-Warshall, vectorized) give the tightest implied bounds. The
search then gets the implied MAY-STARTs as POs and tightened windows; a negative cycle means
the constraints contradict each other, and the cycle names them.
"""

from dataclasses import dataclass, field
import math
from typing import List, Sequence, Set

import numpy as np

from bumpers_ros.schedule.prerequisites import PrerequisiteObject
from bumpers_ros.schedule.tasks import Task

INF = math.inf
EPS = 1e-6


class InconsistentConstraints(ValueError):
    """The temporal constraints cannot all hold; ``cycle`` lists the time points involved."""

    def __init__(self, cycle: Sequence[str]):
        self.cycle = list(cycle)
        super().__init__('contradictory temporal constraints: ' + ' -> '.join(self.cycle))


@dataclass
class Implied:
    """What propagation adds: POs and tightened windows (task index -> (opens, deadline))."""

    pos: List[PrerequisiteObject] = field(default_factory=list)
    windows: dict = field(default_factory=dict)


def propagate(tasks: Sequence[Task], pos: Sequence[PrerequisiteObject], t0: float,
              skip: Set[str] = frozenset()) -> Implied:
    """Derive the implied constraints; raise InconsistentConstraints on a negative cycle.

    Tasks in ``skip`` (those that may evaporate) and inactive POs are left out: their
    constraints only hold in some schedules.
    """
    keep = [t for t in tasks if t.name not in skip]
    index = {t.name: k for k, t in enumerate(keep)}
    n = 1 + 2 * len(keep)
    d = np.full((n, n), INF)
    np.fill_diagonal(d, 0.0)

    def s(k):
        return 1 + 2 * k

    def e(k):
        return 2 + 2 * k

    def edge(u, v, w):          # v - u <= w
        d[u, v] = min(d[u, v], w)

    for k, t in enumerate(keep):
        edge(s(k), e(k), t.duration.upper)
        edge(e(k), s(k), -t.duration.lower)
        edge(s(k), 0, min(0.0, t0 - t.window.opens))
        if math.isfinite(t.window.deadline):
            edge(0, e(k), t.window.deadline - t0)
    direct = {}
    for po in pos:
        if not po.active or po.prerequisite not in index or po.dependent not in index:
            continue
        i, j = index[po.prerequisite], index[po.dependent]
        edge(s(j), e(i), -po.delay)
        if math.isfinite(po.deadline):
            edge(e(i), e(j), po.deadline)
        direct[(i, j)] = po.delay
    nxt = np.tile(np.arange(n), (n, 1))
    for m in range(n):
        via = d[:, m:m + 1] + d[m:m + 1, :]
        better = via < d - 1e-12
        if better.any():
            d = np.where(better, via, d)
            nxt = np.where(better, np.repeat(nxt[:, m:m + 1], n, axis=1), nxt)
        if d[m, m] < -EPS or np.any(np.diag(d) < -EPS):
            break
    names = ['time origin'] + [f'{w} of {t.name}' for t in keep for w in ('start', 'end')]
    bad = np.where(np.diag(d) < -EPS)[0]
    if len(bad):
        raise InconsistentConstraints(_cycle(int(bad[0]), nxt, names))
    out = Implied()
    for i in range(len(keep)):
        for j in range(len(keep)):
            if i == j:
                continue
            lower = -d[s(j), e(i)]             # s_j - e_i >= lower
            if lower > EPS and lower > direct.get((i, j), -INF) + EPS:
                out.pos.append(PrerequisiteObject(keep[i].name, keep[j].name,
                                                  delay=float(lower), origin='implied'))
    for k, t in enumerate(keep):
        opens = t0 - d[s(k), 0]
        deadline = t0 + d[0, e(k)] if math.isfinite(d[0, e(k)]) else INF
        if opens > t.window.opens + EPS or deadline < t.window.deadline - EPS:
            out.windows[t.name] = (float(opens), float(deadline))
    return out


def _cycle(u: int, nxt: np.ndarray, names: List[str]) -> List[str]:
    path, node, seen = [names[u]], u, {u}
    for _ in range(len(names) + 1):
        node = int(nxt[node, u])
        path.append(names[node])
        if node == u or node in seen:
            break
        seen.add(node)
    return path
