"""Loops in the scheduler (seed chapter 5): repeat specs, RPOs, extraction, condensation.

Reference results: Figures 5.8 / 5.9 (painting widgets), Figure 5.10 (unordered
workstations) and Table 5.1 (two loops spaced 1 s and 5 s).
"""

import copy

import pytest
import yaml

from bumpers_ros.paths import share_dir
from bumpers_ros.schedule import parse_problem, ProblemError, solve
from bumpers_ros.schedule.loops import expand
from bumpers_ros.schedule.prerequisites import RepeatPrerequisiteObject
from bumpers_ros.schedule.sda import SDA
from bumpers_ros.schedule.tasks import Status

GP, FP, GW, PW, PA = 'get-paint', 'fill-painter', 'get-widget', 'paint-widget', \
    'put-away-widget'


def _doc(name):
    return yaml.safe_load((share_dir() / 'config' / 'problems' / f'{name}.yaml').read_text())


def _solve(doc, **options):
    result = solve(parse_problem(copy.deepcopy(doc), 'mine.yaml'), **options)
    assert result.feasible, result.reason
    return result


def _flat(steps):
    return [s['task'] for s in expand(steps) if s['kind'] == 'task']


def _blocks(steps):
    return [s for s in steps if s['kind'] == 'repeat']


def _body(block):
    return [s['task'] for s in block['repeat']['body'] if s['kind'] == 'task']


# --- Figures 5.8 and 5.9 -----------------------------------------------------------------

def test_painting_six_widgets_is_figure_5_8_condensed_into_figure_5_9():
    result = _solve(_doc('painting_six'))
    figure_5_8 = [GP, FP, GW, PW, PA] * 3 + [GW, PW, PA] * 3
    assert _flat(result.steps) == figure_5_8
    # Figure 5.8's columns: painter level and hand after each step
    painter, levels, hands = 0, [], []
    for s in expand(result.steps):
        if s['kind'] == 'task':
            painter += s.get('change', {}).get('painter', 0)
            levels.append(painter)
            hands.append(s['hand'])
    assert levels == [0, 2, 2, 1, 1, 1, 3, 3, 2, 2, 2, 4, 4, 3, 3, 3, 2, 2, 2, 1, 1, 1, 0, 0]
    assert hands[:5] == ['paint', 'empty', 'widget', 'widget', 'empty']
    # Figure 5.9: two repeat blocks, 3 times each, nothing outside them
    assert [s['kind'] for s in result.steps] == ['repeat', 'repeat']
    first, second = result.steps
    assert _body(first) == [GP, FP, GW, PW, PA] and first['repeat']['times'] == 3
    assert _body(second) == [GW, PW, PA] and second['repeat']['times'] == 3
    assert result.stats['blocks'] == 2 and result.stats['unrolled_steps'] == 24
    assert first['repeat']['iteration']['lower'] > 0
    assert second['upper'] == result.finish['upper']


def test_ten_widgets_five_cans_two_blocks_of_five():
    result = _solve(_doc('painting_ten_five_cans'))
    assert _flat(result.steps) == [GP, FP, GW, PW, PA] * 5 + [GW, PW, PA] * 5
    assert [(_body(b), b['repeat']['times']) for b in _blocks(result.steps)] == [
        ([GP, FP, GW, PW, PA], 5), ([GW, PW, PA], 5)]


def test_condensation_saves_search_and_keeps_the_schedule():
    doc = _doc('painting_ten_five_cans')
    with_loops = _solve(doc)
    unrolled = _solve(doc, loops=False)
    assert _flat(unrolled.steps) == _flat(with_loops.steps)
    assert not _blocks(unrolled.steps)
    assert unrolled.finish == with_loops.finish
    assert with_loops.stats['prefixes_expanded'] < unrolled.stats['prefixes_expanded']
    assert with_loops.stats['condensed_iterations'] > 0
    # each block ends when the step-by-step schedule does; the steady iterations match it
    ends = [s['lower'] for s in unrolled.steps if s['kind'] == 'task']
    first, second = _blocks(with_loops.steps)
    assert first['lower'] == pytest.approx(ends[24]) and second['lower'] == pytest.approx(ends[-1])
    a = [s['lower'] for s in expand(with_loops.steps) if s['kind'] == 'task']
    assert a[5:25] == pytest.approx(ends[5:25])         # after the first iteration
    assert a[25:] == pytest.approx(ends[25:])


def test_the_widget_loop_cannot_start_without_paint():
    # get-widget first is a dead end (painter empty, hand full): the search backs up
    result = _solve(_doc('painting_six'))
    assert result.stats['backtracks'] >= 1
    assert _flat(result.steps)[0] == GP


# --- Figure 5.10: unordered loops ----------------------------------------------------------

def test_unordered_workstations_repeat_only_once_the_order_settles():
    lines = []
    problem = parse_problem(_doc('unordered_workstations'))
    result = solve(problem, trace=lines.append)
    assert result.feasible
    checks = [x for x in lines if x.startswith('Loop check') or x.startswith('Loop extr')]
    # rounds 1 and 2 differ (A B C, then C B A): no piece; round 3 repeats round 1
    assert checks[0].startswith('Loop check rounds: no repeating piece')
    assert checks[1].startswith('Loop check rounds: no repeating piece')
    assert checks[2].startswith('Loop extraction (rounds)')
    rounds, current = [], []
    for name in _flat(result.steps):
        if name == 'rounds:cycle':
            rounds.append(tuple(current))
            current = []
        else:
            current.append(name)
    assert len(rounds) == 9 and all(sorted(r) == ['visit-a', 'visit-b', 'visit-c']
                                    for r in rounds)
    assert rounds[0] == ('visit-a', 'visit-b', 'visit-c')
    assert rounds[1] == ('visit-c', 'visit-b', 'visit-a')
    block = _blocks(result.steps)[0]
    assert _body(block).count('rounds:cycle') == 2 and block['repeat']['times'] >= 3


def test_a_round_is_complete_before_the_next_begins():
    # the cycle-task: no station twice before every station once (section 5.2)
    doc = _doc('unordered_workstations')
    doc['loops'][0]['repeat'] = {'times': 2}
    result = _solve(doc)
    names = [n for n in _flat(result.steps) if n != 'rounds:cycle']
    assert sorted(names[:3]) == sorted(names[3:]) == ['visit-a', 'visit-b', 'visit-c']


# --- Table 5.1 -----------------------------------------------------------------------------

def test_table_5_1_extracts_steps_1_to_6_never_5_to_6():
    lines = []
    result = solve(parse_problem(_doc('table_5_1')), trace=lines.append)
    assert result.feasible
    extractions = [x for x in lines if x.startswith('Loop extraction')]
    assert extractions, lines[-20:]
    assert all('[loop-1 loop-2]' not in x for x in extractions)
    (block,) = _blocks(result.steps)
    assert sorted(_body(block)) == ['loop-1'] * 5 + ['loop-2']
    assert block['repeat']['times'] == 3
    times = {}
    for s in expand(result.steps):
        if s['kind'] == 'task':
            times.setdefault(s['task'], []).append(s['lower'])
    assert times['loop-1'] == pytest.approx(list(range(1, 16)))
    assert times['loop-2'] == pytest.approx([5, 10, 15])


# --- the pre-processor and RPOs (section 5.2) ------------------------------------------------

def test_preprocessor_builds_rpos_and_the_cycle_rpo():
    problem = parse_problem(_doc('painting_six'))
    rpos = [p for p in problem.pos if isinstance(p, RepeatPrerequisiteObject)]
    pairs = {(p.prerequisite, p.dependent, p.lag) for p in rpos}
    assert (GP, FP, 0) in pairs and (FP, GP, 1) in pairs          # paint loop closed
    assert (GW, PW, 0) in pairs and (PW, PA, 0) in pairs and (PA, GW, 1) in pairs
    assert {t.name: t.repeat for t in problem.tasks}[GW] == (6, 6)


def test_rpo_quiescent_then_reset():
    problem = parse_problem(_doc('painting_six'))
    sda = SDA(problem.tasks, problem.pos, problem.conditionals, problem.loops)
    gp, fp = sda.index[GP], sda.index[FP]
    state = sda.initial()
    assert sda.status(state, gp) == Status.SCHEDULABLE       # cycle-RPO not in the SDA yet
    assert sda.status(state, fp) == Status.WAITING
    state, _, _ = sda.schedule(state, gp, 7.0)
    assert sda.status(state, gp) == Status.LOOPING
    assert sda.countdown(state, gp) is None                   # quiescent: waits for fill
    assert sda.countdown(state, fp)[0] == 7.0
    state, _, _ = sda.schedule(state, fp, 14.0)
    assert sda.countdown(state, gp)[0] == 14.0                # reset by fill-painter
    for k in range(2):
        state, _, _ = sda.schedule(state, gp, 20.0 + k)
        state, _, _ = sda.schedule(state, fp, 30.0 + k)
    assert sda.status(state, gp) == Status.FINISHED and sda.complete(state, fp)
    assert gp not in sda.pending(state)


def test_after_a_loop_means_after_all_of_it():
    doc = {'domain': 'places', 'start': {'place': 'a'},
           'coordinates': {'a': [0, 0], 'b': [1, 0]},
           'tasks': [{'name': 'ping', 'place': 'a', 'duration': 1,
                      'repeat': {'times': 3}},
                     {'name': 'done', 'place': 'b', 'after': ['ping']}]}
    result = _solve(doc)
    assert _flat(result.steps) == ['ping'] * 3 + ['done']


# --- problem format ------------------------------------------------------------------------

BASE = {'domain': 'places', 'start': {'place': 'a'},
        'coordinates': {'a': [0, 0], 'b': [1, 0]},
        'tasks': [{'name': 'x', 'place': 'a'}, {'name': 'y', 'place': 'b'}]}


def _with_repeat(repeat, loops=None):
    doc = copy.deepcopy(BASE)
    doc['tasks'][0]['repeat'] = repeat
    if loops is not None:
        del doc['tasks'][0]['repeat']
        doc['loops'] = loops
    return doc


@pytest.mark.parametrize('repeat, loops, entry, words', [
    ([2, 3], None, 'tasks[0] (x).repeat', 'must be a mapping'),
    ({'times': 0}, None, 'tasks[0] (x).repeat.times', '>= 1'),
    ({'times': {'min': 3, 'max': 2}}, None, 'tasks[0] (x).repeat.times', 'exceeds'),
    ({'times': {'min': 1}}, None, 'tasks[0] (x).repeat.times', 'min and max'),
    ({'times': 2, 'often': 1}, None, 'tasks[0] (x).repeat.often', 'unknown key'),
    ({}, None, 'tasks[0] (x).repeat', 'iteration bounds'),
    ({'times': 2, 'when': {'every': 3}}, None, 'tasks[0] (x).repeat.when', 'change'),
    ({'times': 2, 'when': {'change': {'property': 'time', 'by': -1}}}, None,
     'tasks[0] (x).repeat.when.change.by', '> 0'),
    ({'times': 2, 'when': {'change': {'property': 'place', 'by': 1}}}, None,
     'tasks[0] (x).repeat.when.change.property', 'cannot space'),
    ({'times': 2, 'until': 'dark'}, None, 'tasks[0] (x).repeat.until', 'event'),
    ({'times': 2, 'contingency': 'y'}, None, 'tasks[0] (x).repeat.contingency',
     'run-time event'),
    ({'times': {'min': 1, 'max': 2}, 'until': {'event': 'e'}, 'contingency': 'zz'}, None,
     'loops (x).repeat.contingency', 'task of its own'),
    ({'while': {'loop': 'nothing'}}, None, 'loops (x).repeat.while', 'unknown loop'),
    ({'while': {'loop': 'x'}}, None, 'tasks[0] (x).repeat.while', 'itself'),
    ({'times': 2, 'from': 3}, None, 'tasks[0] (x).repeat.from', 'spacing'),
    (None, [{'name': 'g', 'tasks': ['x', 'nope'], 'repeat': {'times': 2}}],
     'loops[0] (g).tasks', 'unknown task'),
    (None, [{'name': 'g', 'tasks': ['x'], 'ordered': 'yes', 'repeat': {'times': 2}}],
     'loops[0] (g).ordered', 'true or false'),
    (None, [{'name': 'g', 'tasks': ['x', 'y']}], 'loops[0] (g).repeat', 'missing'),
    (None, [{'name': 'g', 'tasks': ['x'], 'repeat': {'times': 2}},
            {'name': 'h', 'tasks': ['x'], 'repeat': {'times': 2}}],
     'loops (h)', 'already in loop g'),
])
def test_repeat_mistakes_name_the_entry(repeat, loops, entry, words):
    doc = _with_repeat(repeat, loops)
    with pytest.raises(ProblemError) as err:
        parse_problem(doc, 'mine.yaml')
    assert err.value.entry == entry, str(err.value)
    assert words in err.value.reason
    assert str(err.value).startswith(f'mine.yaml: {entry}: ')


def test_run_time_loop_bounds_and_contingency():
    doc = copy.deepcopy(BASE)
    doc['tasks'] = [{'name': 'look', 'place': 'a', 'duration': 1,
                     'repeat': {'times': {'min': 2, 'max': 4}, 'until': {'event': 'seen'},
                                'contingency': 'give-up'}},
                    {'name': 'give-up', 'place': 'b'},
                    {'name': 'go-on', 'place': 'a', 'after': ['look']}]
    result = _solve(doc)
    blocks = _blocks(result.steps)
    assert blocks, result.steps
    rep = blocks[-1]['repeat']
    assert rep['until'] == {'event': 'seen'}
    assert rep['contingency'][-1]['task'] == 'give-up'
    assert 'give-up' not in _flat(result.steps)        # not in the main sequence
    times = [b['repeat']['times'] for b in blocks]
    total_max = sum(t if isinstance(t, int) else t['max'] for t in times)
    total_min = sum(t if isinstance(t, int) else t['min'] for t in times)
    assert (total_min, total_max) == (2, 4)
    last = result.steps[-1]
    assert last['task'] == 'go-on' and last['lower'] < last['upper']   # after 2 .. 4 looks


def test_condensation_stops_at_the_next_interesting_time():
    # a 40-ping loop and a call at b that may start at 30 and must be done by 35: the block
    # ends at the delay-delay point (27 = 30 less the 3 s walk), the call is done in its
    # window, and the pings go on in a second block
    doc = {'domain': 'places', 'start': {'place': 'a'},
           'coordinates': {'a': [0, 0], 'b': [3, 0]},
           'tasks': [{'name': 'ping', 'place': 'a', 'duration': 1, 'repeat': {'times': 40}},
                     {'name': 'call', 'place': 'b', 'duration': 1, 'may_start': 30,
                      'deadline': 35}]}
    lines = []
    result = solve(parse_problem(doc), trace=lines.append)
    assert result.feasible
    assert any('interesting time 27' in x for x in lines)
    kinds = [s['kind'] for s in result.steps if s['kind'] != 'transition']
    assert kinds == ['repeat', 'task', 'repeat']
    first, call, second = [s for s in result.steps if s['kind'] != 'transition']
    assert first['repeat']['times'] + second['repeat']['times'] == 40
    assert first['lower'] == 27 and call['task'] == 'call'
    assert 30 <= call['start'] and call['lower'] <= 35
    assert first['safe'] == 31                       # the call's deadline, propagated back
