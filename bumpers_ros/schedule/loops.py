"""Loops (seed chapter 5): repeat specs, the loop pre-processor, extraction and condensation.

A task (``repeat:``) or a group of tasks (``loops:``) may repeat. The pre-processor
(section 5.2) turns the POs inside a loop into resettable POs (RPOs), closes an ordered
loop with a cycle-RPO from its last task to its first, gives an unordered loop a no-op
cycle-task (dependent on every step; every step dependent on it for the next iteration)
and sets each task's iteration counts; the CSOs count iterations and report *looping*.
During the search, each time a loop closes (the last step of an ordered loop, the
cycle-task of an unordered one) the schedule is unwound for a repeatable piece (section
5.3): no one-shot tasks, no fragments of other loops, identical PO and state delays of the
cycle-tasks at both ends (Table 5.1), and for unordered loops two iterations in the same
order. The piece is then repeated (condensed) as often as the component loops' counts
allow and until the next "interesting" time (a deadline, a delay-delay point); the search
goes on after the block. Run-time-terminated loops (5.4) carry their event (``until``) and
a contingency task into the itinerary's repeat block.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

from bumpers_ros.schedule.prerequisites import PrerequisiteObject, RepeatPrerequisiteObject
from bumpers_ros.schedule.resources import StateObject
from bumpers_ros.schedule.tasks import ExecutionWindow, Task

INF = math.inf
EPS = 1e-6
REPEAT_KEYS = ('times', 'when', 'while', 'until', 'from', 'to', 'contingency', 'note')
LOOP_KEYS = ('name', 'tasks', 'ordered', 'repeat', 'note')
UNWIND_LIMIT = 600          # records unwound at most per extraction attempt
MAX_CONDENSED = 10_000      # iterations one condensation adds at most
CYCLE_SUFFIX = ':cycle'


@dataclass
class RepeatSpec:
    """A parsed ``repeat:`` mapping (the loop's termination and spacing)."""

    times: Optional[Tuple[int, int]] = None      # (min, max) iterations; None: open
    prop: Optional[str] = None                   # when: {change: {property, by}}
    by: Any = None
    linked: Optional[str] = None                 # while: {loop: other}
    until: Optional[Dict[str, Any]] = None       # the run-time event (section 5.4)
    start: Optional[float] = None                # from (domain property)
    stop: Optional[float] = None                 # to (domain property)
    contingency: Optional[str] = None

    @property
    def planned(self) -> Optional[int]:
        """How many iterations the scheduler plans (the upper estimate), None if open."""
        return None if self.times is None else self.times[1]


@dataclass
class Loop:
    """A loop: its tasks (in order if ordered), repeat spec and the cycle-task if unordered."""

    name: str
    members: List[str]
    ordered: bool
    spec: RepeatSpec
    cycle: Optional[str] = None
    index: List[int] = field(default_factory=list)      # SDA indexes of the members
    closer: int = -1           # the step whose placement closes an iteration
    head: int = -1             # the cycle-task (ordered: the first step)

    @property
    def steps(self) -> List[str]:
        """Members and the cycle-task."""
        return self.members + ([self.cycle] if self.cycle else [])


def _int(value, where, fail, low=1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        fail(where, f'must be a whole number >= {low}, got {value!r}')
    return value


def _number(value, where, fail) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        fail(where, f'must be a finite number, got {value!r}')
    return float(value)


def parse_repeat(value, where: str, fail: Callable[[str, str], None], module,
                 loop_name: str) -> RepeatSpec:
    """Check a ``repeat:`` mapping; every error names the entry (``where.key``) and why."""
    if not isinstance(value, Mapping):
        fail(where, 'must be a mapping (loops, chapter 5): times, when, while, until, from, '
                    f'to, contingency; got {value!r}')
    for key in value:
        if key not in REPEAT_KEYS:
            fail(f'{where}.{key}', f'unknown key (allowed: {", ".join(REPEAT_KEYS)})')
    spec = RepeatSpec()
    if 'times' in value:
        t = value['times']
        if isinstance(t, Mapping):
            for key in t:
                if key not in ('min', 'max'):
                    fail(f'{where}.times.{key}', 'unknown key (allowed: min, max)')
            if 'min' not in t or 'max' not in t:
                fail(f'{where}.times', 'needs both min and max')
            lo = _int(t['min'], f'{where}.times.min', fail, 0)
            hi = _int(t['max'], f'{where}.times.max', fail)
            if lo > hi:
                fail(f'{where}.times', f'min {lo} exceeds max {hi}')
            spec.times = (lo, hi)
        else:
            n = _int(t, f'{where}.times', fail)
            spec.times = (n, n)
    if 'when' in value:
        w = value['when']
        change = w.get('change') if isinstance(w, Mapping) and list(w) == ['change'] else None
        if not isinstance(change, Mapping) or set(change) != {'property', 'by'}:
            fail(f'{where}.when', 'must be {change: {property: p, by: d}}')
        prop = change['property']
        if not isinstance(prop, str) or not prop:
            fail(f'{where}.when.change.property', f'must name a property, got {prop!r}')
        spec.prop, spec.by = prop, change['by']
        if prop == 'time':
            by = _number(change['by'], f'{where}.when.change.by', fail)
            if by <= 0:
                fail(f'{where}.when.change.by', f'must be > 0 s, got {by:g}')
            spec.by = by
        else:
            check = getattr(module, 'repeat_property', None)
            if check is None:
                fail(f'{where}.when.change.property',
                     f'this domain cannot space a loop by {prop!r} (only by time)')
            spec.by = check(prop, change['by'], f'{where}.when.change', fail)
    for key, attr in (('from', 'start'), ('to', 'stop')):
        if key in value:
            if spec.prop in (None, 'time'):
                fail(f'{where}.{key}', 'needs a spacing by a domain property '
                                       '(when: {change: {property: position, by: d}})')
            setattr(spec, attr, _number(value[key], f'{where}.{key}', fail))
    if spec.start is not None and spec.stop is not None and spec.stop < spec.start:
        fail(f'{where}.to', f'{spec.stop:g} lies before from {spec.start:g}')
    if 'while' in value:
        w = value['while']
        if not isinstance(w, Mapping) or list(w) != ['loop'] or not isinstance(w['loop'], str):
            fail(f'{where}.while', 'must be {loop: name}: repeat as long as that loop does')
        if w['loop'] == loop_name:
            fail(f'{where}.while', 'a loop cannot run while itself runs')
        spec.linked = w['loop']
    if 'until' in value:
        u = value['until']
        if not isinstance(u, Mapping) or not isinstance(u.get('event'), str):
            fail(f'{where}.until', 'must be a mapping naming its event: {event: name, ...}')
        check = getattr(module, 'check_event', None)
        if check is not None:
            check(u, f'{where}.until', fail)
        spec.until = dict(u)
    if 'contingency' in value:
        if 'until' not in value:
            fail(f'{where}.contingency', 'only a loop ended by a run-time event (until) has one')
        c = value['contingency']
        if not isinstance(c, str) or not c:
            fail(f'{where}.contingency', f'must name a task, got {c!r}')
        spec.contingency = c
    if spec.times is None:
        derive = getattr(module, 'repeat_times', None)
        spec.times = derive(spec) if derive is not None else None
    if spec.times is None and spec.linked is None:
        fail(where, 'needs its iteration bounds: times: n or {min, max}, while: {loop: ...}, '
                    'or (by position) to: / until.window the domain can count')
    if spec.times is not None and spec.linked is not None:
        fail(f'{where}.while', 'give either times (or a countable bound) or while, not both')
    if spec.until is not None and spec.times is not None and spec.linked is None \
            and 'times' not in value and spec.times[0] > spec.times[1]:
        fail(f'{where}.until', 'the window gives no iterations')
    return spec


def parse_loops(entries, where: str, fail, names,
                module) -> List[Tuple[str, List[str], bool, RepeatSpec]]:
    """Check the top-level ``loops:`` list: ``{name, tasks: [...], ordered, repeat}``."""
    if not isinstance(entries, list):
        fail(where, 'must be a list of {name, tasks, ordered, repeat}')
    out = []
    for k, entry in enumerate(entries):
        at = f'{where}[{k}]'
        if not isinstance(entry, Mapping):
            fail(at, 'must be a mapping {name, tasks, ordered, repeat}')
        for key in entry:
            if key not in LOOP_KEYS:
                fail(f'{at}.{key}', f'unknown key (allowed: {", ".join(LOOP_KEYS)})')
        name = entry.get('name')
        if not isinstance(name, str) or not name:
            fail(f'{at}.name', f'must be a non-empty string, got {name!r}')
        at = f'{where}[{k}] ({name})'
        tasks = entry.get('tasks')
        if not isinstance(tasks, list) or not tasks:
            fail(f'{at}.tasks', 'must list the tasks of the loop')
        for t in tasks:
            if t not in names:
                fail(f'{at}.tasks', f'unknown task {t!r}')
        if len(set(tasks)) != len(tasks):
            fail(f'{at}.tasks', 'lists a task twice')
        ordered = entry.get('ordered', True)
        if not isinstance(ordered, bool):
            fail(f'{at}.ordered', f'must be true or false, got {ordered!r}')
        if 'repeat' not in entry:
            fail(f'{at}.repeat', 'missing (times, until, ...)')
        spec = parse_repeat(entry['repeat'], f'{at}.repeat', fail, module, name)
        out.append((name, list(tasks), ordered, spec))
    return out


# --- the loop pre-processor (section 5.2) -------------------------------------------------

def preprocess(loops: Sequence[Loop], tasks: List[Task], pos: List[PrerequisiteObject],
               fail) -> Tuple[List[Task], List[PrerequisiteObject]]:
    """Return the tasks (with cycle-tasks) and POs (RPOs inside loops, cycle-RPOs)."""
    by_name = {t.name: t for t in tasks}
    member_of: Dict[str, Loop] = {}
    for loop in loops:
        for m in loop.members:
            if m in member_of:
                fail(f'loops ({loop.name})', f'{m} is already in loop {member_of[m].name}')
            member_of[m] = loop
    names = {lp.name for lp in loops}
    for loop in loops:
        if loop.spec.linked is not None and loop.spec.linked not in names:
            fail(f'loops ({loop.name}).repeat.while', f'unknown loop {loop.spec.linked!r}')
        c = loop.spec.contingency
        if c is not None and (c not in by_name or c in member_of):
            fail(f'loops ({loop.name}).repeat.contingency',
                 f'{c!r} must be a task of its own (not in a loop)')
    seen = set()
    for loop in loops:          # while-links must end somewhere
        chain, lp = [], loop
        while lp.spec.linked is not None:
            if lp.name in chain:
                fail(f'loops ({loop.name}).repeat.while', 'the while links form a cycle')
            chain.append(lp.name)
            lp = next(x for x in loops if x.name == lp.spec.linked)
        seen.add(loop.name)
    out_pos: List[PrerequisiteObject] = []
    inner: Dict[Tuple[str, str], PrerequisiteObject] = {}
    for po in pos:
        a, b = member_of.get(po.prerequisite), member_of.get(po.dependent)
        if a is not None and a is b:
            inner[(po.prerequisite, po.dependent)] = po
        else:
            out_pos.append(po)
    out_tasks = list(tasks)
    for loop in loops:
        bounds = loop.spec.times
        for m in loop.members:
            t = by_name[m]
            t.loop, t.repeat = loop.name, bounds
        spacing = loop.spec.by if loop.spec.prop == 'time' else 0.0
        if loop.ordered:
            chain = loop.members
            for a, b in zip(chain, chain[1:]):
                old = inner.pop((a, b), None)
                out_pos.append(RepeatPrerequisiteObject(
                    a, b, old.delay if old else 0.0, old.deadline if old else INF,
                    origin=old.origin if old else 'precedes', lag=0, loop=loop.name))
            for (a, b), old in list(inner.items()):
                if a in chain and b in chain:
                    if chain.index(a) > chain.index(b):
                        fail(f'loops ({loop.name})', f'{a} -> {b} runs against the loop order')
                    out_pos.append(RepeatPrerequisiteObject(a, b, old.delay, old.deadline,
                                                            origin=old.origin, lag=0,
                                                            loop=loop.name))
                    inner.pop((a, b))
            out_pos.append(RepeatPrerequisiteObject(chain[-1], chain[0], spacing,
                                                    origin='cycle-rpo', lag=1,
                                                    loop=loop.name))
        else:
            cycle = loop.name + CYCLE_SUFFIX
            if cycle in by_name:
                fail(f'loops ({loop.name})', f'a task is already named {cycle}')
            loop.cycle = cycle
            ct = Task(cycle, StateObject({}), ExecutionWindow(), repeat=bounds, loop=loop.name)
            out_tasks.append(ct)
            by_name[cycle] = ct
            for (a, b), old in list(inner.items()):
                if a in loop.members and b in loop.members:
                    out_pos.append(RepeatPrerequisiteObject(a, b, old.delay, old.deadline,
                                                            origin=old.origin, lag=0,
                                                            loop=loop.name))
                    inner.pop((a, b))
            for m in loop.members:
                out_pos.append(RepeatPrerequisiteObject(m, cycle, 0.0, origin='cycle-task',
                                                        lag=0, loop=loop.name))
                out_pos.append(RepeatPrerequisiteObject(cycle, m, spacing,
                                                        origin='cycle-rpo', lag=1,
                                                        loop=loop.name))
    return out_tasks, out_pos


class LoopSet:
    """The loops of a problem as the SDA and the search see them (indexes, completion)."""

    def __init__(self, loops: Sequence[Loop], index: Mapping[str, int]):
        self.loops = list(loops)
        self.by_name = {lp.name: lp for lp in self.loops}
        self.of: Dict[int, Loop] = {}
        self.contingencies = set()
        for lp in self.loops:
            lp.index = [index[m] for m in lp.steps]
            for j in lp.index:
                self.of[j] = lp
            lp.head = index[lp.cycle] if lp.cycle else index[lp.members[0]]
            lp.closer = index[lp.cycle] if lp.cycle else index[lp.members[-1]]
            if lp.spec.contingency:
                self.contingencies.add(index[lp.spec.contingency])

    def __bool__(self):
        return bool(self.loops)

    def done(self, iterations: Mapping[int, int], loop: Loop) -> bool:
        """Tell whether the loop has all its planned iterations (or its while-loop has)."""
        while loop.spec.linked is not None:
            loop = self.by_name[loop.spec.linked]
        n = loop.spec.planned
        return all(iterations.get(j, 0) >= n for j in loop.index)

    def remaining(self, iterations: Mapping[int, int], loop: Loop) -> float:
        """Return the iterations still to go (inf for a while-linked loop)."""
        if loop.spec.linked is not None:
            return INF
        return loop.spec.planned - min(iterations.get(j, 0) for j in loop.index)


# --- extraction and condensation (section 5.3) ------------------------------------------

@dataclass
class Extraction:
    """A repeatable piece found by unwinding: its records and the prefix before it."""

    loop: Loop
    body: List[Any]           # StepRecords, oldest first
    before: Any               # the Prefix before the body's first step
    loops: List[Loop]


class Condenser:
    """Loop checks during the search: extraction (three criteria) and condensation."""

    def __init__(self, searcher, loops: LoopSet, trace: Callable[[str], None]):
        self.s, self.loops, self.say = searcher, loops, trace
        self.stats = {'loop_checks': 0, 'extractions': 0, 'condensed_iterations': 0,
                      'blocks': 0}

    # the check points (section 5.3: when the loop's first step is schedulable again,
    # i.e. its last step -- or, unordered, its cycle-task -- has just gone on)
    def check(self, prefix):
        """Return a prefix extended by condensation, or the prefix itself."""
        r = prefix.step
        if r is None:
            return prefix
        loop = self.loops.of.get(r.task)
        if loop is None or r.task != loop.closer:
            return prefix
        self.stats['loop_checks'] += 1
        found = self.extract(prefix, loop)
        if found is None:
            return prefix
        self.stats['extractions'] += 1
        return self.condense(prefix, found)

    def extract(self, prefix, loop: Loop) -> Optional[Extraction]:
        """Unwind the schedule for a repeatable piece ending at ``prefix`` (5.3)."""
        tasks = self.s.tasks
        lists: List[set] = []
        body: List[Any] = []                 # newest first
        node = prefix
        covered = False
        orders: List[Tuple[int, ...]] = []   # unordered: member order of each iteration
        current: List[int] = []
        while node.step is not None and len(body) < UNWIND_LIMIT:
            r = node.step
            lp = self.loops.of.get(r.task)
            if lp is None:
                self.say(f'Loop check {loop.name}: one-shot task {tasks[r.task].name} '
                         'in the way, no extraction')
                return None
            body.append(r)
            node = node.parent
            lists = _fragments(lists, lp, r.task)
            if lp is loop:
                if loop.ordered:
                    covered = covered or r.task == loop.head
                elif r.task != loop.head:
                    current.append(r.task)
            if loop.ordered:
                if covered and not lists and \
                        self._same_delays(node, prefix, self._loops_in(body)):
                    return Extraction(loop, body[::-1], node, self._loops_in(body))
                continue
            if node.step is not None and node.step.task != loop.head:
                continue
            orders.append(tuple(reversed(current)))
            current = []
            if len(orders) < 2 or orders[-1] != orders[0]:
                continue
            # the oldest unwound iteration repeats the newest: what follows it repeats
            piece = body[:len(body) - len(orders[-1]) - 1]
            start = prefix
            for _ in piece:
                start = start.parent
            if _clean(piece, self.loops) and \
                    self._same_delays(start, prefix, self._loops_in(piece)):
                return Extraction(loop, piece[::-1], start, self._loops_in(piece))
        self.say(f'Loop check {loop.name}: no repeating piece (unwound {len(body)} steps)')
        return None

    def _loops_in(self, records) -> List[Loop]:
        out = []
        for r in records:
            lp = self.loops.of.get(r.task)
            if lp is not None and lp not in out:
                out.append(lp)
        return out

    def _delays(self, node, loops_in: Sequence[Loop], end_state) -> Tuple:
        """PO delays of every unfinished loop's cycle-task, state delays of the body's."""
        s = self.s
        sig = []
        for lp in self.loops.loops:
            if self.loops.done(end_state.iterations, lp):
                continue
            cd = s.sda.countdown(node.sda, lp.head)
            sig.append(None if cd is None else round(max(0.0, cd[0] - node.now), 6))
            if lp in loops_in:
                tr = s.domain.transitions(node.world, node.now, [s.tasks[lp.head]])[0]
                sig.append(None if tr is None else round(tr.lower, 6))
        state = getattr(s.domain, 'loop_state', None)    # e.g. the robot's phase and drift
        if state is not None:
            names = {m for lp in loops_in for m in lp.members}
            sig.extend(state(node.world, names))
        return tuple(sig)

    def _same_delays(self, start, end, loops_in) -> bool:
        a = self._delays(start, loops_in, end.sda)
        b = self._delays(end, loops_in, end.sda)
        return len(a) == len(b) and all(
            (x is None and y is None) or (x is not None and y is not None and abs(x - y) <= EPS)
            for x, y in zip(a, b))

    def condense(self, prefix, ex: Extraction):
        """Repeat the extracted piece while the loops' counts and interesting times allow."""
        s, loops = self.s, self.loops
        names = ' '.join(s.tasks[r.task].name for r in ex.body)
        period = prefix.now - ex.before.now
        occurrences: Dict[str, int] = {}
        for r in ex.body:
            lp = loops.of[r.task]
            if r.task == lp.head:
                occurrences[lp.name] = occurrences.get(lp.name, 0) + 1
        k_count = INF
        for lp in ex.loops:
            left = loops.remaining(prefix.sda.iterations, lp)
            if math.isfinite(left):
                k_count = min(k_count, left // max(1, occurrences.get(lp.name, 1)))
        body_set = {r.task for r in ex.body}
        self.say(f'Loop extraction ({ex.loop.name}): [{names}], one iteration '
                 f'{period:g}, count bound {k_count:g}')
        node, done = prefix, 0
        while done < min(k_count, MAX_CONDENSED):
            wait, possible = self.interesting(node, body_set)
            if wait is not None and node.now + period > wait + EPS:
                self.say(f'  interesting time {wait:g}: stop after {done} more')
                break
            nxt = node
            for r in ex.body:
                nxt = s.place(nxt, r.task, r.reasons)
                if nxt is None:
                    break
            if nxt is None:
                self.say(f'  iteration {done + 1} no longer fits: stop')
                break
            lost = possible - self.interesting(nxt, body_set)[1]
            if lost:
                self.say(f'  one more iteration would rule out '
                         f'{", ".join(s.tasks[j].name for j in sorted(lost))}: stop')
                break
            node, done = nxt, done + 1
        if done == 0:
            return prefix
        last = node.step
        last.block = (len(ex.body), done + 1)
        self.stats['condensed_iterations'] += done
        self.stats['blocks'] += 1
        self.say(f'Loop condensation: [{names}] repeated {done + 1} times in all, '
                 f'up to {node.now:g}')
        node.features, node.score = prefix.features, prefix.score
        return node

    def interesting(self, node, body_set) -> Tuple[Optional[float], set]:
        """Return the next interesting time outside the piece (5.3) and what is reachable.

        The time is None when no task outside the piece is ready; the reachable outside
        tasks are those a repetition must not make impossible.
        """
        s = self.s
        first = None
        possible = set()
        for j in node.pending:
            if j in body_set or j in self.loops.contingencies:
                continue
            cd = s.sda.countdown(node.sda, j) if s.sda.column[j] else (-INF, INF, '')
            if cd is None:
                continue
            task = s.tasks[j]
            tr = s.domain.transitions(node.world, node.now, [task])[0]
            if tr is None:
                continue
            possible.add(j)
            opens = task.window.earliest_start(node.now, 0.0)
            ready = max(cd[0], node.now if opens is None else opens)
            hook = getattr(s.domain, 'slack', None)
            if hook is not None:        # the domain's view of window and transition delays
                own = hook(node.world, task, tr)
                if own is None:
                    continue
            else:
                own = -tr.lower
            t = node.now + max(0.0, ready - node.now) + own       # delay-delay point
            due = min(cd[1], task.window.deadline)
            if math.isfinite(due):
                t = min(t, due - task.duration.lower - tr.lower)  # deadlines
            first = t if first is None else min(first, t)
        return first, possible


def _fragments(lists: List[set], lp: Loop, j: int) -> List[set]:
    """Section 5.3's fragment lists: a step of another loop opens or closes one."""
    for s in lists:
        if j in s:
            s.discard(j)
            break
    else:
        lists.append(set(lp.index) - {j})
    return [s for s in lists if s]


def _clean(records_newest_first, loops: LoopSet) -> bool:
    """No one-shot task and no fragment of another loop in the records."""
    lists: List[set] = []
    for r in records_newest_first:
        lp = loops.of.get(r.task)
        if lp is None:
            return False
        lists = _fragments(lists, lp, r.task)
    return not lists


# --- the itinerary's repeat blocks --------------------------------------------------------

def _groups(steps: List[Dict[str, Any]]) -> List[List[Dict[str, Any]]]:
    """Cut the flat itinerary into one group per task (its transition, then the task)."""
    out, cur = [], []
    for st in steps:
        cur.append(st)
        if st['kind'] == 'task':
            out.append(cur)
            cur = []
    return out


def _signature(records, k, tasks, domain) -> Tuple:
    r = records[k]
    sig = getattr(domain, 'step_signature', None)
    return (tasks[r.task].name,) + (tuple(sig(r)) if sig else ())


def blocks_of(records, tasks, domain) -> List[Tuple[int, int, int]]:
    """Return (first record, body length, iterations) of each condensed block.

    Each block is widened to the identical iterations around it (same tasks, same
    transitions by the domain's signature).
    """
    out = []
    k = 0
    marks = [(e, r.block) for e, r in enumerate(records) if getattr(r, 'block', None)]
    for e, (length, n) in marks:
        first = e - n * length + 1
        if out and first <= out[-1][0] + out[-1][1] * out[-1][2] - 1:
            continue

        def same(a, b):
            return all(_signature(records, a + i, tasks, domain)
                       == _signature(records, b + i, tasks, domain) for i in range(length))
        floor = out[-1][0] + out[-1][1] * out[-1][2] if out else 0
        while first - length >= floor and same(first - length, first):
            first -= length
            n += 1
        for r in range(length - 1, 0, -1):     # start the block as early as the pattern
            if first - r >= floor and all(
                    _signature(records, first - r + i, tasks, domain)
                    == _signature(records, first + length - r + i, tasks, domain)
                    for i in range(r)):
                first -= r
                break
        end = first + n * length
        while end + length <= len(records) and same(end, first) and \
                not any(getattr(records[x], 'block', None)
                        for x in range(max(end, e + 1), end + length)):
            end += length
            n += 1
        out.append((first, length, n))
        k += 1
    return out


def block_spans(records, sda, domain, loops: LoopSet) -> List[Tuple[int, int, int]]:
    """Return the repeat blocks of a schedule: (first record, body length, iterations)."""
    return _until_tails(blocks_of(records, sda.tasks, domain), records, loops)


def needed_records(spans, n: int) -> set:
    """Return the records whose steps the blocks show: outside blocks, bodies, ends."""
    inside = set()
    keep = set()
    for first, length, times in spans:
        inside.update(range(first, first + length * times))
        keep.update(range(first, first + length))
        keep.update(first + length * i - 1 for i in range(1, times + 1))
        if first > 0:
            keep.add(first - 1)
    keep.update(k for k in range(n) if k not in inside)
    if n:
        keep.add(n - 1)
    return keep


def build_blocks(groups, records, sda, domain, loops: LoopSet,
                 contingency: Mapping[int, List[Dict[str, Any]]],
                 spans) -> List[Dict[str, Any]]:
    """Replace condensed runs of the itinerary by repeat blocks (pipeline.md).

    ``groups``: one list of steps per record (``build_steps(..., only=needed_records())``).
    """
    for k, r in enumerate(records):            # each loop step names its loop
        lp = loops.of.get(r.task)
        if lp is not None and groups[k] is not None:
            groups[k][-1]['loop'] = lp.name
    out: List[Dict[str, Any]] = []
    k = 0
    for first, length, n in spans + [(len(records), 0, 0)]:
        while k < first:
            out.extend(groups[k])
            k += 1
        if n == 0:
            break
        body = [dict(st) for g in groups[first:first + length] for st in g]
        end = first + n * length - 1
        last = groups[end][-1]
        prev = groups[end - length][-1] if end - length >= 0 else None
        start_lower = groups[first - 1][-1]['lower'] if first > 0 else None
        iteration = {'lower': _diff(last['lower'], prev['lower'] if prev else None),
                     'safe': _diff(last['safe'], prev['safe'] if prev else None),
                     'upper': _diff(last['upper'], prev['upper'] if prev else None)}
        rep: Dict[str, Any] = {'times': n}
        advance = getattr(domain, 'advance', None)
        if advance is not None and prev is not None and n > 1:
            by = advance(groups[end - length], groups[end])
            if by is not None:
                rep['every'] = by
        lower = last['lower']
        until_loop = None
        for j in {records[x].task for x in range(first, first + length)}:
            lp = loops.of.get(j)
            if lp is not None and lp.spec.until is not None:
                until_loop = lp
        if until_loop is not None:
            lp = until_loop
            head_hits = [x for x in range(first, end + 1) if records[x].task == lp.head]
            per = max(1, len(head_hits) // n)
            done_before = sum(1 for x in range(first) if records[x].task == lp.head)
            need = max(0, lp.spec.times[0] - done_before)
            lo = min(n, -(-need // per))
            if lo < n:
                rep['times'] = {'min': lo, 'max': n}
                at = first + lo * length - 1
                lower = groups[at][-1]['lower'] if lo > 0 else start_lower
            rep['until'] = dict(lp.spec.until)
            rep['loop'] = lp.name
            if done_before + len(head_hits) >= (lp.spec.planned or 0) and \
                    lp.head in contingency:
                rep['contingency'] = contingency[lp.head]
        rep['iteration'] = iteration
        rep['body'] = body
        times = rep['times']
        label = f'repeat {times} times' if isinstance(times, int) else \
            f'repeat {times["min"]}..{times["max"]} times'
        if 'until' in rep:
            label += f' until {rep["until"]["event"]}'
        out.append({'task': label, 'kind': 'repeat', 'lower': lower, 'safe': last['safe'],
                    'upper': last['upper'], 'reasons': [], 'repeat': rep})
        k = end + 1
    _event_uncertainty(out)
    return out


def _event_uncertainty(steps: List[Dict[str, Any]]) -> None:
    """Let steps after a run-time loop come as early as its fewest iterations (5.4)."""
    early = 0.0
    for st in steps:
        if early and isinstance(st.get('lower'), (int, float)):
            st['lower'] = round(st['lower'] - early, 6)
        rep = st.get('repeat')
        if st['kind'] == 'repeat' and rep.get('until') is not None:
            body = [b for b in rep['body'] if b['kind'] == 'task']
            times = rep['times']
            if isinstance(times, dict) and body:
                per = rep['iteration'].get('lower') or 0.0
                early += per * (times['max'] - times['min'])


def _until_tails(spans, records, loops: LoopSet):
    """Put a run-time loop's steps after its last block into a block of their own.

    Every block that can end on the event then carries it (section 5.4).
    """
    spans = list(spans)
    for lp in loops.loops:
        if lp.spec.until is None:
            continue
        family = set(lp.index) | {j for other in loops.loops if other.spec.linked == lp.name
                                  for j in other.index}
        own = [k for k, r in enumerate(records) if r.task in lp.index]
        if not own:
            continue
        last = own[-1]
        ends = [f + n * length for f, length, n in spans if f <= last]
        begin = max(ends) if ends else own[0]
        if begin > last:
            continue
        if any(f <= begin < f + n * length for f, length, n in spans):
            continue
        if all(records[k].task in family for k in range(begin, last + 1)):
            spans.append((begin, last - begin + 1, 1))
    return sorted(spans)


def _diff(a, b):
    if a is None or b is None:
        return None
    return round(a - b, 6)


def expand(steps: Sequence[Mapping[str, Any]], minimum: bool = False) -> List[Dict[str, Any]]:
    """Unroll repeat blocks into plain steps (for checking).

    ``times.max`` (or ``min``) iterations, positions shifted by ``every.by`` per iteration;
    contingencies dropped.
    """
    out: List[Dict[str, Any]] = []
    for st in steps:
        if st.get('kind') != 'repeat':
            out.append(dict(st))
            continue
        rep = st['repeat']
        times = rep['times']
        n = times if isinstance(times, int) else times['min' if minimum else 'max']
        by = (rep.get('every') or {}).get('by', 0.0) or 0.0
        per = rep['iteration']
        for i in range(n):
            for b in expand(rep['body'], minimum):
                b = dict(b)
                if isinstance(b.get('position'), (int, float)):
                    b['position'] = round(b['position'] + i * by, 6)
                for key in ('from', 'to'):
                    if isinstance(b.get(key), (int, float)):
                        b[key] = round(b[key] + i * by, 6)
                for key in ('lower', 'upper', 'safe'):
                    if isinstance(b.get(key), (int, float)) and per.get(key) is not None:
                        b[key] = round(b[key] + i * per[key], 6)
                b['iteration'] = i
                out.append(b)
    return out


def contingency_steps(searcher, final, t0: float) -> Dict[int, List[Dict[str, Any]]]:
    """Schedule the contingency of each run-time loop after its last planned iteration."""
    from bumpers_ros.schedule.itinerary import build_steps
    from bumpers_ros.schedule.search import Candidate
    loops: LoopSet = searcher.sda.loops
    out: Dict[int, List[Dict[str, Any]]] = {}
    wanted = [lp for lp in loops.loops if lp.spec.contingency]
    if not wanted:
        return out
    chain = []
    node = final
    while node is not None:
        chain.append(node)
        node = node.parent
    chain.reverse()                        # chain[k]: the prefix after k records
    records = final.steps()
    for lp in wanted:
        last = max((k for k, r in enumerate(records) if r.task in lp.index), default=None)
        if last is None:
            continue
        node = chain[last + 1]
        j = searcher.sda.index[lp.spec.contingency]
        task = searcher.tasks[j]
        tr = searcher.domain.transitions(node.world, node.now, [task])[0]
        if tr is None:
            out[lp.head] = [{'task': task.name, 'kind': 'task', 'feasible': False,
                             'reason': 'no transition into its state after the loop'}]
            continue
        start = node.now + tr.lower
        c = Candidate(j, tr, start, start, start, start + task.duration.lower, INF,
                      'absolute', 0.0, ['contingency'])
        child = searcher.make_child(node, c)
        groups = build_steps(records[:last + 1] + [child.step], searcher.sda,
                             searcher.domain, t0, only={last + 1})
        out[lp.head] = groups[-1]
    return out
