"""The robot program: instruction set, Figure 1.14 printer, compiler from the itinerary."""

import math

import pytest

from bumpers_ros.interpret import compile_schedule, CompileError
from bumpers_ros.interpret.program import Instruction, Loop, print_program, ProgramError

FAST, MEDIUM = 0.3048, 0.12192
ROUTE = {'segments': [{'index': 0, 'feedback': 'follow_wall', 'start': 0.0,
                       'length': [17.0, 20.0], 'entry': {'x': 3.0, 'y': 1.0, 'yaw': 0.0},
                       'exit': {'x': 22.0, 'y': 1.0, 'yaw': 0.0}}],
         'start': {'x': 3.0, 'y': 1.0, 'yaw': 0.0}, 'goal': {'x': 24.0, 'y': 9.0}}


def schedule(steps):
    return {'schema': 'bumpers/schedule/1', 'goal_id': 'g', 'steps': steps, 'route': ROUTE}


def hallway():
    """Figure 1.14's shape: look right and correct, then look left until the corridor."""
    return schedule([
        {'kind': 'transition', 'segment': 0, 'head': -math.pi / 4, '?drive-speed': FAST},
        {'kind': 'repeat', 'lower': 40, 'safe': 50, 'upper': 60, 'repeat': {
            'times': {'min': 20, 'max': 30}, 'every': {'property': 'position', 'by': 1.2},
            'until': {'event': 'position', 'at': 18.0},
            'body': [{'kind': 'task', 'do': {'op': 'measure-distance'}},
                     {'kind': 'task', 'do': {'op': 'make-steering-correction'}}]}},
        {'kind': 'transition', 'segment': 0, 'head': math.pi / 2, '?drive-speed': MEDIUM},
        {'kind': 'repeat', 'lower': 60, 'safe': 80, 'upper': 100, 'repeat': {
            'times': {'min': 0, 'max': 40},
            'until': {'event': 'opening', 'side': 'left', 'n': 2, 'window': [20.3, 23.3]},
            'body': [{'kind': 'task', 'do': {'op': 'look', 'side': 'left'}},
                     {'kind': 'task', 'do': {'op': 'wait', 'seconds': 4}}],
            'contingency': [{'kind': 'task', 'do': {'op': 'stop'}}]}},
        {'kind': 'task', 'do': {'op': 'turn', 'angle': math.pi / 2}, 'lower': 70,
         'safe': 90, 'upper': 110}])


def test_the_printer_writes_figure_1_14s_notation():
    prog = compile_schedule(hallway())
    text = prog.text()
    for line in ('(set robot-head -45)', '(set robot-speed 1.0fps)', '(set drive on)',
                 '(measure-distance)', '(make-steering-correction)', '(set robot-head +90)',
                 '(set robot-speed 0.4fps)', '(wait 4 seconds)', '(turn left 90)',
                 'UNTIL (at corridor left 2 66.6..76.4ft)', 'OTHERWISE', '(set drive off)'):
        assert line in text, (line, text)
    assert text.count('(LOOP') == 2 and ';;; 20..30 times' in text
    assert prog.finish['upper'] == 110 and prog.count() > 10


def test_loops_keep_their_bounds_events_spacing_and_contingency():
    prog = compile_schedule(hallway())
    loops = [x for x in prog.body if isinstance(x, Loop)]
    assert loops[0].times == (20, 30) and loops[0].every == 1.2
    assert loops[0].until == {'event': 'position', 'at': 18.0}
    assert loops[1].until['event'] == 'opening' and loops[1].until['n'] == 2
    assert [i.op for i in loops[1].contingency] == ['stop']
    assert loops[1].upper == 100
    # transitions became exactly the state changes they stand for
    ops = [x.op for x in prog.body if isinstance(x, Instruction)]
    assert ops[:4] == ['follow', 'set_head', 'set_speed', 'set_drive']


def test_the_instantiators_ops_and_the_reference_actions_compile():
    steps = [
        {'kind': 'task', 'head': -0.7854, 'do': {'op': 'wall-check', 'side': 'right',
                                                 'angle': -0.7854, 'distance': 0.94}},
        {'kind': 'task', 'head': 1.5708, 'do': {'op': 'look', 'side': 'left',
                                                'purpose': 'opening'}},
        {'kind': 'task', 'do': {'op': 'orient', 'side': 'right', 'angles': [-1.2, -0.6]}},
        {'kind': 'task', 'do': {'op': 'course', 'yaw': 0.0, 'distance': 2.0}},
        {'kind': 'task', 'do': {'op': 'stop-near-wall', 'angle': 0.0, 'min': 0.8,
                                'max': 1.0}},
        {'kind': 'task', 'head': -1.5708, 'do': {'action': 'follow_wall', 'side': 'right'}},
        {'kind': 'task', 'do': {'action': 'stop', 'reason': 'past the corridor'}},
        {'kind': 'task', 'do': {'op': 'goal', 'x': 1.0, 'y': 2.0, 'tolerance': 0.3}},
    ]
    prog = compile_schedule(schedule(steps))
    got = [(i.op, i.args) for i in prog.body if i.op not in ('set_head',)]
    assert got[0] == ('measure_distance', {'head': -0.7854})
    assert got[1] == ('steering_correction', {})
    assert got[2] == ('measure_distance', {'head': 1.5708})
    assert [a['head'] for op, a in got[3:5]] == [-1.2, -0.6]
    assert got[5] == ('wait', {'distance': 2.0, 'course': True})
    assert got[6] == ('stop_near_wall', {'distance': 1.0, 'head': 0.0})
    assert got[7] == ('measure_distance', {'head': -1.5708})
    assert got[9][0] == 'stop' and got[10] == ('goal', {'tolerance': 0.3})


@pytest.mark.parametrize('step, where, why', [
    ({'kind': 'task', 'do': {'op': 'fly'}}, 'steps[0].do', 'unknown op'),
    ({'kind': 'task', 'task': 'x'}, 'steps[0]', 'no do: mapping'),
    ({'kind': 'task', 'do': {'op': 'wait', 'seconds': 1, 'distance': 2}}, 'steps[0].do',
     'exactly one'),
    ({'kind': 'task', 'do': {'op': 'set_speed'}}, 'steps[0].do', 'needs speed'),
    ({'kind': 'task', 'do': {'op': 'set_head', 'angle': float('nan')}}, 'steps[0].do',
     'not finite'),
    ({'kind': 'repeat', 'repeat': {'body': [{'kind': 'task', 'do': {'op': 'stop'}}]}},
     'steps[0].repeat', 'times.max or an until'),
    ({'kind': 'repeat', 'repeat': {'times': 3, 'until': {'event': 'teleport'},
                                   'body': [{'kind': 'task', 'do': {'op': 'stop'}}]}},
     'steps[0].repeat.until', 'event must be'),
    ({'kind': 'repeat', 'repeat': {'times': {'min': 5, 'max': 2},
                                   'body': [{'kind': 'task', 'do': {'op': 'stop'}}]}},
     'steps[0].repeat.times', 'min <= max'),
    ({'kind': 'transition', '?drive-speed': -1.0}, 'steps[0].?drive-speed', 'speed'),
    ({'kind': 'dance'}, 'steps[0].kind', 'not task'),
])
def test_a_bad_itinerary_is_refused_naming_the_step_and_the_reason(step, where, why):
    with pytest.raises(CompileError) as err:
        compile_schedule(schedule([step]))
    assert err.value.entry.startswith(where) and why in str(err.value), str(err.value)


def test_a_schedule_without_route_or_steps_or_feasibility_is_refused():
    with pytest.raises(CompileError, match='route'):
        compile_schedule({'steps': [{'kind': 'task', 'do': {'op': 'stop'}}]})
    with pytest.raises(CompileError, match='non-empty'):
        compile_schedule(schedule([]))
    with pytest.raises(CompileError, match='infeasible: deadline'):
        compile_schedule(dict(schedule([{'kind': 'task', 'do': {'op': 'stop'}}]),
                              feasible=False, reason='deadline'))


def test_instruction_checks_and_loop_printing():
    with pytest.raises(ProgramError, match='takes no colour'):
        Instruction('stop', {'colour': 1}).check('x')
    text = print_program([Loop([Instruction('measure_distance')],
                               {'event': 'far_wall', 'distance': 1.0}, (0, 5))])
    assert text.splitlines()[0].startswith('(LOOP') and 'UNTIL (sees far-wall 3.3ft)' in text
