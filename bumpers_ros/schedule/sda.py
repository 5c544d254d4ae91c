"""The Schedule Dependency Array: POs, CSOs, conditional constraints, reduction (4.2.2-4.5).

The SDA is a sparse N x N array (section 6.1): column j holds the POs task j depends on,
row i the POs that depend on task i. Its vectors hold the state objects, execution windows
and CSOs. The static structure (:class:`SDA`) is shared by every prefix; what changes from
prefix to prefix (finished tasks and their end times, evaporated tasks, POs switched on by
IF-SCHEDULED constraints) is a small copy-on-write :class:`SDAState`, so expanding a prefix
never deep-copies the array (the seed's implementation did, section 6.2).
"""

from dataclasses import dataclass, field
import math
from typing import Dict, FrozenSet, List, Mapping, Optional, Sequence, Tuple

from bumpers_ros.schedule.loops import Loop, LoopSet
from bumpers_ros.schedule.prerequisites import PrerequisiteObject, RepeatPrerequisiteObject
from bumpers_ros.schedule.resources import Restriction
from bumpers_ros.schedule.tasks import Status, Task

INF = math.inf


@dataclass(frozen=True)
class Conditional:
    """IF-SCHEDULED ``owner`` [IF-NOT-SCHEDULED ...] -> MAKE-EVAPORATE / MAKE-FINISHED / POs.

    When ``owner`` goes onto a prefix and every task of ``unless`` is still unscheduled
    (IF-NOT-SCHEDULED) and every task of ``also`` is scheduled, the effects happen: tasks
    evaporate (section 4.5, alternative plans), are marked finished, deactivated POs switch
    on (disjunctive and conjunctive sets, section 4.3) and restrictions trigger (3.2.2).
    """

    owner: str
    unless: Tuple[str, ...] = ()
    also: Tuple[str, ...] = ()
    make_evaporate: Tuple[str, ...] = ()
    make_finished: Tuple[str, ...] = ()
    activate: Tuple[int, ...] = ()               # indexes into SDA.pos
    restrictions: Tuple[Restriction, ...] = ()
    origin: str = 'if-scheduled'


@dataclass(frozen=True)
class SDAState:
    """The per-prefix part of the SDA: CSO states and switched-on POs (copy-on-write)."""

    finished: Mapping[int, float] = field(default_factory=dict)   # task -> end time
    evaporated: FrozenSet[int] = frozenset()
    active: FrozenSet[int] = frozenset()                          # POs switched on
    iterations: Mapping[int, int] = field(default_factory=dict)   # loops (chapter 5)
    failed: Optional[int] = None         # the task whose deadline failed this prefix


class CycleError(ValueError):
    """The ordering constraints contain a cycle; ``cycle`` names its tasks in order."""

    def __init__(self, cycle: Sequence[str]):
        self.cycle = list(cycle)
        super().__init__('cyclic ordering constraints: ' + ' -> '.join(self.cycle))


class SDA:
    """Static dependency structure over ``tasks``: rows, columns, conditionals."""

    def __init__(self, tasks: Sequence[Task], pos: Sequence[PrerequisiteObject],
                 conditionals: Sequence[Conditional] = (), loops: Sequence[Loop] = ()):
        self.tasks = list(tasks)
        self.index = {t.name: k for k, t in enumerate(self.tasks)}
        for k, t in enumerate(self.tasks):
            t.index = k
        self.pos = list(pos)
        self.loops = LoopSet(loops, self.index)
        # per PO: None (an ordinary PO) or the RPO's lag (0 inside a loop, 1 cycle-RPO)
        self.lag = [po.lag if isinstance(po, RepeatPrerequisiteObject) else None
                    for po in self.pos]
        self.column: List[List[int]] = [[] for _ in self.tasks]   # POs task j depends on
        self.row: List[List[int]] = [[] for _ in self.tasks]      # POs that depend on task i
        self.po_ends: List[Tuple[int, int]] = []
        for k, po in enumerate(self.pos):
            i, j = self.index[po.prerequisite], self.index[po.dependent]
            self.column[j].append(k)
            self.row[i].append(k)
            self.po_ends.append((i, j))
        self.conditionals: List[List[Conditional]] = [[] for _ in self.tasks]
        for c in conditionals:
            self.conditionals[self.index[c.owner]].append(c)
        self.dependents = self._transitive_dependents()
        self.has_relative = any(math.isfinite(po.deadline) for po in self.pos)

    def _transitive_dependents(self) -> List[int]:
        """Task weight (4.7.2): how many tasks wait, directly or not, on each task."""
        direct = [{self.po_ends[k][1] for k in self.row[i] if self.pos[k].active
                   and not self.lag[k]} for i in range(len(self.tasks))]
        if not any(direct):
            return [0] * len(self.tasks)
        memo: Dict[int, frozenset] = {}

        def below(i, depth=0):
            if i not in memo:
                memo[i] = frozenset()          # guards cycles (reported by reduce())
                out = set(direct[i])
                for j in direct[i]:
                    out |= below(j, depth + 1)
                memo[i] = frozenset(out)
            return memo[i]
        return [len(below(i)) for i in range(len(self.tasks))]

    def __len__(self):
        return len(self.tasks)

    def initial(self) -> SDAState:
        """Return the SDA state before anything is scheduled."""
        return SDAState()

    # --- CSOs ---------------------------------------------------------------------------

    def is_active(self, state: SDAState, k: int) -> bool:
        """Tell whether PO k is in force (statically active or switched on by a trigger)."""
        return self.pos[k].active or k in state.active

    def countdown(self, state: SDAState, j: int) -> Optional[Tuple[float, float, str]]:
        """(ready time, due time, due-by task) from j's column, or None if j is waiting.

        Every active PO whose prerequisite is finished is counting down; one whose
        prerequisite is evaporated has released j; any other keeps j waiting.
        """
        ready, due, by = -INF, INF, ''
        loops = self.loops
        n = state.iterations.get(j, 0) if loops else 0
        for k in self.column[j]:
            if not (self.pos[k].active or k in state.active):
                continue
            i = self.po_ends[k][0]
            lag = self.lag[k]
            if lag is not None:            # an RPO (section 5.2)
                need = n + 1 - lag
                if need <= 0:              # the cycle-RPO is not in the SDA yet
                    continue
                if state.iterations.get(i, 0) < need:
                    return None            # quiescent: waits for that iteration
            elif loops and i in loops.of and not loops.done(state.iterations, loops.of[i]):
                return None                # after a loop: waits for all of it
            end = state.finished.get(i)
            if end is None:
                if i in state.evaporated:
                    continue
                return None
            po = self.pos[k]
            ready = max(ready, end + po.delay)
            if lag is None and n > 0:      # a one-shot's deadline binds the first iteration
                continue
            if end + po.deadline < due:
                due, by = end + po.deadline, self.tasks[i].name
        return ready, due, by

    def complete(self, state: SDAState, j: int) -> bool:
        """Tell whether task j needs no more placing (finished; a loop: all iterations)."""
        loop = self.loops.of.get(j) if self.loops else None
        if loop is None:
            return j in state.finished
        return self.loops.done(state.iterations, loop)

    def status(self, state: SDAState, j: int) -> Status:
        """Return the CSO state of task j in this prefix."""
        if j == state.failed:
            return Status.FAILED
        if j in state.evaporated:
            return Status.EVAPORATED
        if self.complete(state, j):
            return Status.FINISHED
        if j in state.finished:
            return Status.LOOPING
        return Status.WAITING if self.countdown(state, j) is None else Status.SCHEDULABLE

    def pending(self, state: SDAState) -> List[int]:
        """Tasks still to be placed (neither complete nor evaporated)."""
        eva = state.evaporated
        if self.loops:
            contingent = self.loops.contingencies
            return [j for j in range(len(self.tasks)) if j not in eva and j not in contingent
                    and not self.complete(state, j)]
        fin = state.finished
        return [j for j in range(len(self.tasks)) if j not in fin and j not in eva]

    # --- scheduling a task --------------------------------------------------------------

    def schedule(self, state: SDAState, j: int, end: float) \
            -> Tuple[SDAState, List[Tuple[Restriction, float]], List[str]]:
        """Put task j on the prefix, done at ``end``: its row starts counting down.

        Returns the new state, restrictions triggered (with their start) and a list of
        notes (evaporations etc.) for the trace.
        """
        finished = dict(state.finished)
        finished[j] = end
        evaporated, active, notes, triggered = state.evaporated, state.active, [], []
        for c in self.conditionals[j]:
            if any(self.index[u] in finished for u in c.unless):
                continue
            if any(self.index[a] not in finished for a in c.also):
                continue
            for name in c.make_evaporate:
                x = self.index[name]
                if x not in finished and x not in evaporated:
                    evaporated = evaporated | {x}
                    notes.append(f'{name} evaporated')
            for name in c.make_finished:
                x = self.index[name]
                if x not in finished and x not in evaporated:
                    finished[x] = end
                    notes.append(f'{name} made finished')
            if c.activate:
                active = active | frozenset(c.activate)
            for r in c.restrictions:
                delay = r.trigger[2] if r.trigger else 0.0
                triggered.append((r, end + delay))
        iterations = state.iterations
        if self.loops and j in self.loops.of:
            iterations = dict(iterations)
            iterations[j] = iterations.get(j, 0) + 1
        return SDAState(finished, evaporated, active, iterations, state.failed), \
            triggered, notes

    def fail(self, state: SDAState, j: int) -> SDAState:
        """Mark task j's CSO failed (a deadline violation discards the prefix, 4.5)."""
        return SDAState(state.finished, state.evaporated, state.active, state.iterations, j)

    # --- feasibility by reduction (section 4.2.3) ---------------------------------------

    def reduce(self) -> None:
        """Reduce the SDA as a determinant is reduced; raise CycleError naming a cycle.

        Clear columns (no active PO on an unreduced task) are deleted with their rows until
        nothing is left; what cannot be deleted holds a cycle of ordering constraints.
        """
        n = len(self.tasks)
        need = [{self.po_ends[k][0] for k in self.column[j] if self.pos[k].active
                 and not self.lag[k]} for j in range(n)]
        alive = set(range(n))
        clear = [j for j in alive if not need[j]]
        while clear:
            for j in clear:
                alive.discard(j)
            for j in alive:
                need[j] -= set(clear)
            clear = [j for j in alive if not need[j]]
        if alive:
            raise CycleError(self._cycle(alive, need))

    def _cycle(self, alive, need) -> List[str]:
        start = min(alive)
        path, seen = [start], {start: 0}
        node = start
        while True:
            node = min(need[node])
            if node in seen:
                loop = path[seen[node]:] + [node]
                return [self.tasks[k].name for k in reversed(loop)]
            seen[node] = len(path)
            path.append(node)

    def describe(self, state: SDAState) -> List[str]:
        """Return the 'status of the Schedule Dependency Array' table of a trace."""
        lines = [f'    {"task":28s} {"status":12s} countdown']
        for j, t in enumerate(self.tasks):
            status = self.status(state, j)
            counting = 't' if j in state.finished else 'nil'
            lines.append(f'    {t.name:28s} {status.value:12s} {counting}')
        return lines


def po_table(sda: SDA) -> Dict[str, List[str]]:
    """For traces: each task's POs in the seed's words."""
    table: Dict[str, List[str]] = {t.name: [] for t in sda.tasks}
    for po in sda.pos:
        table[po.dependent].append(po.describe())
    return table
