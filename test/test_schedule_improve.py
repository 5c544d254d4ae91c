"""The improvement phase: shorter tours, never a broken window, never a longer tour."""

import itertools
import math
import random

import pytest

from bumpers_ros.schedule.generate import distance, random_workstations
from bumpers_ros.schedule.improve import improve_sequence, sequence_length, visit_times

INF = math.inf


def _euclid(points):
    return lambda a, b: math.dist(points[a], points[b])


def _crosses(p, q, r, s):
    """Tell whether segments pq and rs cross properly."""
    def side(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (side(p, q, r) * side(p, q, s) < 0) and (side(r, s, p) * side(r, s, q) < 0)


# start (0, 0); a (0, 10), b (10, 0), c (10, 10): the tour a, b, c crosses itself.
SQUARE = {'s': (0, 0), 'a': (0, 10), 'b': (10, 0), 'c': (10, 10)}


def test_a_crossed_tour_is_uncrossed_when_windows_allow():
    travel = _euclid(SQUARE)
    out = improve_sequence(['a', 'b', 'c'], 's', 0.0, travel, {}, {})
    assert sequence_length(out, 's', travel) == pytest.approx(30.0)
    assert sorted(out) == ['a', 'b', 'c']


def test_windows_are_kept_where_plain_two_opt_would_break_them():
    travel = _euclid(SQUARE)
    windows = {'a': [(0.0, 10.0)], 'b': [(0.0, 25.0)]}       # a first, b by 25
    plain = improve_sequence(['a', 'b', 'c'], 's', 0.0, travel, {}, {})
    assert visit_times(plain, 's', 0.0, travel, {}, windows) is None   # 2-opt alone: late
    out = improve_sequence(['a', 'b', 'c'], 's', 0.0, travel, {}, windows)
    assert out == ['a', 'b', 'c']                            # the only order that is in time


def test_a_late_opening_window_is_respected():
    travel = _euclid(SQUARE)
    # c opens at 40 and b closes at 44: a, c, b (what 2-opt alone picks) reaches b at 50;
    # b, c, a (as short, 30) waits at c until 40 and is in time.
    windows = {'c': [(40.0, 45.0)], 'b': [(0.0, 44.0)]}
    assert visit_times(['a', 'c', 'b'], 's', 0.0, travel, {}, windows) is None
    out = improve_sequence(['a', 'b', 'c'], 's', 0.0, travel, {}, windows)
    assert visit_times(out, 's', 0.0, travel, {}, windows) == [10.0, 40.0, 50.0]
    assert out == ['b', 'c', 'a']


def test_several_windows_and_durations_are_honoured():
    rng = random.Random(11)
    for trial in range(12):
        points = {'s': (50.0, 50.0)}
        points.update({f'p{k}': (rng.uniform(0, 100), rng.uniform(0, 100)) for k in range(9)})
        travel = _euclid(points)
        order = [f'p{k}' for k in range(9)]
        rng.shuffle(order)
        duration = {p: rng.choice([0.0, 2.0, 5.0]) for p in order}
        times = visit_times(order, 's', 0.0, travel, duration, {})
        windows = {}
        for p, t in zip(order, times):                       # windows around the given visits
            gap = rng.uniform(0.0, 40.0)
            windows[p] = [(max(0.0, t - 60.0), t + gap), (t + gap + 30.0, t + gap + 60.0)]
        for must_finish in (False, True):
            if must_finish:
                windows = {p: [(lo, hi + duration[p]) for lo, hi in w]
                           for p, w in windows.items()}
            assert visit_times(order, 's', 0.0, travel, duration, windows,
                               must_finish=must_finish) is not None
            out = improve_sequence(order, 's', 0.0, travel, duration, windows,
                                   must_finish=must_finish)
            assert sorted(out) == sorted(order)
            assert visit_times(out, 's', 0.0, travel, duration, windows,
                               must_finish=must_finish) is not None, trial
            assert (sequence_length(out, 's', travel)
                    <= sequence_length(order, 's', travel) + 1e-9)


@pytest.mark.parametrize('n,rule', [(10, 'remaining'), (40, 'remaining'), (120, 'remaining'),
                                    (40, 'pool')])
def test_random_workstations_get_shorter_and_keep_every_deadline(n, rule):
    saved = 0.0
    for seed in range(3 if n > 50 else 6):
        doc = random_workstations(n, seed, slop_rule=rule)
        travel = lambda a, b, d=doc: distance(d, a, b)           # noqa: E731
        windows = {t['place']: [(0.0, t['deadline'])] for t in doc['tasks']}
        path = doc['meta']['random_path']
        out = improve_sequence(path, 'start', 0.0, travel, {}, windows)
        assert sorted(out) == sorted(path)
        assert visit_times(out, 'start', 0.0, travel, {}, windows) is not None
        before, after = (sequence_length(p, 'start', travel) for p in (path, out))
        assert after <= before
        saved += before - after
    assert saved > 0.1 * n


def test_tight_deadlines_reach_the_best_order_on_small_problems():
    """Against an exact subset DP (deadline-only windows, speed 1: time = length)."""
    hits = 0
    for seed in range(12):
        doc = random_workstations(8, seed, slop_rule='remaining')
        travel = lambda a, b, d=doc: distance(d, a, b)           # noqa: E731
        windows = {t['place']: [(0.0, t['deadline'])] for t in doc['tasks']}
        out = improve_sequence(doc['meta']['random_path'], 'start', 0.0, travel, {}, windows)
        hits += sequence_length(out, 'start', travel) <= _best_length(doc) + 1e-6
    assert hits >= 9


def _best_length(doc):
    names = [t['place'] for t in doc['tasks']]
    late = [t['deadline'] for t in doc['tasks']]
    best = {}
    for i, name in enumerate(names):
        if distance(doc, 'start', name) <= late[i]:
            best[(1 << i, i)] = distance(doc, 'start', name)
    for mask in range(1, 1 << len(names)):
        for i in range(len(names)):
            now = best.get((mask, i))
            if now is None:
                continue
            for j in range(len(names)):
                then = now + distance(doc, names[i], names[j])
                key = (mask | 1 << j, j)
                if not mask >> j & 1 and then <= late[j] and then < best.get(key, INF):
                    best[key] = then
    return min(best.get(((1 << len(names)) - 1, i), INF) for i in range(len(names)))


def test_without_windows_no_crossing_is_left():
    rng = random.Random(5)
    points = {'s': (0.0, 0.0)}
    points.update({f'p{k}': (rng.uniform(0, 100), rng.uniform(0, 100)) for k in range(40)})
    order = [f'p{k}' for k in range(40)]
    out = improve_sequence(order, 's', 0.0, _euclid(points), {}, {}, max_passes=50)
    legs = list(zip(['s'] + out, out))
    for (p, q), (r, s) in itertools.combinations(legs, 2):
        assert not _crosses(points[p], points[q], points[r], points[s]), (p, q, r, s)


def test_small_instances_reach_near_the_best_order():
    rng = random.Random(2)
    for _ in range(10):
        points = {'s': (50.0, 50.0)}
        points.update({f'p{k}': (rng.uniform(0, 100), rng.uniform(0, 100)) for k in range(7)})
        travel = _euclid(points)
        order = [f'p{k}' for k in range(7)]
        best = min(sequence_length(list(p), 's', travel) for p in itertools.permutations(order))
        out = improve_sequence(order, 's', 0.0, travel, {}, {})
        assert sequence_length(out, 's', travel) <= 1.1 * best


def test_asymmetric_travel_is_never_made_longer():
    rng = random.Random(8)
    names = [f'p{k}' for k in range(12)]
    table = {(a, b): rng.uniform(1.0, 50.0) for a in names + ['s'] for b in names}
    travel = lambda a, b: table[(a, b)]                          # noqa: E731
    for _ in range(4):
        rng.shuffle(names)
        out = improve_sequence(list(names), 's', 0.0, travel, {}, {})
        assert sorted(out) == sorted(names)
        assert sequence_length(out, 's', travel) <= sequence_length(names, 's', travel) + 1e-9


def test_an_order_that_already_misses_a_window_is_returned_unchanged():
    travel = _euclid(SQUARE)
    windows = {'c': [(0.0, 1.0)]}
    assert improve_sequence(['a', 'b', 'c'], 's', 0.0, travel, {}, windows) == ['a', 'b', 'c']


def test_the_start_time_counts():
    travel = _euclid(SQUARE)
    windows = {'a': [(0.0, 110.0)], 'b': [(0.0, 125.0)]}
    assert improve_sequence(['a', 'b', 'c'], 's', 100.0, travel, {}, windows) == ['a', 'b', 'c']
    out = improve_sequence(['a', 'b', 'c'], 's', 0.0, travel, {}, windows)
    assert sequence_length(out, 's', travel) == pytest.approx(30.0)


@pytest.mark.parametrize('order', [[], ['a']])
def test_short_orders_come_back_as_they_are(order):
    assert improve_sequence(order, 's', 0.0, _euclid(SQUARE), {}, {}) == order


def test_a_place_visited_twice_keeps_both_visits():
    travel = _euclid({**SQUARE, 'd': (5, 5)})
    order = ['a', 'd', 'b', 'c', 'd']
    out = improve_sequence(order, 's', 0.0, travel, {}, {'d': [(0.0, 100.0)]})
    assert sorted(out) == sorted(order)
    assert sequence_length(out, 's', travel) <= sequence_length(order, 's', travel)


def test_kicks_escape_local_optima_and_are_reproducible():
    plain = kicked = 0.0
    for seed in range(6):
        doc = random_workstations(40, seed, slop_rule='remaining')
        travel = lambda a, b, d=doc: distance(d, a, b)           # noqa: E731
        windows = {t['place']: [(0.0, t['deadline'])] for t in doc['tasks']}
        path = doc['meta']['random_path']
        descent = improve_sequence(path, 'start', 0.0, travel, {}, windows, kicks=0)
        out = improve_sequence(path, 'start', 0.0, travel, {}, windows, kicks=20, seed=1)
        assert out == improve_sequence(path, 'start', 0.0, travel, {}, windows, kicks=20,
                                       seed=1)
        assert visit_times(out, 'start', 0.0, travel, {}, windows) is not None
        plain += sequence_length(descent, 'start', travel)
        kicked += sequence_length(out, 'start', travel)
        shortest = sequence_length(descent, 'start', travel)
        assert sequence_length(out, 'start', travel) <= shortest + 1e-9
    assert kicked < plain
