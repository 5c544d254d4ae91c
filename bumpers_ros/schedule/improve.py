"""Tour improvement after the search: 2-opt and Or-opt moves that keep every window.

The search of section 4.2.1 builds a feasible visiting order one prefix at a time; on the
workstation problems of section 6.2 such an order still has crossings and detours. This phase
shortens it with classic local search (2-opt reversals, Or-opt moves of one to three visits)
and accepts a move only when the new order still meets every execution window (section 4.4).

Each move is checked in constant time with segment summaries (duration, earliest, latest):
for a run of visits entered at time ``t`` the run is feasible iff ``t <= latest`` and it is
left at ``max(t, earliest) + duration``; summaries concatenate, so the reversed run of a 2-opt
move and the shifted run of an Or-opt move grow by one visit per step (lexicographic search).
A visit with several windows is held, for one pass, to the window its current start time
lies in; any order that meets those windows meets the original ones. After a pass only the
neighbourhoods of the visits next to a change are scanned again (don't-look bits).

Once no move helps, a few seeded kicks (iterated local search): up to three random
window-keeping moves of short runs, a descent around them, kept only if the tour got shorter.

Semantics (the scheduler's itinerary uses the same ones): travel from place ``a`` to ``b``
takes ``travel(a, b)``; a visit starts at the earliest time in one of its windows that is no
earlier than the arrival (waiting if it arrives early), takes ``duration[p]`` and the robot
leaves at once. A window ``(lo, hi)`` bounds the start (``must_finish=True``: the end) of the
visit. A place without windows (missing or empty entry) may be visited at any time.
"""

import math
import random
from typing import Callable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

Window = Tuple[float, float]
Summary = Tuple[float, float, float, bool]   # duration, earliest, latest, feasible

DEFAULT_MAX_PASSES = 10
_EPS = 1e-9
_OR_OPT_SIZES = (1, 2, 3)
MIN_KICKS = 20            # perturb-and-descend rounds after the first descent, at least
KICK_BUDGET = 1000        # ... and up to KICK_BUDGET / n of them on small problems
KICK_MOVES = 3            # random window-keeping Or-opt moves per kick
KICK_TRIES = 30           # random moves tried per kick


def visit_times(sequence: Sequence[str], start: str, start_time: float,
                travel: Callable[[str, str], float], duration: Mapping[str, float],
                windows: Mapping[str, Sequence[Window]], *,
                must_finish: bool = False) -> Optional[List[float]]:
    """Start time of each visit of ``sequence``, each as early as allowed; None if one is late."""
    times, here, now = [], start, start_time
    for place in sequence:
        now += travel(here, place)
        begin = _earliest_start(now, duration.get(place, 0.0), windows.get(place) or (),
                                must_finish)
        if begin is None:
            return None
        times.append(begin)
        now = begin + duration.get(place, 0.0)
        here = place
    return times


def sequence_length(sequence: Sequence[str], start: str,
                    travel: Callable[[str, str], float]) -> float:
    """Total travel of the open tour from ``start`` through ``sequence`` (no return leg)."""
    total, here = 0.0, start
    for place in sequence:
        total += travel(here, place)
        here = place
    return total


def improve_sequence(sequence: List[str], start: str, start_time: float,
                     travel: Callable[[str, str], float], duration: Mapping[str, float],
                     windows: Mapping[str, Sequence[Window]], *, must_finish: bool = False,
                     max_passes: int = DEFAULT_MAX_PASSES, kicks: Optional[int] = None,
                     seed: int = 0) -> List[str]:
    """Return a visiting order of the same places, no longer, that still meets every window.

    Bounded work: each pass tries O(n^2) 2-opt and O(n^2) Or-opt moves; at most
    ``max_passes`` passes per descent, then ``kicks`` perturb-and-descend rounds drawn from
    ``random.Random(seed)`` (so the result is reproducible; default: max(20, 1000 / n), as
    kicks on small problems are cheap). An order that already misses a window is returned
    unchanged.
    """
    order = list(sequence)
    if len(order) < 2:
        return order
    kwargs = {'must_finish': must_finish}
    times = visit_times(order, start, start_time, travel, duration, windows, **kwargs)
    if times is None:
        return order
    before = sequence_length(order, start, travel)
    keys = list(dict.fromkeys([start] + order))
    index = {key: k for k, key in enumerate(keys)}
    visited = set(order)
    matrix = np.array([[0.0 if a == b else travel(a, b) if b in visited else math.inf
                        for b in keys] for a in keys], dtype=float)
    mrows = matrix.tolist()
    # Route of visit ids: 0 is the start, visit v (1..n) is order[v - 1]; place[v] its key.
    place = [index[start]] + [index[p] for p in order]
    dur = [0.0] + [float(duration.get(p, 0.0)) for p in order]
    route = list(range(len(place)))

    def descend(route: List[int], active: Optional[set] = None) -> List[int]:
        for _ in range(max(0, max_passes)):
            names = [order[v - 1] for v in route[1:]]
            times = visit_times(names, start, start_time, travel, duration, windows, **kwargs)
            if times is None:      # cannot happen: every accepted move was checked
                break
            nodes: List[Summary] = [(0.0, start_time, start_time, True)] + [None] * len(order)
            for v, name, begin in zip(route[1:], names, times):
                lo, hi = _window_holding(begin, dur[v], windows.get(name) or (), must_finish)
                nodes[v] = (dur[v], lo, hi, lo <= hi)
            search = _LocalSearch(route, place, nodes, matrix, mrows, start_time, active)
            search.two_opt()
            search.or_opt()
            route, active = search.route, search.touched
            if not active:
                break
        return route

    def length(route: List[int]) -> float:
        return float(sum(matrix[place[u], place[v]] for u, v in zip(route, route[1:])))

    route = descend(route)
    best = length(route)
    rng = random.Random(seed)
    if kicks is None:
        kicks = max(MIN_KICKS, KICK_BUDGET // len(order))
    for _ in range(kicks):
        kicked = _kick(route, rng, order, start, start_time, travel, duration, windows, kwargs)
        if kicked is None:
            continue
        trial = descend(*kicked)
        size = length(trial)
        if size < best - _EPS:
            route, best = trial, size
    result = [order[v - 1] for v in route[1:]]
    if (sequence_length(result, start, travel) > before
            or visit_times(result, start, start_time, travel, duration, windows,
                           **kwargs) is None):
        return order               # rounding disagreed with the summaries: keep the input
    return result


def _kick(route, rng, order, start, start_time, travel, duration, windows, kwargs):
    """Perturb a route by up to three random window-keeping moves of short runs.

    Returns the new route and the visits next to the changes (where the descent looks), or
    None if no random move kept the windows.
    """
    route, touched = list(route), set()
    n = len(route) - 1
    done = 0
    for _ in range(KICK_TRIES):
        size = rng.randint(1, min(3, n))
        f = rng.randint(1, n - size + 1)
        run = route[f:f + size]
        rest = route[:f] + route[f + size:]
        at = rng.randint(1, len(rest))
        trial = rest[:at] + run + rest[at:]
        names = [order[v - 1] for v in trial[1:]]
        if visit_times(names, start, start_time, travel, duration, windows, **kwargs):
            touched.update(route[max(f - 1, 1):f + size + 1])
            touched.update(trial[max(at - 1, 1):at + size + 1])
            route, done = trial, done + 1
            if done == KICK_MOVES:
                break
    return (route, touched) if done else None


def _earliest_start(arrival: float, length: float, windows: Sequence[Window],
                    must_finish: bool) -> Optional[float]:
    """Earliest start no earlier than ``arrival`` inside one of ``windows``; None if none."""
    if not windows:
        return arrival
    for lo, hi in sorted(windows):
        begin = max(arrival, lo)
        if begin <= (hi - length if must_finish else hi):
            return begin
    return None


def _window_holding(begin: float, length: float, windows: Sequence[Window],
                    must_finish: bool) -> Tuple[float, float]:
    """Find the window (as bounds on the start) that holds a visit starting at ``begin``."""
    if not windows:
        return -math.inf, math.inf
    for lo, hi in sorted(windows):
        last = hi - length if must_finish else hi
        if lo <= begin <= last:
            return lo, last
    return begin, begin            # unreachable for times from visit_times


def _cat(first: Summary, second: Summary, gap: float) -> Summary:
    """Summary of run ``first`` followed, ``gap`` of travel later, by run ``second``."""
    d1, e1, l1, ok1 = first
    d2, e2, l2, ok2 = second
    lead = d1 + gap
    return (lead + d2, max(e1, e2 - lead), min(l1, l2 - lead),
            ok1 and ok2 and e1 + lead <= l2)


class _LocalSearch:
    """Window-checked 2-opt and Or-opt over a route of visit ids (position 0: the start).

    The length change of every move of one kind is computed at once with numpy; only the
    moves that shorten the tour are checked against the windows, walking the summary of the
    run they displace only as far as the farthest such move (and no farther than the first
    window it breaks).
    """

    def __init__(self, route: List[int], place: List[int], nodes: List[Summary],
                 matrix: np.ndarray, mrows: List[List[float]], start_time: float,
                 active: Optional[set] = None):
        self.route, self.place, self.nodes, self.matrix = route, place, nodes, matrix
        self.mrows = mrows
        self.start_time = start_time
        self.active = active            # visits whose neighbourhood is scanned (None: all)
        self.touched: set = set()       # visits next to a change: the next pass's active set
        self._refresh()

    def _starts(self, lo: int, hi: int, before: int, after: int) -> List[int]:
        """Positions in lo..hi within ``before``/``after`` of an active visit (all if None)."""
        if self.active is None:
            return list(range(lo, hi + 1))
        where = [k for k, v in enumerate(self.route) if v in self.active]
        return sorted({i for k in where for i in range(k - before, k + after + 1)
                       if lo <= i <= hi})

    def _touch(self, lo: int, hi: int) -> None:
        r = self.route
        self.touched.update(r[max(lo, 1):min(hi, len(r) - 1) + 1])

    def _refresh(self, lo: int = 1, hi: Optional[int] = None) -> None:
        """Update per-position data after a move that changed positions ``lo..hi``.

        Prefix and suffix summaries are extended lazily (:meth:`_pre`, :meth:`_suf`): the
        scan moves forward, so after a move only the few entries near it are rebuilt.
        """
        r = self.route
        last = len(r) - 1
        self.at = [self.place[v] for v in r]                 # place (matrix index) by position
        self.np_at = np.array(self.at, dtype=np.intp)
        self.sm = [self.nodes[v] for v in r]                 # visit summary by position
        if hi is None:
            self.pre, self.pre_ok = [self.sm[0]] * (last + 1), 0
            self.suf, self.suf_ok = [self.sm[last]] * (last + 2), last
        else:
            self.pre_ok = min(self.pre_ok, lo - 1)
            self.suf_ok = max(self.suf_ok, hi + 1) if hi < last else last
            self.suf[last] = self.sm[last]
        edge = self.matrix[self.np_at[:-1], self.np_at[1:]]        # leg k-1 -> k
        back = self.matrix[self.np_at[1:], self.np_at[:-1]]        # the same leg driven back
        back[0] = 0.0                                   # never driven: the start stays first
        self.cum = np.concatenate(([0.0], np.cumsum(edge)))
        self.rcum = np.concatenate(([0.0], np.cumsum(back)))
        self.edge = np.concatenate((edge, [0.0]))                  # leg k -> k+1 (0 at end)

    def _pre(self, k: int) -> Summary:
        """Summary of ``route[0..k]``."""
        if k > self.pre_ok:
            pre, sm, at, m = self.pre, self.sm, self.at, self.mrows
            for q in range(self.pre_ok + 1, k + 1):
                pre[q] = _cat(pre[q - 1], sm[q], m[at[q - 1]][at[q]])
            self.pre_ok = k
        return self.pre[k]

    def _suf(self, k: int) -> Summary:
        """Summary of ``route[k..last]`` (k >= 1)."""
        if k < self.suf_ok:
            suf, sm, at, m = self.suf, self.sm, self.at, self.mrows
            for q in range(self.suf_ok - 1, k - 1, -1):
                suf[q] = _cat(sm[q], suf[q + 1], m[at[q]][at[q + 1]])
            self.suf_ok = k
        return self.suf[k]

    def _meets(self, summary: Summary) -> bool:
        return summary[3] and self.start_time <= summary[2]

    def _next_cost(self, col: int) -> np.ndarray:
        """Cost from place ``col`` to the visit after each position (0 after the last)."""
        out = np.zeros(len(self.at))
        out[:-1] = self.matrix[col, self.np_at[1:]]
        return out

    def two_opt(self) -> bool:
        """Reverse runs ``route[i..j]`` where that shortens the tour and keeps the windows."""
        changed = False
        last = len(self.route) - 1
        t0 = self.start_time
        for i in self._starts(1, last - 1, 0, 1):
            at, sm, m, M = self.at, self.sm, self.mrows, self.matrix
            a, p_i = at[i - 1], at[i]
            js = np.arange(i + 1, last + 1)
            cols = self.np_at[js]
            gain = (M[a, cols] + (self.rcum[js] - self.rcum[i]) - M[a, p_i]
                    - (self.cum[js] - self.cum[i]) + self._next_cost(p_i)[js] - self.edge[js])
            cands = js[gain < -_EPS]
            if not len(cands):
                continue
            wanted = set(cands.tolist())
            far = int(cands[-1])
            hd, he, hl, hok = self._pre(i - 1)
            rd, re, rl, rok = sm[i]
            row_a = m[a]
            best, best_j = -_EPS, None
            for j in range(i + 1, far + 1):
                p_j = at[j]
                step = m[p_j][at[j - 1]]
                nd, ne, nl, nok = sm[j]              # rev = visit j, then the old rev
                lead = nd + step
                rok = rok and nok and ne + lead <= rl
                rd, re, rl = lead + rd, max(ne, re - lead), min(nl, rl - lead)
                lead = hd + row_a[p_j]                # joined = head, then rev
                jl = min(hl, rl - lead)
                if not (rok and hok and he + lead <= rl and t0 <= jl):
                    break                             # later j only start the reversal later
                if j in wanted:
                    g = float(gain[j - i - 1])
                    if g < best:
                        joined = (lead + rd, max(he, re - lead), jl, True)
                        if j < last:
                            joined = _cat(joined, self._suf(j + 1), m[p_i][at[j + 1]])
                        if self._meets(joined):
                            best, best_j = g, j
            if best_j is not None:
                r = self.route
                self.route = r[:i] + r[i:best_j + 1][::-1] + r[best_j + 1:]
                self._refresh(i, best_j)
                self._touch(i - 1, i + 1)
                self._touch(best_j - 1, best_j + 1)
                changed = True
        return changed

    def or_opt(self) -> bool:
        """Move runs of one to three visits elsewhere where that shortens and keeps windows."""
        changed = False
        for size in _OR_OPT_SIZES:
            for i in self._starts(1, len(self.route) - size, size, 1):
                if self._move_run(i, size):
                    changed = True
        return changed

    def _move_run(self, i: int, size: int) -> bool:
        """Best window-keeping move of ``route[i..i+size-1]``; applied if it shortens."""
        at, sm, m, M, t0 = self.at, self.sm, self.mrows, self.matrix, self.start_time
        last = len(at) - 1
        f, g = i, i + size - 1                        # first and last position of the run
        run = sm[f]
        for k in range(f + 1, g + 1):
            run = _cat(run, sm[k], m[at[k - 1]][at[k]])
        if not run[3]:
            return False
        p_f, p_g, p_b = at[f], at[g], at[f - 1]
        row_g = m[p_g]
        cut = m[p_b][p_f] + (row_g[at[g + 1]] if g < last else 0.0)
        bridge = m[p_b][at[g + 1]] if g < last else 0.0
        best, best_at = -_EPS, None
        np_at = self.np_at
        if g < last:                                  # forward: after position j > g
            js = np.arange(g + 1, last + 1)
            gain = (bridge - cut + M[np_at[js], p_f] + self._next_cost(p_g)[js]
                    - self.edge[js])
            cands = js[gain < -_EPS]
            if len(cands):
                wanted, far = set(cands.tolist()), int(cands[-1])
                hd, he, hl, hok = self._pre(f - 1)
                lead0 = hd + bridge
                md, me, ml, mok = sm[g + 1]
                for j in range(g + 1, far + 1):
                    p_j = at[j]
                    if j > g + 1:
                        nd, ne, nl, nok = sm[j]
                        lead = md + m[at[j - 1]][p_j]
                        mok = mok and nok and me + lead <= nl
                        md, me, ml = lead + nd, max(me, ne - lead), min(ml, nl - lead)
                    jl = min(hl, ml - lead0)
                    if not (mok and hok and he + lead0 <= ml and t0 <= jl):
                        break                         # the visits it jumps are already late
                    if j in wanted:
                        gj = float(gain[j - g - 1])
                        if gj < best:
                            joined = (lead0 + md, max(he, me - lead0), jl, True)
                            whole = _cat(joined, run, m[p_j][p_f])
                            if j < last:
                                whole = _cat(whole, self._suf(j + 1), row_g[at[j + 1]])
                            if self._meets(whole):
                                best, best_at = gj, j
        if f > 1:                                     # backward: before position j < f
            js = np.arange(1, f)
            prev = np_at[js - 1]
            gain = (bridge - cut + M[prev, p_f] + M[p_g, np_at[js]] - self.edge[js - 1])
            cands = js[gain < -_EPS]
            mid, mid_from = None, f                   # summary of route[mid_from..f-1]
            tail = self._suf(g + 1) if g < last else None
            for j in sorted(cands.tolist(), reverse=True):
                gj = float(gain[j - 1])
                if gj >= best:
                    continue
                while mid_from > j:
                    mid_from -= 1
                    k = mid_from
                    mid = sm[k] if mid is None else _cat(sm[k], mid, m[at[k]][at[k + 1]])
                whole = _cat(_cat(self._pre(j - 1), run, m[at[j - 1]][p_f]), mid, row_g[at[j]])
                if tail is not None:
                    whole = _cat(whole, tail, m[at[f - 1]][at[g + 1]])
                if self._meets(whole):
                    best, best_at = gj, -j
        if best_at is None:
            return False
        r = self.route
        moved = r[f:g + 1]
        if best_at > 0:
            j = best_at
            self.route = r[:f] + r[g + 1:j + 1] + moved + r[j + 1:]
            self._refresh(f, j)
            self._touch(f - 1, f)
            self._touch(j - size, j + 1)
        else:
            j = -best_at
            self.route = r[:j] + moved + r[j:f] + r[g + 1:]
            self._refresh(j, g)
            self._touch(j - 1, j + size)
            self._touch(g, g + 1)
        return True
