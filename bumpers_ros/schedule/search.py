"""Best-first search over schedule prefixes (section 4.2.1) with ready-task thinning (4.2.2).

The front holds at most max(4, ln N^2) prefixes; each expansion keeps its best max(2, ln N)
extensions on the front and puts the others, and anything the front overflows, on a backup
queue of bounded size that the search falls back on when the front runs dry. The SDA gives
the ready tasks with their numbers; thinning keeps the tasks with dependents, the two
nearest deadlines, the two smallest state transitions and the two least slacks; critics
(section 4.7.3) prune and re-weight. The front is ordered by the prefix rating (the ETT of
4.7.1; where the deadline chain runs, the finish of a greedy completion that keeps it), the
search keeps to its favourite daughter unless the ETT says otherwise, a pairwise
window check refuses problems no order can meet, and time / expansion budgets end with the
best schedule so far (docs/scheduler.md, "The search"). Domain-independent: all state
questions go to the state objects through the problem's domain.
"""

from dataclasses import dataclass, field, replace
import heapq
import itertools
import math
import time as _time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from bumpers_ros.schedule.critics import CriticBoard
from bumpers_ros.schedule.rating import estimated_total_time, expansion_score, Features, Weights
from bumpers_ros.schedule.resources import ActiveRestriction, Transition
from bumpers_ros.schedule.sda import SDA

INF = math.inf
EPS = 1e-6
STRATEGIES = ('best', 'depth', 'score')
PROGRESS_AFTER = 2.0      # s of search before the first progress report
PROGRESS_EVERY = 2.0      # s between progress reports
PAIR_MAX = 3000           # tasks above which the pairwise check (N^2 travel) is skipped
PAIR_ROUNDS = 50          # rounds of pairwise window propagation at most
DIVES = 3                 # prefixes a budget's greedy completion starts from
TIE = 1e-6                # weight of the Figure 6.1 expansion score in the best-first key
DELAYED = 1e9             # score penalty of a sibling the delay-deadline critic sets aside
WALK_MAX = 200            # tasks above which the ETT walk is off by default (O(N^3) in all)


@dataclass
class SearchOptions:
    """Search limits (defaults from section 4.2.1) and switches."""

    front: Optional[int] = None          # max(4, ln N^2)
    bushiness: Optional[int] = None      # max(2, ln N)
    backup: Optional[int] = None         # max(4, ln N^2) x backup_factor
    backup_factor: int = 8
    thin: int = 2                        # per thinning criterion (section 4.2.2)
    max_expansions: Optional[int] = None  # 20 N + 200
    strategy: Optional[str] = None       # STRATEGIES (Searcher.select); None: best, loops depth
    optimize: Optional[bool] = None      # keep searching for a shorter schedule (N <= 40)
    optimize_expansions: Optional[int] = None   # 100 N + 500 in all when optimizing
    weights: Weights = field(default_factory=Weights)
    ett_bound: bool = True               # the ETT is never below the SDA's lower bound
    transpositions: bool = True          # drop a prefix whose state another reached sooner
    time_limit: Optional[float] = None   # s (wall clock); then the best so far
    pair_check: bool = True              # refuse pairs of tasks no order can fit (4.4)
    deadline_chain: bool = True          # deadline-chain critic and on-the-way rating (4.7)
    commitment: float = 0.03             # best: keep to the favourite within 3 % of ETT ...
    commitment_calm: float = 0.3         # ... 30 % until a deadline critic has fired
    ett_walk: Optional[bool] = None      # ETT: the chain-keeping greedy completion (4.7.1);
    #                                      None: with the deadline chain, N <= WALK_MAX
    progress: Optional[Callable[[Dict[str, object]], None]] = None   # called every 2 s

    def limits(self, n: int) -> Tuple[int, int, int, int]:
        """(front, bushiness, backup, max_expansions) for a problem of n tasks."""
        log_n = math.log(max(n, 1))
        front = self.front or max(4, int(math.ceil(2.0 * log_n)))
        bush = self.bushiness or max(2, int(math.ceil(log_n)))
        backup = self.backup or max(4, int(math.ceil(2.0 * log_n))) * self.backup_factor
        budget = self.max_expansions or 20 * n + 200
        return front, bush, backup, budget


@dataclass
class StepRecord:
    """One task placed on a prefix: its transition, times, numbers and reasons."""

    task: int
    transition: Transition
    arrive: float
    start: float
    end: float
    numbers: Tuple[float, float, float, float]   # prereq delay, state delay, deadline, RTT
    reasons: Tuple[str, ...]
    notes: Tuple[str, ...] = ()
    due: float = INF
    block: Optional[Tuple[int, int]] = None      # ends a condensed block: (length, times)


class Prefix:
    """A schedule prefix: parent link (no copied step list), world, SDA state, rating."""

    __slots__ = ('parent', 'step', 'world', 'sda', 'now', 'done', 'features', 'score',
                 'serial', 'pending', 'bound', 'walk')

    def __init__(self, parent, step, world, sda, now, done, features, pending):
        self.parent, self.step, self.world, self.sda = parent, step, world, sda
        self.now, self.done, self.features, self.pending = now, done, features, pending
        self.score, self.serial, self.bound = 0.0, 0, now
        self.walk = None          # the greedy completion's order from here (ett_walk)

    def steps(self) -> List[StepRecord]:
        """Return the steps from the first to this prefix's last."""
        out, node = [], self
        while node is not None and node.step is not None:
            out.append(node.step)
            node = node.parent
        return out[::-1]


@dataclass
class Candidate:
    """A ready task as the SDA reports it for one prefix."""

    task: int
    transition: Transition
    arrive: float
    ready: float
    start: float
    end: float
    due: float
    due_kind: str                 # 'absolute' | 'relative'
    prereq_delay: float
    reasons: List[str] = field(default_factory=list)
    rtt: float = 0.0
    child: Optional[Prefix] = None
    deadline_cost: float = math.nan   # slack it takes from the approaching deadline


@dataclass
class SearchOutcome:
    """What the search found and how hard it worked."""

    prefix: Optional[Prefix]
    reason: str
    stats: Dict[str, object]


class Searcher:
    """One search over a problem's SDA and domain."""

    def __init__(self, sda: SDA, domain, start_time: float, options: SearchOptions,
                 trace: Optional[Callable[[str], None]] = None):
        self.sda, self.domain, self.t0, self.options = sda, domain, start_time, options
        self.trace = trace
        self.board = CriticBoard(initial=options.weights)
        self.weights = self.board.weights()
        self.serial = itertools.count()
        self.failures: Dict[str, int] = {}
        n = len(sda)
        self.tasks = sda.tasks
        self.dur_lo = [t.duration.lower for t in self.tasks]
        self.has_pos = bool(sda.pos)
        self.verbose = n <= 30
        self.sampled = 0.0
        self.thinned = 0                  # ready tasks dropped by thinning (section 4.2.2)
        self.condenser = None
        self.alt_groups = self._alternative_groups()
        self.status = 'feasible'              # or 'budget_exhausted' (run)
        self.chain, self.chain_opens = False, False     # deadline-chain critic (run)
        self.walk = False                 # ETT from the greedy completion (run)
        self.walked = 0                   # steps walked by those completions
        # Loop condensation (chapter 5) extends the prefix it condensed: depth-first there.
        self.strategy = options.strategy or ('depth' if sda.loops else 'best')
        self.seen = {} if options.transpositions and not sda.loops else None
        self.timed = {sda.index[po.prerequisite] for po in sda.pos
                      if po.delay > EPS or math.isfinite(po.deadline)}
        self.noop = {j for lp in sda.loops.loops if lp.cycle
                     for j in [sda.index[lp.cycle]]} if sda.loops else set()
        self.fast = (not sda.pos and not any(sda.conditionals) and not sda.loops
                     and all(len(t.window.windows) == 1 for t in self.tasks)
                     and hasattr(domain, 'vector_delays')
                     and not domain.initial_world.restrictions)
        if self.fast:
            import numpy
            self.np = numpy
            self.v_open = numpy.array([t.window.opens for t in self.tasks], dtype=float)
            self.v_due = numpy.array([t.window.deadline for t in self.tasks], dtype=float)
            self.v_dur = numpy.array(self.dur_lo, dtype=float)
            finite = numpy.nonzero(numpy.isfinite(self.v_due))[0]
            self.edd = finite[numpy.argsort(self.v_due[finite], kind='stable')]
            self.travel = None            # task-to-task travel, built with the root (chain)

    def _alternative_groups(self) -> List[Tuple[frozenset, int]]:
        """Return the sets of alternative plans (4.5): (member tasks, shortest plan's size).

        A task of one plan makes the other plans' tasks evaporate; the tasks linked that way
        form one set, and a task's plan is the set less what it makes evaporate. Disjoint
        sets, so the remaining-task estimate subtracts each set once (4.7.1).
        """
        others: Dict[int, frozenset] = {}
        for j, conds in enumerate(self.sda.conditionals):
            for c in conds:
                if c.origin == 'alternative':
                    others[j] = others.get(j, frozenset()) | frozenset(
                        self.sda.index[n] for n in c.make_evaporate)
        group: Dict[int, frozenset] = {}
        for j, out in others.items():
            members = out | {j}
            for k in list(members):
                members |= group.get(k, frozenset())
            for k in members:
                group[k] = members
        found = []
        for members in {id(m): m for m in group.values()}.values():
            plans = {members - others[j] for j in members if j in others}
            found.append((members, min(len(p) for p in plans)))
        return found

    # --- the SDA's view of one prefix ---------------------------------------------------

    def ready(self, prefix: Prefix) -> Tuple[List[Candidate], Optional[Tuple[str, str]]]:
        """Ready tasks of a prefix (thinned), or a dead end (critic kind, message)."""
        if self.fast:
            return self._ready_fast(prefix)
        sda, state, now = self.sda, prefix.sda, prefix.now
        schedulable, counts = [], []
        for j in prefix.pending:
            cd = sda.countdown(state, j) if sda.column[j] else (-INF, INF, '')
            if cd is not None:
                schedulable.append(j)
                counts.append(cd)
        if not schedulable:
            return [], ('resource', 'no task is schedulable (waiting on each other)')
        transitions = self.domain.transitions(prefix.world, now,
                                              [self.tasks[j] for j in schedulable])
        out, blocked = [], []
        for j, (ready, due_rel, by), tr in zip(schedulable, counts, transitions):
            task = self.tasks[j]
            if tr is None:
                blocked.append(task.name)
                continue
            arrive = now + tr.lower
            start = task.window.earliest_start(max(arrive, ready), task.duration.lower)
            if start is not None and prefix.world.restrictions:
                start = self.held_state_allowed(prefix.world, task, start)
                if start == INF:
                    blocked.append(task.name)
                    continue
            if start is None:
                self._fail(task.name)
                return [], ('impending-deadline',
                            f'{task.name} can no longer be done inside its window '
                            f'(ends {task.window.deadline:g})')
            end = start + task.duration.lower
            due_abs = task.window.deadline_for(start)
            due, kind = (due_rel, 'relative') if due_rel < due_abs else (due_abs, 'absolute')
            if end > due + EPS:
                self._fail(task.name)
                return [], ('impending-deadline',
                            f'{task.name} cannot be done by its deadline {due:g} '
                            f'(earliest {end:g})')
            opens = task.window.earliest_start(now, 0.0)
            wait_ready = max(ready, now if opens is None else opens)
            out.append(Candidate(j, tr, arrive, ready, start, end, due, kind,
                                 max(0.0, wait_ready - now)))
        if not out:
            return [], ('resource', 'no legal state transition into any ready task '
                        f'({", ".join(blocked[:5])})')
        if self.options.ett_bound:    # waits overlap: the bound accounts for them (4.7.1)
            lower = [c.transition.lower for c in out]
            if prefix.world.restrictions:     # a restriction's wait is one wait, not a step
                opt = self.domain.optimistic_delays(prefix.world,
                                                    [self.tasks[c.task] for c in out])
                lower = [min(a, b) for a, b in zip(lower, opt)]
            self.sampled = sum(d + self.dur_lo[c.task] for d, c in zip(lower, out)) / len(out)
        else:
            self.sampled = sum(c.end - now for c in out) / len(out)
        return self.thin(out, now), None

    def _ready_fast(self, prefix: Prefix) -> Tuple[List[Candidate], Optional[Tuple[str, str]]]:
        """Return the same for problems without POs and with one window per task, vectorized."""
        np = self.np
        now = prefix.now
        idx = np.fromiter(prefix.pending, dtype=np.int64, count=len(prefix.pending))
        delay = self.domain.vector_delays(prefix.world, idx)
        arrive = now + delay
        start = np.maximum(arrive, self.v_open[idx])
        end = start + self.v_dur[idx]
        due = self.v_due[idx]
        late = end > due + EPS
        if late.any():
            j = int(idx[int(np.argmax(late))])
            self._fail(self.tasks[j].name)
            return [], ('impending-deadline',
                        f'{self.tasks[j].name} cannot be done by its deadline '
                        f'{self.v_due[j]:g} (earliest {float(end[np.argmax(late)]):g})')
        self.sampled = float(np.mean(delay + self.v_dur[idx]) if self.options.ett_bound
                             else np.mean(end - now))
        k = self.options.thin
        way, first = self._on_the_way(idx, delay, end, now) if self.chain else (None, -1)
        picks: Dict[int, List[str]] = {}
        if len(idx) == 1:
            picks[0] = ['only-choice']
        else:
            criteria = [('closest-dl', due), ('min-state-change', delay), ('best-dd', due - end)]
            if way is not None:
                criteria.append(('on-the-way', way))
            for reason, key in criteria:
                m = min(k, len(idx))
                order = np.argpartition(key, m - 1)[:m] if len(idx) > m else range(len(idx))
                for p in order:
                    picks.setdefault(int(p), []).append(reason)
            if prefix.walk is not None and len(prefix.walk[1]):
                p = np.nonzero(idx == prefix.walk[1][0])[0]
                if len(p):
                    picks.setdefault(int(p[0]), []).append('walk')
        self.thinned += len(idx) - len(picks)
        out = []
        for p, reasons in sorted(picks.items()):
            j = int(idx[p])
            tr = self.domain.transitions(prefix.world, now, [self.tasks[j]])[0]
            opens = float(self.v_open[j])
            out.append(Candidate(j, tr, float(arrive[p]), -INF, float(start[p]), float(end[p]),
                                 float(due[p]), 'absolute', max(0.0, opens - now), reasons))
            if way is not None:
                out[-1].deadline_cost = max(0.0, float(way[p])) if p != first and \
                    float(due[first] - end[first]) < self.horizon() else 0.0
        return out, None

    def horizon(self) -> float:
        """Slack below which the approaching deadline counts (Figure 6.1's 3 x factor)."""
        return 3.0 * self.weights.approaching_deadline

    def _on_the_way(self, idx, delay, end, now):
        """Return the time each ready task adds before the approaching deadline (4.7.2).

        The approaching deadline is the ready task due first; going to task c first reaches
        it at ``end_c + trip c -> it`` instead of ``now + direct trip``: the difference is the
        slack c takes from it (0 for a task on the way). Returns (those times, its position).
        """
        due = self.v_due[idx]
        first = int(self.np.argmin(due))
        if not math.isfinite(float(due[first])):
            return None, -1
        u = int(idx[first])
        return end + self.travel[idx, u] - (now + float(delay[first])), first

    def thin(self, cands: List[Candidate], now: float) -> List[Candidate]:
        """Section 4.2.2: keep dependents, nearest deadlines, smallest delays, least slack."""
        k = self.options.thin
        if len(cands) == 1:
            cands[0].reasons.append('only-choice')
            return cands
        keep: Dict[int, Candidate] = {}

        def mark(items, reason):
            for c in items:
                c.reasons.append(reason)
                keep[c.task] = c
        mark([c for c in cands if self.sda.dependents[c.task]], 'dependents')
        finite = [c for c in cands if math.isfinite(c.due)]
        mark(sorted(finite, key=lambda c: c.due)[:k], 'closest-dl')
        mark(sorted(cands, key=lambda c: c.transition.lower)[:k], 'min-state-change')
        mark(sorted(finite, key=lambda c: c.due - c.end)[:k], 'best-dd')
        if not keep:
            mark(cands[:k], 'first')
        self.thinned += len(cands) - len(keep)
        return sorted(keep.values(), key=lambda c: c.task)

    def held_state_allowed(self, world, task, start: float) -> Optional[float]:
        """Start the task when no filter restriction forbids its state while it runs (3.2.2).

        A filter tests the final state of its property; a restriction that comes into force
        before the task is done (a MAY-START trigger) also applies. A time release makes the
        task wait for it (None: no window is left), a task release forbids it (``inf``).
        """
        needs = getattr(task.state, 'requires', None) or {}
        for _ in range(len(world.restrictions) + 1):
            if start is None:
                return None
            end = start + task.duration.lower
            moved = start
            for a in world.restrictions:
                r = a.restriction
                if r.action != 'filter' or r.property not in needs or \
                        not (a.since < end - EPS and a.until > start + EPS):
                    continue
                if r.allows(world.get(r.property), needs[r.property]):
                    continue
                if not math.isfinite(a.until):
                    return INF
                moved = max(moved, a.until)
            if moved == start:
                return start
            start = task.window.earliest_start(moved, task.duration.lower)
        return start

    # --- children -------------------------------------------------------------------------

    def make_child(self, prefix: Prefix, c: Candidate) -> Prefix:
        """Extend a prefix with a candidate: update the world and the SDA."""
        task = self.tasks[c.task]
        world = prefix.world
        # Releases by this task come first (the task may need the released resource).
        released = [a for a in world.restrictions
                    if a.restriction.release == ('task', task.name)]
        if released:
            world = world.evolve(restrictions=[a for a in world.restrictions
                                               if a not in released])
        world = task.state.update(world, c.start, c.end, c.transition, self.domain)
        sda_state, triggered, notes = self.sda.schedule(prefix.sda, c.task, c.end)
        if triggered:
            extra = []
            for r, since in triggered:
                until = INF
                if r.release and r.release[0] == 'rel-time':
                    until = since + float(r.release[1])
                elif r.release and r.release[0] == 'abs-time':
                    until = float(r.release[1])
                extra.append(ActiveRestriction(r, since, until))
            world = world.evolve(restrictions=world.restrictions + tuple(extra))
        world = world.expire(c.end)
        if self.sda.loops:
            complete = self.sda.complete
            pending = [j for j in prefix.pending if j not in sda_state.evaporated
                       and not complete(sda_state, j)]
        elif notes or len(sda_state.finished) != len(prefix.sda.finished) + 1:
            pending = [j for j in prefix.pending
                       if j != c.task and j not in sda_state.finished
                       and j not in sda_state.evaporated]
        else:
            pending = [j for j in prefix.pending if j != c.task]
        step = StepRecord(c.task, c.transition, c.arrive, c.start, c.end,
                          (c.prereq_delay, c.transition.lower, c.due - prefix.now, c.rtt),
                          tuple(c.reasons), tuple(notes), c.due)
        child = Prefix(prefix, step, world, sda_state, c.end, prefix.done + 1, None, pending)
        child.serial = next(self.serial)
        return child

    def dead_end(self, prefix: Prefix) -> Optional[Tuple[str, str]]:
        """Update-deadline check: tell whether some remaining task must miss its deadline.

        Uses the domain's optimistic transitions (lower bounds), the countdowns of finished
        prerequisites and chains through unfinished ones; returns (column, message).
        """
        pending = prefix.pending
        if not pending:
            return None
        if self.fast:
            np = self.np
            idx = np.fromiter(pending, dtype=np.int64, count=len(pending))
            delays = self.domain.vector_delays(prefix.world, idx, optimistic=True)
            start = np.maximum(prefix.now + delays, self.v_open[idx])
            ends = start + self.v_dur[idx]
            late = ends > self.v_due[idx] + EPS
            if not late.any():
                prefix.bound = max(prefix.now, float(ends.max()))
                return None
            k = int(np.argmax(late))
            j = int(idx[k])
            self._fail(self.tasks[j].name, prefix)
            return 'absolute', (f'{self.tasks[j].name} can no longer meet its deadline '
                                f'{self.v_due[j]:g} (earliest {float(ends[k]):g})')
        tasks = [self.tasks[j] for j in pending]
        if self.noop:                 # cycle-tasks (loops): no state, no delay
            real = [t for t in tasks if t.index not in self.noop]
            found = iter(self.domain.optimistic_delays(prefix.world, real))
            opt = [0.0 if t.index in self.noop else next(found) for t in tasks]
        else:
            opt = self.domain.optimistic_delays(prefix.world, tasks)
        now, sda = prefix.now, self.sda
        earliest: Dict[int, float] = {}
        bound = now
        for j, task, d in zip(pending, tasks, opt):
            if d == INF:             # the state object says its state is out of reach for good
                self._fail(task.name, prefix)
                return 'absolute', f'{task.name} can no longer reach its state'
            base = now + d
            due_rel = INF
            if self.has_pos and sda.column[j]:
                base, due_rel = self._chain_bound(prefix, j, base, earliest)
            if base == INF:
                continue
            start = task.window.earliest_start(base, task.duration.lower)
            if start is None:
                self._fail(task.name, prefix)
                return 'absolute', (f'{task.name} can no longer be done inside its window '
                                    f'(earliest {base:g}, ends {task.window.deadline:g})')
            end = start + task.duration.lower
            if end > due_rel + EPS:
                self._fail(task.name, prefix)
                return 'relative', (f'{task.name} misses a relative deadline at {due_rel:g} '
                                    f'(earliest {end:g})')
            bound = max(bound, end)
        prefix.bound = bound
        return None

    def _chain_bound(self, prefix: Prefix, j: int, base: float,
                     memo: Dict[int, float]) -> Tuple[float, float]:
        """Earliest start of j through its POs, and its relative due time."""
        sda, state = self.sda, prefix.sda
        due = INF
        stack = [(j, False)]
        while stack:
            node, expanded = stack.pop()
            if node in memo and not expanded:
                continue
            waiting = []
            b = base if node == j else prefix.now
            for k in sda.column[node]:
                if not sda.is_active(state, k) or sda.lag[k]:
                    continue
                i = sda.po_ends[k][0]
                po = sda.pos[k]
                end = state.finished.get(i)
                if end is not None:
                    b = max(b, end + po.delay)
                    if node == j:
                        due = min(due, end + po.deadline)
                elif i not in state.evaporated:
                    if i in memo:
                        b = max(b, memo[i] + self.dur_lo[i] + po.delay)
                    else:
                        waiting.append(i)
            if waiting and not expanded:
                stack.append((node, True))
                stack.extend((i, False) for i in waiting)
                continue
            memo[node] = max(b, self.tasks[node].window.opens)
        return memo[j], due

    # --- rating ---------------------------------------------------------------------------

    def rtt(self, prefix: Prefix, cands: List[Candidate]) -> None:
        """Resource tour time over the ready tasks starting with each candidate (4.7.2)."""
        if len(cands) == 1:
            cands[0].rtt = cands[0].transition.lower
            return
        tasks = [self.tasks[c.task] for c in cands]
        for k, c in enumerate(cands):
            others = [t for t in tasks[:k] + tasks[k + 1:] if t.index not in self.noop]
            c.rtt = c.transition.lower + self.domain.tour_time(c.child.world, c.end, others)

    def remaining_estimate(self, prefix: Prefix) -> int:
        """Count the tasks still to do, an undecided set of alternatives as its shortest plan.

        Section 4.7.1: exclusive disjunct task sets make the count uncertain.
        """
        remaining = len(prefix.pending)
        if self.alt_groups:
            pending = set(prefix.pending)
            for members, shortest in self.alt_groups:
                if members <= pending:
                    remaining -= len(members) - shortest
        return remaining

    def rate(self, prefix: Prefix, c: Candidate, sampled: float) -> None:
        """Attach Features and the Figure 6.1 score to the candidate's child."""
        child = c.child
        remaining = self.remaining_estimate(child)
        ett = estimated_total_time(child.now, self.t0, child.done, remaining, sampled)
        if self.options.ett_bound:
            ett = max(ett, child.bound)
        parent_ett = prefix.features.ett if prefix.features else ett
        waste = max(0.0, c.prereq_delay - c.transition.lower)
        deadline = c.due - prefix.now - self.dur_lo[c.task] - waste
        child.features = Features(c.prereq_delay, c.transition.lower, deadline, c.rtt,
                                  self.sda.dependents[c.task],
                                  self.domain.score(prefix.world, self.tasks[c.task]),
                                  ett, parent_ett - ett, sampled, c.deadline_cost)
        child.score = expansion_score(child.features, self.weights)

    def select(self, p: Prefix) -> float:
        """Return the key of the front's order (higher first).

        ``best`` (section 4.2.1): the prefix rating of 4.7.1, the ETT (never below the SDA's
        lower bound) corrected by its trend, with the expansion rating of Figure 6.1 only
        breaking ties; ``depth``: the deepest prefix first, the Figure 6.1 score breaking
        ties (greedy, backtracks only at dead ends); ``score``: the Figure 6.1 score alone.
        """
        strategy = self.strategy
        if strategy == 'depth':
            return p.done * 1e9 + p.score
        if strategy == 'score' or p.features is None:
            return p.score
        w = self.weights
        rating = -w.ett * p.features.ett + w.ett_trend * p.features.ett_trend
        key = rating + TIE * (p.score - rating)
        return key - 1e12 if p.score < -0.5 * DELAYED else key     # delay-deadline critic

    def commitment(self) -> float:
        """ETT margin within which the search keeps to its favourite daughter (4.2.1).

        Wide (``commitment_calm``) until a deadline or impending-deadline critic fires, then
        ``commitment``: where deadlines bite, the front's ratings count for more.
        """
        f = self.board.fired
        if f.get('deadline', 0) + f.get('impending-deadline', 0) == 0:
            return self.options.commitment_calm
        return self.options.commitment

    def _transposed(self, p: Prefix) -> bool:
        """Tell whether another prefix reached the same state no later; remember this one if not.

        Same state: the same tasks done and evaporated, POs on, world and restrictions; no later
        means its time and the ends of tasks with timed POs are no later.
        """
        st = p.sda
        key = hash((frozenset(st.finished), st.evaporated, st.active,     # 64 bits: memory
                    repr(sorted(p.world.values.items(), key=lambda kv: kv[0])),
                    repr(p.world.restrictions)))
        ends = tuple(v for j, v in sorted(st.finished.items()) if j in self.timed)
        old = self.seen.get(key)
        if old is not None and old[0] <= p.now + EPS and \
                all(a <= b + EPS for a, b in zip(old[1], ends)):
            return True
        self.seen[key] = (p.now, ends)
        return False

    def _fail(self, name: str, prefix: Optional[Prefix] = None) -> None:
        self.failures[name] = self.failures.get(name, 0) + 1
        if prefix is not None:
            prefix.sda = self.sda.fail(prefix.sda, self.sda.index[name])

    def _say(self, text: str) -> None:
        if self.trace is not None:
            self.trace(text)

    # --- the search loop ----------------------------------------------------------------

    def run(self) -> SearchOutcome:
        """Search until a complete schedule is found or the space is exhausted."""
        sda = self.sda
        n = len(sda)
        front_max, bush, backup_max, budget = self.options.limits(n)
        if sda.loops and self.options.max_expansions is None:    # every planned iteration
            steps = sum((t.repeat[1] if t.repeat else 1) for t in sda.tasks)
            budget = self.options.limits(steps)[3]
        cpu0 = _time.process_time()
        root = Prefix(None, None, self.domain.initial_world, sda.initial(), self.t0, 0, None,
                      sda.pending(sda.initial()))
        stats = {'prefixes_expanded': 0, 'backtracks': 0, 'prefixes_generated': 1,
                 'front_size': front_max, 'bushiness': bush, 'backup_size': backup_max,
                 'dropped': 0}
        for line in self.weights.lines():
            self._say(line)
        if not root.pending:
            return self._outcome(root, '', stats, cpu0)
        bad = self.dead_end(root)
        if bad:
            return self._outcome(None, f'infeasible: {bad[1]}', stats, cpu0)
        clash = self.pair_conflict(root) if self.options.pair_check else None
        if self.fast and self.options.deadline_chain and 2 <= n <= PAIR_MAX:
            self._travel_matrix(root.world)
            self.chain_opens = bool((self.v_open > root.now).any())
            self.chain = True
            walk = self.options.ett_walk
            self.walk = (n <= WALK_MAX if walk is None else walk) and \
                not self.chain_opens and self.strategy == 'best'
            if self.walk:
                rank = self.np.full(n, n, dtype=self.np.int64)
                rank[self.edd] = self.np.arange(len(self.edd))
                self.edd_rank = rank
        if clash:
            return self._outcome(None, f'infeasible: {clash}', stats, cpu0)
        front: List[Prefix] = [root]
        backup: List[Tuple[float, int, Prefix]] = []      # min-heap on (score, serial)
        last = None
        reason = 'infeasible: no schedule meets every constraint'
        optimize = self.options.optimize
        if optimize is None:       # structured problems; workstation tours use improve.py
            optimize = n <= 40 and bool(sda.pos or any(sda.conditionals)) and not sda.loops
        extra = self.options.optimize_expansions or 100 * n + 500
        best_done: Optional[Prefix] = None
        limit, progress = self.options.time_limit, self.options.progress
        clock0 = _time.monotonic()
        next_report = clock0 + PROGRESS_AFTER
        exhausted = False
        favourite: Optional[Prefix] = None
        stats['pruned'] = 0
        stats['solutions'] = 0
        stats['backup_used'] = 0
        stats['front_overflow'] = 0
        while True:
            if not front:
                if not backup:
                    break
                best = max(backup, key=lambda e: (e[0], -e[1]))
                backup.remove(best)
                heapq.heapify(backup)
                front.append(best[2])
                stats['backup_used'] += 1
            if best_done is not None and stats['prefixes_expanded'] >= extra:
                break
            if best_done is None and stats['prefixes_expanded'] >= budget:
                reason = f'infeasible: search budget of {budget} expansions exhausted'
                exhausted = True
                break
            wall = _time.monotonic()
            if limit is not None and wall - clock0 >= limit:
                reason = f'infeasible: time limit of {limit:g} s reached'
                exhausted = True
                break
            if progress is not None and wall >= next_report:
                next_report = wall + PROGRESS_EVERY
                progress({'elapsed': round(wall - clock0, 3),
                          'prefixes_expanded': stats['prefixes_expanded'],
                          'front': len(front), 'backup': len(backup),
                          'deepest': max((p.done for p in front), default=0), 'tasks': n,
                          'best_finish': None if best_done is None else best_done.now})
            k = max(range(len(front)), key=lambda i: (self.select(front[i]), -front[i].serial))
            if favourite is not None and self.strategy == 'best' and front[k] is not favourite:
                # 4.2.1: keep to the first intuition (the best-rated daughter) unless another
                # prefix's ETT is markedly better
                f = next((i for i, p in enumerate(front) if p is favourite), None)
                if f is not None and favourite.features.ett <= \
                        front[k].features.ett * (1.0 + self.commitment()) + EPS:
                    k = f
            if best_done is not None and front[k].bound >= best_done.now - EPS:
                front.pop(k)
                stats['pruned'] += 1
                continue
            prefix = front.pop(k)
            if self.condenser is not None:
                prefix = self.condenser.check(prefix)
                if not prefix.pending:           # condensation finished the schedule
                    if best_done is None or prefix.now < best_done.now - EPS:
                        best_done = prefix
                        stats['solutions'] += 1
                        stats.setdefault('first_finish', round(prefix.now, 6))
                        stats.setdefault('first_solution_expansions',
                                         stats['prefixes_expanded'])
                    if not optimize:
                        return self._outcome(best_done, '', stats, cpu0)
                    continue
            stats['prefixes_expanded'] += 1
            if last is not None and prefix.parent is not last:
                stats['backtracks'] += 1
            last = prefix
            it = stats['prefixes_expanded']
            self._say(f'|{it}|')
            if self.verbose and self.trace:
                self._trace_prefix(prefix)
            children, critic = self.expand(prefix)
            changed = False
            if self.board.tick():
                changed = True
            if critic:
                kind, column, message = critic
                self._say(f'Dead end, {kind} critic ({column}): {message}')
                reason = f'infeasible: {message}'
                changed = self.board.fire(kind, column) or changed
            if changed:
                self.weights = self.board.weights()
                for p in front:
                    if p.features:
                        p.score = expansion_score(p.features, self.weights)
                for _, _, p in backup:
                    if p.features:
                        p.score = expansion_score(p.features, self.weights)
                backup = [(self.select(p), serial, p) for _, serial, p in backup]
                heapq.heapify(backup)
                self._say('\n'.join(self.weights.lines()))
            stats['prefixes_generated'] += len(children)
            complete = [c for c in children if not c.pending]
            if complete:
                best = min(complete, key=lambda p: (p.now, -p.score, p.serial))
                if best_done is None or best.now < best_done.now - EPS:
                    best_done = best
                    stats['solutions'] += 1
                    stats.setdefault('first_finish', round(best.now, 6))
                    stats.setdefault('first_solution_expansions', stats['prefixes_expanded'])
                    self._say(f'Complete schedule finishing at {best.now:g}')
                if not optimize:
                    return self._outcome(best_done, '', stats, cpu0)
                children = [c for c in children if c.pending]
            if best_done is not None:
                children = [c for c in children if c.bound < best_done.now - EPS]
            if self.seen is not None:
                fresh = [c for c in children if not self._transposed(c)]
                stats['transpositions'] = stats.get('transpositions', 0) + \
                    len(children) - len(fresh)
                children = fresh
            if self.walk:
                children.sort(key=lambda p: (p.score < -0.5 * DELAYED, -self.select(p),
                                             p.serial))
            else:
                children.sort(key=lambda p: (-p.score, p.serial))
            favourite = children[0] if children and children[0].score > -0.5 * DELAYED \
                else None
            keep, spill = children[:bush], children[bush:]
            front.extend(keep)
            if len(front) > front_max:
                front.sort(key=lambda p: (p is not favourite, -self.select(p), p.serial))
                spill.extend(front[front_max:])
                stats['front_overflow'] += len(front) - front_max
                del front[front_max:]
            for p in spill:
                heapq.heappush(backup, (self.select(p), p.serial, p))
            while len(backup) > backup_max:
                heapq.heappop(backup)
                stats['dropped'] += 1
        if exhausted:                  # best so far: the schedule found, or a greedy dive
            self.status = 'budget_exhausted'
            if best_done is None:
                starts = front + [p for _, _, p in backup]
                grace = None if limit is None else clock0 + 1.5 * limit + 1.0
                best_done = self._dive(starts, stats, grace)
        if best_done is not None:
            return self._outcome(best_done, '', stats, cpu0)
        if self.failures:
            worst = sorted(self.failures.items(), key=lambda kv: -kv[1])[:3]
            reason += ' (most failed: ' + ', '.join(f'{k} x{v}' for k, v in worst) + ')'
        return self._outcome(None, reason, stats, cpu0)

    def pair_conflict(self, root: Prefix) -> Optional[str]:
        """Window propagation over pairs of tasks (4.4): prove infeasibility before the search.

        For problems where every task must be done (no POs, alternatives or loops) and the
        domain gives travel vectors (metric: shortest paths): if i done at its earliest and
        then the trip to j misses j's deadline, j must precede i, so i cannot end before j's
        earliest end plus the trip back. Earliest ends are raised to a fixpoint; a pair that
        fits in neither order, or a task pushed past its deadline, refutes the problem.
        O(N^2) numpy per round.
        """
        sda, domain = self.sda, self.domain
        if sda.pos or any(sda.conditionals) or sda.loops or \
                not 2 <= len(self.tasks) <= PAIR_MAX or \
                not hasattr(domain, 'vector_delays') or domain.initial_world.restrictions:
            return None
        import numpy as np
        n, tasks = len(self.tasks), self.tasks
        idx = np.arange(n, dtype=np.int64)
        world0 = root.world
        direct = domain.vector_delays(world0, idx, optimistic=True)
        dur = np.array(self.dur_lo, dtype=float)
        opens = np.array([t.window.opens for t in tasks], dtype=float)
        due = np.array([t.window.deadline for t in tasks], dtype=float)
        first = [t.window.earliest_start(root.now + float(d), t.duration.lower)
                 for t, d in zip(tasks, direct)]
        if any(f is None for f in first):
            return None                   # the root's own check reports that task
        end = np.array(first, dtype=float) + dur
        travel = self._travel_matrix(world0)
        for _ in range(PAIR_ROUNDS):
            late = np.maximum(end[:, None] + travel, opens[None, :]) + dur[None, :] \
                > due[None, :] + EPS                  # late[i, j]: i before j misses j
            np.fill_diagonal(late, False)
            both = np.argwhere(late & late.T)
            if len(both):
                i, j = (int(v) for v in both[0])
                return (f'{tasks[i].name} and {tasks[j].name} cannot both be done: after '
                        f'{tasks[i].name} (done {end[i]:g} at the earliest) {tasks[j].name} '
                        f'misses {due[j]:g}, and after {tasks[j].name} (done {end[j]:g}) '
                        f'{tasks[i].name} misses {due[i]:g}')
            # late[i, j]: j comes before i, so i starts after j's end and the trip j -> i
            before = np.where(late, end[None, :] + travel.T, -INF).max(axis=1)
            moved = np.nonzero(before + dur > end + EPS)[0]
            if not len(moved):
                return None
            for i in moved:
                start = tasks[i].window.earliest_start(float(before[i]), float(dur[i]))
                if start is None:
                    return (f'{tasks[i].name} cannot be done inside its window: the tasks that '
                            f'must precede it end {before[i]:g} at the earliest (deadline '
                            f'{due[i]:g})')
                end[i] = start + dur[i]
        return None

    def _travel_matrix(self, world0):
        """Optimistic travel between every pair of task states (rows: from), built once."""
        if getattr(self, 'travel', None) is None:
            import numpy as np
            domain = self.domain
            idx = np.arange(len(self.tasks), dtype=np.int64)
            self.travel = np.stack([
                domain.vector_delays(t.state.update(world0, 0.0, 0.0, None, domain), idx,
                                     optimistic=True) for t in self.tasks])
        return self.travel

    def chain_lateness(self, prefix: Prefix) -> float:
        """Return how late the remaining deadlines fall when met one after another (4.7.3).

        The update-deadline check asks whether each remaining task can still be reached on
        its own; this asks whether the robot can still meet them all when it goes to them in
        deadline order from the prefix's state (travel and durations chained, no waits but
        the windows' openings). 0 means a completion exists that meets every deadline; more
        means that completion misses one by that much (others may still meet them all).
        Fast problems only (one window per task, travel vectors).
        """
        return max(0.0, -self.chain_slack(prefix))

    def chain_slack(self, prefix: Prefix) -> float:
        """Return the least slack of the deadline chain (chain_lateness; inf: no deadline)."""
        np = self.np
        mask = np.zeros(len(self.tasks), dtype=bool)
        mask[np.fromiter(prefix.pending, dtype=np.int64, count=len(prefix.pending))] = True
        seq = self.edd[mask[self.edd]]
        if not len(seq):
            return INF
        first = float(self.domain.vector_delays(prefix.world, seq[:1], optimistic=True)[0])
        legs = self.travel[seq[:-1], seq[1:]]
        if self.chain_opens:
            t, late = prefix.now, -INF
            steps = np.concatenate(([first], legs))
            for j, leg in zip(seq.tolist(), steps.tolist()):
                t = max(t + leg, self.v_open[j]) + self.v_dur[j]
                late = max(late, t - self.v_due[j])
            return -late
        ends = prefix.now + first + np.concatenate(([0.0], np.cumsum(legs))) + \
            np.cumsum(self.v_dur[seq])
        return -float((ends - self.v_due[seq]).max())

    def _dive(self, starts: List[Prefix], stats: Dict[str, object],
              until: Optional[float]) -> Optional[Prefix]:
        """Complete the best prefixes left greedily, no backtracking (a budget's answer)."""
        starts = sorted(starts, key=lambda p: (-self.select(p), p.serial))[:DIVES]
        for prefix in starts:
            while prefix is not None and prefix.pending:
                if until is not None and _time.monotonic() > until:
                    return None
                if self.condenser is not None:
                    prefix = self.condenser.check(prefix)
                    if not prefix.pending:
                        break
                children, critic = self.expand(prefix)
                stats['dive_expansions'] = stats.get('dive_expansions', 0) + 1
                prefix = max(children, key=lambda p: (self.select(p), -p.serial),
                             default=None)
            if prefix is not None:
                self._say(f'Budget exhausted: greedy completion finishing at {prefix.now:g}')
                return prefix
        return None

    def expand(self, prefix: Prefix) -> Tuple[List[Prefix], Optional[Tuple[str, str, str]]]:
        """Return the feasible, rated daughters of a prefix, or a dead end.

        A dead end comes back as (critic, Table 4.1 column, message).
        """
        cands, dead = self.ready(prefix)
        if dead:
            kind, message = dead
            if kind == 'impending-deadline':
                return [], ('impending-deadline', 'absolute', message)
            return [], ('resource', 'resource', message)
        sampled = self.sampled
        cands = self._potential_deadline(cands)
        children = []
        failure = None
        for c in cands:
            c.child = self.make_child(prefix, c)
        live = []
        for c in cands:
            bad = self.dead_end(c.child)
            if bad:
                failure = bad
                self._say(f'  {self.tasks[c.task].name}: {bad[1]}')
                continue
            live.append(c)
        if not live:
            if failure:
                return [], ('deadline', failure[0], failure[1])
            return [], ('resource', 'resource', 'no feasible expansion')
        if failure and self.chain:
            # The deadline chain watches these deadlines: a daughter that breaks one is a
            # pruned expansion (potential-deadline), not a dead end of the search.
            self.board.fire('potential-deadline')
        elif failure:
            self.board.fire('deadline', failure[0])
            self.weights = self.board.weights()
        urgent = [c for c in live if abs(c.due - c.end) <= EPS and len(live) > 1]
        self.rtt(prefix, live)
        low = min(c.rtt for c in live)
        for c in live:
            if len(live) > 1 and c.rtt <= low + EPS:
                c.reasons.insert(0, 'lowest-rtt')
            step = c.child.step
            step.reasons = tuple(c.reasons)
            step.numbers = step.numbers[:3] + (c.rtt,)
        for c in live:
            self.rate(prefix, c, sampled)
            children.append(c.child)
        self._trace_ready(live, prefix.now)
        if self.chain and len(live) > 1:
            self._deadline_chain(prefix, live)
        if self.walk:
            self._walk_ratings(prefix, live)
        if urgent:
            self.board.fire('delay-deadline')
            for c in live:
                if c not in urgent:
                    c.child.score -= DELAYED      # kept for the backup queue only
        return children, None

    def _daughters_chain_lateness(self, prefix: Prefix, live: List[Candidate]) -> List[float]:
        """Return chain_lateness of each daughter from the parent's chain, O(N) in all.

        A daughter's chain is the parent's less its task: the ends before that task move by
        the trip to the chain's head, those after it also by the shortcut and the duration,
        so prefix and suffix minima of the parent's slack terms give each daughter's.
        """
        np = self.np
        mask = np.zeros(len(self.tasks), dtype=bool)
        mask[np.fromiter(prefix.pending, dtype=np.int64, count=len(prefix.pending))] = True
        seq = self.edd[mask[self.edd]]
        m = len(seq)
        where = {int(j): i for i, j in enumerate(seq.tolist())} if m else {}
        legs = self.travel[seq[:-1], seq[1:]]
        cum = np.concatenate(([0.0], np.cumsum(legs)))           # trip from the head to i
        terms = self.v_due[seq] - cum - np.cumsum(self.v_dur[seq])  # slack + start of chain
        before = np.minimum.accumulate(np.concatenate(([INF], terms)))[:m]   # min over i < k
        after = np.concatenate((np.minimum.accumulate(terms[::-1])[::-1][1:], [INF]))  # i > k
        out = []
        for c in live:
            j, t0 = c.task, c.child.now
            k = where.get(j)
            if k is None:
                slack = float(terms.min()) - t0 - self.travel[j, seq[0]] if m else INF
            elif m == 1:
                slack = INF
            else:
                head = seq[1] if k == 0 else seq[0]
                start = t0 + float(self.travel[j, head])
                slack = float(before[k]) - start
                if k < m - 1:
                    gain = float(self.v_dur[j]) + (float(legs[0]) if k == 0 else
                                                   float(legs[k - 1] + legs[k]
                                                         - self.travel[seq[k - 1], seq[k + 1]]))
                    slack = min(slack, float(after[k]) - start + gain)
            out.append(max(0.0, -slack))
        return out

    def _walk_ratings(self, prefix: Prefix, live: List[Candidate]) -> None:
        """Rate the daughters by their greedy completion under the deadline chain (4.7.1).

        The ETT of a daughter becomes the finish of its walk (``_walks``), an actual
        completion, so the ETTs of prefixes of different depths compare. The daughter the
        parent's own walk goes to next has the rest of that walk (the walk is deterministic);
        the others walk afresh, together. Daughters the chain set aside keep their ETT.
        """
        parent_ett = prefix.features.ett if prefix.features else None
        walk = prefix.walk
        fresh = []
        for c in live:
            child = c.child
            if child.score < -0.5 * DELAYED:
                continue
            if walk is not None and len(walk[1]) and int(walk[1][0]) == c.task:
                child.walk = (walk[0], walk[1][1:])
            else:
                fresh.append(child)
        for child, found in zip(fresh, self._walks(fresh)):
            child.walk = found
        for c in live:
            child = c.child
            if child.walk is None:
                continue
            finish = child.walk[0]
            if not math.isfinite(finish):
                child.walk = None
                continue
            ett = max(finish, child.bound)
            trend = (parent_ett if parent_ett is not None else ett) - ett
            child.features = replace(child.features, ett=ett, ett_trend=trend)
            child.score = expansion_score(child.features, self.weights)

    def _walks(self, starts: List[Prefix]) -> List[Tuple[float, object]]:
        """Return the finish and order of each prefix's greedy completion (inf: none).

        Each step goes to the nearest remaining task after which the deadline chain
        (chain_lateness: the remaining tasks in deadline order) still meets every deadline;
        the chain's head always does while the prefix's chain does, so the walk completes
        whenever the chain says it can. Prefixes with the same number of tasks left (the
        daughters of one prefix) walk together, one numpy step for all, O(N) per step: the
        nearest task is taken at once when the chain's least slack covers its detour, else
        every task's chain is checked (prefix and suffix minima, as _daughters_chain_lateness).
        """
        np = self.np
        out: List[Tuple[float, object]] = [(INF, None)] * len(starts)
        groups: Dict[int, List[int]] = {}
        for i, p in enumerate(starts):
            groups.setdefault(len(p.pending), []).append(i)
        travel, due, dur = self.travel, self.v_due, self.v_dur
        for m, rows in groups.items():
            group = [starts[i] for i in rows]
            r = len(group)
            seq = np.array([sorted(p.pending, key=lambda j: self.edd_rank[j]) for p in group],
                           dtype=np.int64).reshape(r, m)
            cur = np.array([p.step.task for p in group], dtype=np.int64)
            now = np.array([p.now for p in group], dtype=float)
            alive = np.ones(r, dtype=bool)
            order = np.empty((r, m), dtype=np.int64)
            rr = np.arange(r)
            for step in range(m):
                k = m - step
                trip = travel[cur[:, None], seq]
                t0 = now[:, None] + trip + dur[seq]
                pick = np.argmin(trip, axis=1)
                if k > 1:
                    legs = travel[seq[:, :-1], seq[:, 1:]]
                    cum = np.zeros((r, k))
                    np.cumsum(legs, axis=1, out=cum[:, 1:])
                    terms = due[seq] - cum - np.cumsum(dur[seq], axis=1)
                    to_head = now + travel[cur, seq[:, 0]]
                    # the detour the nearest task puts before the chain (none: the head)
                    detour = t0[rr, pick] + travel[seq[rr, pick], seq[:, 0]] - to_head
                    detour[pick == 0] = 0.0
                    if not (terms.min(axis=1) - to_head >= detour - EPS).all():
                        pick = self._walk_picks(seq, trip, t0, legs, terms, alive)
                now = t0[rr, pick]
                cur = seq[rr, pick]
                order[:, step] = cur
                keep = np.ones((r, k), dtype=bool)
                keep[rr, pick] = False
                seq = seq[keep].reshape(r, k - 1)
            self.walked += r * m
            for i, row in enumerate(rows):
                out[row] = (float(now[i]) if alive[i] else INF, order[i])
        return out

    def _walk_picks(self, seq, trip, t0, legs, terms, alive):
        """Return each walk's nearest task after which its deadline chain holds (_walks)."""
        np = self.np
        travel, dur = self.travel, self.v_dur
        r, k = seq.shape
        before = np.full((r, k), INF)              # least slack term before each task ...
        np.minimum.accumulate(terms[:, :-1], axis=1, out=before[:, 1:])
        after = np.full((r, k), INF)               # ... and after it
        after[:, :-1] = np.minimum.accumulate(terms[:, :0:-1], axis=1)[:, ::-1]
        head = np.repeat(seq[:, :1], k, axis=1)
        head[:, 0] = seq[:, 1]
        start = t0 + travel[seq, head]
        gain = np.full((r, k), INF)                # what leaving a task out saves the rest
        gain[:, 0] = legs[:, 0]
        gain[:, 1:k - 1] = legs[:, :-1] + legs[:, 1:] - travel[seq[:, :-2], seq[:, 2:]]
        gain[:, :k - 1] += dur[seq[:, :-1]]
        ok = np.minimum(before - start, after - start + gain) >= -EPS
        alive &= ok.any(axis=1)
        return np.argmin(np.where(ok, trip, INF), axis=1)

    def _deadline_chain(self, prefix: Prefix, live: List[Candidate]) -> None:
        """Potential-deadline critic over the chain of deadlines (4.7.3): set daughters aside.

        A daughter after which the remaining deadlines can no longer be met in deadline
        order, while a sister's can, goes to the backup queue only (as the delay-deadline
        critic's siblings do): it may still have a completion, but it is where the update
        deadline failures of the next steps come from.
        """
        late = [self.chain_lateness(c.child) for c in live] if self.chain_opens \
            else self._daughters_chain_lateness(prefix, live)
        if min(late) > EPS or max(late) <= EPS:
            return
        self.board.fire('potential-deadline')
        for c, lateness in zip(live, late):
            if lateness > EPS:
                c.child.score -= DELAYED
                self._say(f'  {self.tasks[c.task].name}: the deadlines after it cannot all be '
                          f'met in order (by {lateness:g})')

    def _potential_deadline(self, cands: List[Candidate]) -> List[Candidate]:
        """Potential-deadline critic: drop expansions that would sink the nearest deadline."""
        if len(cands) < 2:
            return cands
        target = min(cands, key=lambda c: c.due - self.dur_lo[c.task])
        latest = target.due - self.dur_lo[target.task]
        if not math.isfinite(latest):
            return cands
        kept = [c for c in cands if c is target or c.end <= latest + EPS
                or self.sda.conditionals[c.task]]
        if len(kept) < len(cands):
            self.board.fire('potential-deadline')
            gone = ', '.join(self.tasks[c.task].name for c in cands if c not in kept)
            self._say(f'Critically removing {gone}')
        return kept

    def follow(self, order: Sequence[int], reasons=None) -> Optional[Prefix]:
        """Simulate a given order of tasks (re-simulation after improvement, tests)."""
        sda = self.sda
        prefix = Prefix(None, None, self.domain.initial_world, sda.initial(), self.t0, 0,
                        None, sda.pending(sda.initial()))
        for j in order:
            prefix = self.place(prefix, j, (reasons or {}).get(j, []))
            if prefix is None:
                return None
        return prefix

    def place(self, prefix: Prefix, j: int, reasons=()) -> Optional[Prefix]:
        """Extend a prefix with task j if every constraint allows it now (no search)."""
        if j not in prefix.pending:
            return None
        cd = self.sda.countdown(prefix.sda, j) if self.sda.column[j] else (-INF, INF, '')
        if cd is None:
            return None
        task = self.tasks[j]
        tr = self.domain.transitions(prefix.world, prefix.now, [task])[0]
        if tr is None:
            return None
        arrive = prefix.now + tr.lower
        start = task.window.earliest_start(max(arrive, cd[0]), task.duration.lower)
        if start is not None and prefix.world.restrictions:
            start = self.held_state_allowed(prefix.world, task, start)
        if start is None or start == INF:
            return None
        end = start + task.duration.lower
        due = min(cd[1], task.window.deadline_for(start))
        if end > due + EPS:
            return None
        c = Candidate(j, tr, arrive, cd[0], start, end, due, 'absolute',
                      max(0.0, cd[0] - prefix.now), list(reasons))
        return self.make_child(prefix, c)

    # --- trace and outcome ----------------------------------------------------------------

    def _trace_prefix(self, prefix: Prefix) -> None:
        self._say('The status of the Schedule Dependency Array is:')
        for line in self.sda.describe(prefix.sda):
            self._say(line)
        self._say('End status SDA')
        steps = prefix.steps()
        if steps:
            self._say('    The schedule so far is:')
            for r in steps:
                plan = r.transition.plan or 'no transition'
                self._say(f'         Move robot ({plan}) Reasons: ({" ".join(r.reasons)}) '
                          f'{self.tasks[r.task].name} {r.end:g}')
        self._say(f'The environment at time {prefix.now:g}: '
                  f'{self.domain.describe_world(prefix.world)}')

    def _trace_ready(self, cands: List[Candidate], now: float) -> None:
        if self.trace is None:
            return
        rows = []
        for c in cands:
            rows.append(f'{self.tasks[c.task].name} {c.prereq_delay:g} '
                        f'{c.transition.lower:g} {c.due - now:g} {c.rtt:.4g} '
                        f'({" ".join(c.reasons) or "nil"})')
        self._say('The tasks (' + '\n           '.join(rows) + ')\n    are ready to be scheduled.')

    def _outcome(self, prefix, reason, stats, cpu0) -> SearchOutcome:
        stats['critics_fired'] = dict(self.board.fired)
        stats['thinned'] = self.thinned
        if self.walk:
            stats['walk_steps'] = self.walked
        stats['final_weights'] = self.weights.as_dict()
        stats['peak_weights'] = self.board.peak_weights()
        stats['cpu_time'] = round(_time.process_time() - cpu0, 6)
        stats['strategy'] = self.strategy
        status = self.status
        stats['status'] = status if prefix is not None or status == 'budget_exhausted' \
            else 'infeasible'
        return SearchOutcome(prefix, reason, stats)
