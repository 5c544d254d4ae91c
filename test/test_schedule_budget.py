"""Budgets, progress, early infeasibility and the best-first default (sections 4.2.1, 4.4)."""

import json
import math

import pytest

from bumpers_ros.schedule import cli, load_problem, parse_problem, solve
from bumpers_ros.schedule import search
from bumpers_ros.schedule.generate import random_workstations, strip_meta, tour_lateness
from bumpers_ros.schedule.problem import check_options


def _doc(n, seed, **kw):
    return strip_meta(random_workstations(n, seed, **kw))


def _order(result):
    return [s['task'] for s in result.task_steps()]


def _pair_clash(n=60):
    """Return a problem with two far stations that no order can both reach in time."""
    doc = _doc(n, 3, slop_rule='remaining')
    xy = doc['coordinates']
    names = [t['name'] for t in doc['tasks']]
    a = max(names, key=lambda k: xy[k][0] - xy[k][1])
    b = min(names, key=lambda k: xy[k][0] - xy[k][1])
    tight = max(math.dist(xy['start'], xy[a]), math.dist(xy['start'], xy[b])) + 1.0
    for t in doc['tasks']:
        if t['name'] in (a, b):
            t['deadline'] = tight
    return doc, a, b


def test_best_first_is_the_default_and_depth_stays_an_option():
    doc = _doc(20, 1)
    best = solve(parse_problem(doc), improve=False)
    depth = solve(parse_problem(doc), improve=False, strategy='depth')
    assert best.stats['strategy'] == 'best' and depth.stats['strategy'] == 'depth'
    assert best.feasible and depth.feasible
    assert best.stats['status'] == depth.stats['status'] == 'feasible'


def test_seed_stopping_rule_on_the_reference_problems():
    """Tables 6.3 and 6.5 under the seed's stopping rule (first complete schedule)."""
    errands = solve(load_problem('vehicle_errands'), optimize=False)
    assert errands.finish['lower'] <= 254 and errands.stats['prefixes_expanded'] <= 35
    forbin = solve(load_problem('forbin_factory'), optimize=False)
    assert forbin.finish['lower'] <= 47 and forbin.stats['prefixes_expanded'] <= 100
    assert solve(load_problem('forbin_factory')).finish['lower'] == 46    # + branch and bound


def test_deadline_chain_shortens_tours_where_deadlines_bind():
    """The 'remaining' family at N = 50: the deadline-chain critic, best-first and depth-first.

    Without it (and its on-the-way rating) the search (best) expands ~3.6 N prefixes for
    0.45 of the random path and depth-first drives 0.60; with it both keep to ~N prefixes
    and ~0.38 of the random path.
    """
    ratio, prefixes = {}, {}
    for strategy in ('best', 'depth'):
        for chain in (True, False):
            total, expanded = 0.0, 0
            for seed in range(3):
                doc = random_workstations(50, seed, slop_rule='remaining')
                r = solve(parse_problem(strip_meta(doc)), improve=False, optimize=False,
                          strategy=strategy, deadline_chain=chain)
                assert r.feasible
                total += r.stats['tour_length'] / doc['meta']['random_path_length']
                expanded += r.stats['prefixes_expanded']
            ratio[strategy, chain], prefixes[strategy, chain] = total / 3, expanded / 150
    for strategy in ('best', 'depth'):
        assert ratio[strategy, True] < 0.95 * ratio[strategy, False]
        assert prefixes[strategy, True] <= 1.5
    assert prefixes['best', False] > 2.0


def test_expansion_budget_gives_the_best_so_far_with_its_status():
    doc = _doc(40, 2)
    result = solve(parse_problem(doc), improve=False, max_expansions=5)
    assert result.stats['status'] == 'budget_exhausted'
    assert result.feasible and result.stats['dive_expansions'] > 0     # greedy completion
    assert sorted(_order(result)) == sorted(t['name'] for t in doc['tasks'])
    assert tour_lateness(doc, _order(result)) <= 1e-6


def test_time_limit_stops_the_search_with_a_schedule():
    doc = _doc(300, 4)
    result = solve(parse_problem(doc), improve=False, time_limit=0.01)
    assert result.stats['status'] == 'budget_exhausted'
    assert result.feasible and tour_lateness(doc, _order(result)) <= 1e-6
    assert result.stats['prefixes_expanded'] < 300


def test_branch_and_bound_under_a_time_limit_keeps_its_best_schedule():
    doc = _doc(60, 6)
    result = solve(parse_problem(doc), improve=False, optimize=True, time_limit=0.2)
    assert result.feasible and result.stats['status'] == 'budget_exhausted'
    assert tour_lateness(doc, _order(result)) <= 1e-6


def test_progress_reports_prefixes_and_best_finish(monkeypatch):
    monkeypatch.setattr(search, 'PROGRESS_AFTER', 0.0)
    monkeypatch.setattr(search, 'PROGRESS_EVERY', 0.0)
    reports = []
    solve(parse_problem(_doc(15, 0)), improve=False, progress=reports.append)
    assert len(reports) >= 15
    assert {'elapsed', 'prefixes_expanded', 'deepest', 'tasks', 'best_finish'} <= set(reports[0])
    assert reports[-1]['prefixes_expanded'] > reports[0]['prefixes_expanded']


def test_a_pair_no_order_fits_is_refused_before_the_search():
    doc, a, b = _pair_clash()
    result = solve(parse_problem(doc))
    assert not result.feasible and result.stats['prefixes_expanded'] == 0
    assert result.stats['status'] == 'infeasible'
    assert (a in result.reason or b in result.reason) and 'cannot both be done' in result.reason


@pytest.mark.parametrize('rule, slop', [('remaining', 0.0), ('pool', 0.02), ('remaining', 0.02)])
def test_the_pair_check_never_refuses_a_feasible_problem(rule, slop):
    """The random path meets every deadline (with no slop at all, exactly)."""
    for n in (2, 8, 40):
        for seed in range(4):
            result = solve(parse_problem(_doc(n, seed, slop_rule=rule, slop=slop)),
                           improve=False)
            assert result.feasible, result.reason


def test_new_options_are_validated():
    assert check_options({'time_limit': 2, 'strategy': 'score'}) == {
        'time_limit': 2.0, 'strategy': 'score'}
    for bad in (0, -1, float('nan'), True, '5'):
        with pytest.raises(ValueError, match='time_limit'):
            check_options({'time_limit': bad})
    with pytest.raises(TypeError, match='time_limit'):
        solve(parse_problem(_doc(5, 0)), time_limit=-2)
    with pytest.raises(TypeError, match='strategy'):
        solve(parse_problem(_doc(5, 0)), strategy='breadth')


def test_cli_time_limit_and_status(tmp_path, capsys):
    path = tmp_path / 'big.json'
    path.write_text(json.dumps(_doc(300, 5)))
    assert cli.main([str(path), '--json', '--time-limit', '0.01', '--no-improve']) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc['stats']['status'] == 'budget_exhausted' and doc['feasible']
    assert 'budget exhausted' in captured.err
    assert cli.main([str(path), '--time-limit', '-1']) == 2
    assert 'time-limit' in capsys.readouterr().err


def test_cli_progress_lines_on_stderr(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(search, 'PROGRESS_AFTER', 0.0)
    monkeypatch.setattr(search, 'PROGRESS_EVERY', 0.0)
    path = tmp_path / 'p.json'
    path.write_text(json.dumps(_doc(10, 1)))
    assert cli.main([str(path), '--no-improve']) == 0
    err = capsys.readouterr().err
    assert 'prefixes, deepest' in err and 'best finish' in err
    assert cli.main([str(path), '--no-improve', '--quiet']) == 0
    assert 'prefixes, deepest' not in capsys.readouterr().err
