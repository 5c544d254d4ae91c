"""The search on section 6.2's random workstations and its statistics, trace and critics."""

import math
from pathlib import Path

import pytest

from bumpers_ros.schedule import load_problem, parse_problem, solve
from bumpers_ros.schedule.generate import random_workstations, strip_meta
from bumpers_ros.schedule.improve import visit_times
from bumpers_ros.schedule.sda import SDA
from bumpers_ros.schedule.search import Prefix, Searcher, SearchOptions


def _check_tour(doc, result):
    """Independent check: the visiting order meets every deadline and covers every station."""
    order = [s['task'] for s in result.task_steps()]
    assert sorted(order) == sorted(t['name'] for t in doc['tasks'])
    xy = doc['coordinates']

    def travel(a, b):
        return math.dist(xy[a], xy[b])
    deadlines = {t['name']: [(-math.inf, t['deadline'])] for t in doc['tasks']}
    times = visit_times(order, 'start', 0.0, travel, {}, deadlines, must_finish=True)
    assert times is not None, 'a station is visited after its deadline'
    length = sum(s['distance'] for s in result.steps if s['kind'] == 'transition')
    assert length == pytest.approx(result.stats['tour_length'])
    return length


@pytest.mark.parametrize('n', [10, 50])
def test_random_workstations_are_solved_with_little_search(n):
    for seed in range(5):
        doc = random_workstations(n, seed)
        result = solve(parse_problem(strip_meta(doc)), improve=False)
        assert result.feasible, result.reason
        assert n <= result.stats['prefixes_expanded'] <= 3 * n
        length = _check_tour(doc, result)
        assert length < doc['meta']['random_path_length']


def test_improvement_keeps_every_deadline_and_never_lengthens():
    doc = random_workstations(40, 7)
    plain = solve(parse_problem(strip_meta(doc)), improve=False)
    better = solve(parse_problem(strip_meta(doc)))
    assert better.stats['improved_by'] >= 0
    assert _check_tour(doc, better) == pytest.approx(
        _check_tour(doc, plain) - better.stats['improved_by'])
    assert 'improved' in {r for s in better.task_steps() for r in s['reasons']}


def test_search_limits_follow_section_4_2_1():
    """Front max(4, ln N^2), bushiness max(2, ln N)."""
    assert SearchOptions().limits(10)[:2] == (5, 3)
    assert SearchOptions().limits(2)[:2] == (4, 2)
    assert SearchOptions().limits(1000)[:2] == (14, 7)
    stats = solve(parse_problem(strip_meta(random_workstations(100, 1)))).stats
    assert (stats['front_size'], stats['bushiness']) == (10, 5)


def test_json_document_has_the_contract_fields():
    result = solve(parse_problem(strip_meta(random_workstations(8, 2))))
    doc = result.to_json()
    assert doc['feasible'] is True
    assert set(doc['finish']) == {'lower', 'upper'}
    for step in doc['steps']:
        assert {'task', 'kind', 'lower', 'safe', 'upper', 'reasons'} <= set(step)
        assert step['kind'] in ('task', 'transition')
        if step['kind'] == 'transition':
            assert {'from', 'to', 'distance'} <= set(step)
    assert {'prefixes_expanded', 'backtracks', 'critics_fired', 'cpu_time',
            'final_weights'} <= set(doc['stats'])


def test_trace_prints_ready_tasks_with_four_numbers_and_reasons():
    lines = []
    doc = random_workstations(6, 4)
    solve(parse_problem(strip_meta(doc)), trace=lines.append)
    text = '\n'.join(lines)
    assert 'The task weight factor is: 8' in text
    assert 'are ready to be scheduled' in text and '|1|' in text
    assert 'The status of the Schedule Dependency Array is:' in text
    ready = [ln for ln in lines if ln.startswith('The tasks (')][0]
    name, *numbers = ready[len('The tasks ('):].split(' (')[0].split()
    assert name.startswith('w') and len(numbers) == 4
    assert any(r in ready for r in ('closest-dl', 'min-state-change', 'best-dd'))


def test_tight_deadlines_fire_critics_and_shift_weights():
    """Deadline-heavy problems make the critics fire (Table 4.1); weights decay back."""
    doc = strip_meta(random_workstations(30, 11, slop=0.0))
    result = solve(parse_problem(doc), improve=False, strategy='best')
    fired = result.stats['critics_fired']
    assert set(fired) == {'deadline', 'impending-deadline', 'resource', 'potential-deadline',
                          'delay-deadline'}
    assert result.feasible
    assert sum(fired.values()) > 0


def test_best_first_strategy_also_solves():
    doc = random_workstations(30, 5)
    result = solve(parse_problem(strip_meta(doc)), strategy='best', improve=False)
    assert result.feasible
    _check_tour(doc, result)
    with pytest.raises(TypeError, match='strategy'):
        solve(parse_problem(strip_meta(doc)), strategy='random')


def test_critic_board_follows_table_4_1_and_decays():
    """Section 4.7.3: each dead end shifts the weights by its column of Table 4.1.

    Unreinforced, they decay back to Table 6.2's initial values (1 step every 2 iterations).
    """
    from bumpers_ros.schedule.critics import CriticBoard
    from bumpers_ros.schedule.rating import Weights
    board = CriticBoard()
    start = Weights().as_dict()
    assert board.fire('deadline', 'absolute')
    w = board.weights().as_dict()
    for name in ('task_weight', 'approaching_deadline', 'rtt'):
        assert w[name] > start[name]
    assert w['domain'] == start['domain']
    assert board.fire('deadline', 'relative')          # cancels task weight and RTT
    w = board.weights().as_dict()
    assert w['task_weight'] == start['task_weight'] and w['waste_time'] < start['waste_time']
    assert w['approaching_deadline'] > start['approaching_deadline']
    assert board.fire('resource', 'resource')
    assert board.weights().domain > start['domain']
    assert not board.fire('potential-deadline')         # prunes, does not re-score
    for _ in range(20):
        board.tick()
    assert board.weights().as_dict() == start
    assert board.fired['deadline'] == 2 and board.fired['potential-deadline'] == 1


def _line(tasks, constraints=(), restrictions=()):
    return {'domain': 'places', 'name': 'line', 'start': {'place': 'p0', 'time': 0},
            'coordinates': {f'p{k}': [k, 0] for k in range(6)}, 'tasks': tasks,
            'constraints': list(constraints), 'restrictions': list(restrictions)}


def test_resource_dead_end_fires_the_resource_critic_and_backtracks():
    """No legal transition into any ready task (3.2.2 restriction): resource critic."""
    doc = _line([{'name': 'a', 'place': 'p1'}, {'name': 'b', 'place': 'p3'},
                 {'name': 'c', 'place': 'p2'}],
                [{'precedes': ['b', 'c']}],
                [{'name': 'closed', 'property': 'place', 'filter': {'not_in': ['p3']},
                  'trigger': {'if_scheduled': 'a'}, 'release': {'task': 'c'}}])
    result = solve(parse_problem(doc), optimize=False)
    assert result.feasible
    order = [s['task'] for s in result.task_steps()]
    assert order.index('b') < order.index('a')        # p3 first, before it closes
    assert result.stats['critics_fired']['resource'] >= 1
    assert result.stats['backtracks'] >= 1


def test_front_bushiness_backup_and_thinning_show_in_the_stats():
    """Section 4.2.1/4.2.2: the front spills to the backup queue, which is drawn on.

    A tiny backup queue drops prefixes; thinning drops ready tasks.
    """
    from bumpers_ros.schedule import load_problem
    result = solve(load_problem('vehicle_errands'))
    s = result.stats
    assert (s['front_size'], s['bushiness'], s['backup_size']) == (5, 3, 40)
    assert s['front_overflow'] > 0 and s['backup_used'] > 0
    narrow = solve(load_problem('vehicle_errands'), front=1, bushiness=1, backup=2)
    assert narrow.stats['dropped'] > 0                  # the bounded backup queue overflows
    wide = solve(parse_problem(strip_meta(random_workstations(40, 2))), improve=False)
    assert wide.stats['thinned'] > 40                   # 40 ready, about 6 kept each step
    factors = {'task_weight', 'approaching_deadline', 'rtt', 'domain', 'zero_state_delay',
               'waste_time'}
    assert set(wide.stats['final_weights']) >= factors


def test_reasons_vocabulary_of_appendix_a():
    """The itinerary's reasons: lowest-rtt, best-dd, closest-dl, min-state-change, ..."""
    from bumpers_ros.schedule import load_problem
    from bumpers_ros.schedule.itinerary import REASONS
    result = solve(load_problem('vehicle_errands'))
    seen = {r for s in result.task_steps() for r in s['reasons']}
    assert {'lowest-rtt', 'best-dd', 'closest-dl', 'min-state-change', 'only-choice'} <= seen
    assert seen <= set(REASONS)
    first = result.task_steps()[0]
    assert 'closest-dl' in first['reasons']


def _forbin_searcher():
    """Return a Searcher over the Forbin factory (section 6.4) and its root prefix."""
    problem = load_problem(Path(__file__).resolve().parents[1] / 'config' / 'problems'
                           / 'forbin_factory.yaml')
    sda = SDA(problem.tasks, problem.pos, problem.conditionals, problem.loops)
    sda.reduce()
    searcher = Searcher(sda, problem.domain, problem.start_time, SearchOptions(), None)
    state = sda.initial()
    root = Prefix(None, None, problem.domain.initial_world, state, problem.start_time, 0,
                  None, sda.pending(state))
    return searcher, root


def _follow(searcher, prefix, names):
    for name in names:
        children, dead = searcher.expand(prefix)
        assert dead is None
        prefix = next(c for c in children if searcher.tasks[c.step.task].name == name)
    return prefix


def test_remaining_estimate_counts_each_set_of_alternatives_once():
    """4.7.1: an undecided set of alternative plans counts as its shortest plan, once."""
    searcher, root = _forbin_searcher()
    groups = sorted((len(m), k) for m, k in searcher.alt_groups)
    assert groups == [(7, 1), (7, 1)]                  # widget-bit, gizmo-bit: 3 plans each
    assert searcher.remaining_estimate(root) == 20 - 2 * 6
    searcher.dead_end(root)
    after = _follow(searcher, root, ['widget-get-bit'])   # plan 2: the others evaporate
    assert searcher.remaining_estimate(after) == 4 + 4


def test_sampled_step_leaves_out_the_wait_of_a_restriction():
    """While the lathe runs the chuck's wait is one wait, not each ready task's step (4.7.1)."""
    searcher, root = _forbin_searcher()
    searcher.dead_end(root)
    running = _follow(searcher, root, ['widget-get-bit', 'widget-put-bit',
                                       'widget-push-button'])
    assert running.world.restrictions
    cands, dead = searcher.ready(running)
    assert dead is None
    assert max(c.transition.lower for c in cands) >= 11       # remove-bit waits for the run
    assert searcher.sampled <= 4.0                            # travel + duration only


CHAIN_DOC = {
    'domain': 'places', 'name': 'chain', 'start': {'place': 'start', 'time': 0.0}, 'speed': 1.0,
    'coordinates': {'start': [0, 0], 'a': [3, 0], 'b': [-10, 0], 'c': [-10, 10]},
    'tasks': [{'name': 'A', 'place': 'a', 'duration': 0.0, 'deadline': 100.0},
              {'name': 'B', 'place': 'b', 'duration': 0.0, 'deadline': 17.0},
              {'name': 'C', 'place': 'c', 'duration': 0.0, 'deadline': 22.0}]}


def test_deadline_chain_sees_what_the_update_deadline_check_cannot():
    """After A (nearest) B and C are each still reachable, but not one after the other."""
    problem = parse_problem(CHAIN_DOC)
    sda = problem.sda()
    searcher = Searcher(sda, problem.domain, 0.0, SearchOptions())
    searcher.run()
    root = Prefix(None, None, problem.domain.initial_world, sda.initial(), 0.0, 0, None,
                  sda.pending(sda.initial()))
    assert searcher.chain and searcher.chain_lateness(root) == 0.0
    after_a = searcher.place(root, sda.index['A'])
    assert searcher.dead_end(after_a) is None                   # each deadline alone: fine
    assert searcher.chain_lateness(after_a) == pytest.approx(4.0)   # B at 16, C at 26 > 22
    with_chain = solve(problem, improve=False, optimize=False)
    without = solve(problem, improve=False, optimize=False, deadline_chain=False)
    assert [s['task'] for s in with_chain.task_steps()] == ['B', 'C', 'A']
    assert with_chain.stats['backtracks'] == 0 and without.stats['backtracks'] == 1
    assert with_chain.stats['critics_fired']['deadline'] == 0
    assert without.stats['critics_fired']['deadline'] > 0
    assert with_chain.finish['lower'] == without.finish['lower'] == pytest.approx(36.4012, 1e-4)


def test_pruned_siblings_do_not_run_the_weights_away_where_the_chain_watches():
    """A daughter dropped by the update-deadline check is no dead end: no Table 4.1 shift.

    Without the chain every such daughter fired the deadline critic (+1 Table 4.1 step, and
    no decay while they keep coming): approaching-deadline, RTT and task weight grew
    several-fold.
    """
    doc = strip_meta(random_workstations(50, 0, slop_rule='remaining'))
    watched = solve(parse_problem(doc), improve=False, optimize=False)
    old = solve(parse_problem(doc), improve=False, optimize=False, deadline_chain=False)
    assert watched.feasible and old.feasible
    assert watched.stats['critics_fired']['deadline'] <= 2
    assert old.stats['critics_fired']['deadline'] >= 20
    assert old.stats['peak_weights']['approaching_deadline'] > 2 * 14.0
    assert watched.stats['peak_weights'].get('approaching_deadline', 14.0) <= 1.5 * 14.0
    assert watched.stats['tour_length'] < old.stats['tour_length']
    assert watched.stats['prefixes_expanded'] < old.stats['prefixes_expanded']


def test_on_the_way_is_kept_by_thinning_and_rated_by_the_slack_it_takes():
    """A task on the way to the approaching deadline survives thinning and costs it nothing."""
    coordinates = {'start': [0, 0], 'u': [20, 0], 'a': [10, 0.5]}
    tasks = [{'name': 'U', 'place': 'u', 'duration': 0.0, 'deadline': 30.0},
             {'name': 'A', 'place': 'a', 'duration': 0.0, 'deadline': 2000.0}]
    for k, (x, y) in enumerate([(-2, 0), (0, -2), (0, 2), (-2, -2), (2, 2)]):
        coordinates[f'n{k}'] = [x, y]
        tasks.append({'name': f'N{k}', 'place': f'n{k}', 'duration': 0.0,
                      'deadline': 1000.0 + k})
    problem = parse_problem({'domain': 'places', 'name': 'on-the-way', 'speed': 1.0,
                             'start': {'place': 'start', 'time': 0.0},
                             'coordinates': coordinates, 'tasks': tasks})
    sda = problem.sda()
    searcher = Searcher(sda, problem.domain, 0.0, SearchOptions(max_expansions=1))
    searcher.run()
    root = Prefix(None, None, problem.domain.initial_world, sda.initial(), 0.0, 0, None,
                  sda.pending(sda.initial()))
    cands, dead = searcher.ready(root)
    assert dead is None
    by_name = {searcher.tasks[c.task].name: c for c in cands}
    assert 'on-the-way' in by_name['A'].reasons
    assert by_name['U'].deadline_cost == 0.0                     # the approaching deadline
    assert by_name['A'].deadline_cost == pytest.approx(math.hypot(10, 0.5) * 2 - 20)
    near = min((c for c in cands if c.task != sda.index['A']),
               key=lambda c: c.transition.lower)
    assert near.deadline_cost == pytest.approx(near.end + math.dist(
        coordinates[searcher.tasks[near.task].state.place], coordinates['u']) - 20)
    old = Searcher(sda, problem.domain, 0.0, SearchOptions(deadline_chain=False))
    assert 'A' not in {old.tasks[c.task].name for c in old.ready(root)[0]}


def test_daughters_chain_from_the_parent_equals_the_chain_of_each_daughter():
    """The O(N) update of the chain per expansion matches chaining each daughter afresh."""
    import random
    doc = strip_meta(random_workstations(40, 3, slop_rule='remaining', slop=0.1))
    rng = random.Random(3)
    for t in doc['tasks']:
        t['duration'] = rng.uniform(0.0, 3.0)
        t['deadline'] += 100.0
    problem = parse_problem(doc)
    sda = problem.sda()
    searcher = Searcher(sda, problem.domain, 0.0, SearchOptions(max_expansions=1))
    searcher.run()
    prefix = Prefix(None, None, problem.domain.initial_world, sda.initial(), 0.0, 0, None,
                    sda.pending(sda.initial()))
    checked = 0
    for _ in range(30):
        cands, dead = searcher.ready(prefix)
        assert dead is None
        for c in cands:
            c.child = searcher.make_child(prefix, c)
        fast = searcher._daughters_chain_lateness(prefix, cands)
        assert fast == pytest.approx([searcher.chain_lateness(c.child) for c in cands],
                                     abs=1e-9)
        checked += sum(v > 0 for v in fast)
        prefix = min((c.child for c in cands), key=lambda p: (searcher.chain_lateness(p),
                                                              p.now))
    assert checked > 0                     # some daughters broke the chain


def test_walk_ett_shortens_tours_where_deadlines_bind_and_keeps_n_expansions():
    """Issue 12: the ETT as a completion that keeps the deadline chain (``ett_walk``).

    On the 'remaining' family (binding deadlines) at N = 50 the search alone then follows the
    best completion at every step: N prefixes, about a fifth shorter than with the sampled
    step (``ett_walk=False``, the previous search, which stays reachable).
    """
    walked, sampled = [], []
    for seed in range(3):
        doc = strip_meta(random_workstations(50, seed, slop_rule='remaining'))
        new = solve(parse_problem(doc), improve=False, optimize=False)
        old = solve(parse_problem(doc), improve=False, optimize=False, ett_walk=False)
        assert new.feasible and old.feasible
        _check_tour(doc, new)
        assert new.stats['prefixes_expanded'] == 50 and new.stats['walk_steps'] > 0
        assert 'walk_steps' not in old.stats
        assert any('walk' in step['reasons'] for step in new.task_steps())
        again = solve(parse_problem(doc), improve=False, optimize=False)
        assert again.task_steps() == new.task_steps()                # deterministic
        walked.append(new.stats['tour_length'])
        sampled.append(old.stats['tour_length'])
    assert sum(walked) < 0.9 * sum(sampled)
    assert all(w <= s * 1.01 for w, s in zip(walked, sampled))


def test_walk_is_a_completion_that_keeps_the_chain_at_every_step():
    """A daughter's walk is a real schedule: each step keeps the chain; it ends at its ETT."""
    doc = strip_meta(random_workstations(30, 5, slop_rule='remaining'))
    problem = parse_problem(doc)
    sda = problem.sda()
    searcher = Searcher(sda, problem.domain, 0.0, SearchOptions(max_expansions=1))
    searcher.run()
    assert searcher.walk
    root = Prefix(None, None, problem.domain.initial_world, sda.initial(), 0.0, 0, None,
                  sda.pending(sda.initial()))
    cands, dead = searcher.ready(root)
    assert dead is None and len(cands) > 1
    children = [searcher.make_child(root, c) for c in cands]
    children = [p for p in children if searcher.chain_lateness(p) <= 1e-6]
    together = searcher._walks(children)
    for child, (finish, order) in zip(children, together):
        alone = searcher._walks([child])[0]
        assert alone[0] == finish and list(alone[1]) == list(order)
        prefix = child
        for j in order:
            prefix = searcher.place(prefix, int(j))
            assert prefix is not None and searcher.chain_lateness(prefix) <= 1e-6
        assert not prefix.pending and prefix.now == pytest.approx(finish)


def test_walk_is_off_by_default_above_walk_max_and_off_the_chain():
    """The walk costs O(N) numpy per step of N steps per daughter: default up to WALK_MAX."""
    from bumpers_ros.schedule.search import WALK_MAX
    doc = strip_meta(random_workstations(WALK_MAX + 1, 0))
    big = solve(parse_problem(doc), improve=False, optimize=False)
    assert big.feasible and 'walk_steps' not in big.stats
    problem = parse_problem(CHAIN_DOC)
    for options in ({'deadline_chain': False}, {'strategy': 'depth'}, {'ett_walk': False}):
        r = solve(problem, improve=False, optimize=False, **options)
        assert 'walk_steps' not in r.stats
    assert 'walk_steps' in solve(problem, improve=False, optimize=False).stats
