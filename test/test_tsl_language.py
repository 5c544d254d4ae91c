"""TSL (seed 2.7): the figures parse and print back, every clause, every parser error."""

from pathlib import Path

import pytest

from bumpers_ros.tsl import (After, Contingency, load_specs, parse_spec, parse_specs,
                             print_spec, print_specs, Prog, Repeat, Step, Times, TSLError,
                             When, While)

ROOT = Path(__file__).resolve().parents[1]
FIGURES = sorted((ROOT / 'config' / 'tsl').glob('*.yaml'))


@pytest.mark.parametrize('path', FIGURES, ids=lambda p: p.name)
def test_every_tsl_file_parses_and_prints_back_equivalently(path):
    specs = load_specs(path)
    assert specs
    for spec in specs:
        again = parse_spec(print_spec(spec), 'printed')
        assert again == spec
        assert print_spec(again) == print_spec(spec)
    assert parse_specs(print_specs(specs)) == specs


def test_figure_2_15_stop_near_wall_has_its_clauses():
    spec = load_specs(ROOT / 'config/tsl/fig_2_15_stop_near_wall.yaml')[0]
    assert (spec.index, spec.name) == ('landmark-stop', 'stop-near-wall')
    assert spec.parameters == ['obs_direction', 'min_stop', 'max_stop']
    assert spec.monitors['dist_to_wall'].text == 'SONAR(obs_direction)'
    assert [(r.resource, r.time) for r in spec.resources] == [
        ('sensor', 'discontinuous'), ('position', 'overall'), ('drive', 'discontinuous'),
        ('drive', 'end')]
    assert spec.resources[1].state == '*varied*'
    (loop,) = spec.schema
    assert isinstance(loop, Repeat) and loop.key == 'r1'
    kinds = [type(p) for p in loop.parts]
    assert kinds == [When, Step, While, After]
    assert loop.parts[0].change[0] == 'position'
    assert loop.parts[0].change[1].evaluate({'max_stop': 1.0, 'min_stop': 0.7}) == \
        pytest.approx(0.3)
    assert spec.constraints[0].kind == 'state_requirement'


def test_figure_2_23_has_two_loops_linked_by_make_finished():
    spec = load_specs(ROOT / 'config/tsl/fig_2_23_traverse_2f.yaml')[0]
    assert (spec.index, spec.name) == ('traverse-1f-to-3f-region', 'end-1f-perpendicular-wall')
    assert [s.key for s in spec.schema] == ['r11', 'r12']
    kinds = [c.kind for c in spec.constraints]
    assert kinds.count('state_requirement') == 4
    for k in ('true', 'may_start', 'if_scheduled', 'deadline'):
        assert k in kinds
    cond = next(c for c in spec.constraints if c.kind == 'if_scheduled')
    assert cond.fields['then'].kind == 'make_finished'
    assert cond.fields['then'].fields['make_finished'] == ['r11']
    assert 'lateral_drift' in spec.relations
    assert spec.utility is not None
    assert spec.utility.evaluate({'time': 0.0, 'dl': 100.0}) == 50


def test_figures_2_19_to_2_21_conditionals_prog_and_utility():
    telegram = load_specs(ROOT / 'config/tsl/fig_2_19_make_evaporate.yaml')[0]
    assert [c.fields['then'].kind for c in telegram.constraints] == ['make_evaporate'] * 2
    jump = load_specs(ROOT / 'config/tsl/fig_2_20_parachute.yaml')[0]
    c = jump.constraints[0]
    assert c.kind == 'if_not_scheduled' and c.fields['then'].kind == 'deadline'
    assert c.fields['then'].fields['after'] == 'jump-from-plane'
    book = load_specs(ROOT / 'config/tsl/fig_2_21_hammer_and_read.yaml')[0]
    assert isinstance(book.schema[0], Prog)
    keys = [s.key for s in book.schema[0].body]
    assert keys == ['go-to-basement', 'hammer-nail', 'go-upstairs']
    u = book.utility
    env = {'comfy_quotient': 0.8, 'schedule': [], 'time': 0.0}
    up = u.evaluate({**env, 'world': {'place': 'upstairs'}, 'step': 'read-book'})
    down = u.evaluate({**env, 'world': {'place': 'basement'}, 'step': 'read-book'})
    other = u.evaluate({**env, 'world': {'place': 'upstairs'}, 'step': 'hammer-nail'})
    assert up == 90 and down == pytest.approx(10) and other == 50
    assert all(0 <= v <= 100 for v in (up, down, other))


def test_figure_1_10_three_plans_and_a_contingency():
    spec = load_specs(ROOT / 'config/tsl/fig_1_10_second_left.yaml')[0]
    assert [s.key for s in spec.schema] == ['follow-wall', 'spot-corridor', 'turn']
    spot = spec.schema[1]
    assert isinstance(spot.clauses(Contingency)[0], Contingency)
    assert spot.clauses(While)[0].condition.text == 'corridors_seen < landmark_n'


SPEC = """
index: demo
name: demo-spec
parameters: [a, b]
declarations: {c: a + b}
monitors: {m: SONAR(a)}
constraints:
  - {precedes: [s1, s2]}
  - {follows: [s2, s1]}
  - {true: a > 0}
  - {deadline: s1, at: 10}
  - {deadline: s2, within: 3, after: s1}
  - {may_start: s1, at: 1}
  - {may_start: s2, delay: c, after: s1}
  - {state_requirement: s1, test: STATE('sensor') == a}
  - {tt: s1, fact: STATE('drive') == 'on'}
  - {if_scheduled: s1, then: {if_not_scheduled: s2, then: {may_start: s2, delay: 1, after: s1}}}
  - {if_scheduled: s1, then: {make_evaporate: [s2]}}
  - {if_scheduled: loop, then: {make_finished: [s1]}}
  - if_scheduled: s1
    then: {so_restriction: position, action: {behavior: "'B' not in route"},
           release: {rel_time: 1000}}
  - {so_restriction: drive, action: {filter: "'off'"}, release: {task: s2}}
resources:
  - [sensor, a, continuous]
  - [drive, "'on'", start]
  - [position, '*varied*', overall]
relations: {lateral_drift: lateral_drift / drive_speed}
schema:
  - {step: s1, action: do_it(a), do: {op: look, angle: a}}
  - prog: p
    body:
      - {step: s2, duration: b}
  - repeat: loop
    parts:
      - times: [2, b]
      - step: l1
      - while: m > c
      - when: a > 0
      - step: l2
      - times: 3
utility: 50 + a
"""


def test_every_clause_and_constraint_kind_round_trips():
    text = SPEC.replace('      - times: 3\n', '')
    spec = parse_spec(text, 'demo.yaml')
    kinds = [c.kind for c in spec.constraints]
    for k in ('precedes', 'follows', 'true', 'deadline', 'may_start', 'state_requirement', 'tt',
              'if_scheduled', 'so_restriction'):
        assert k in kinds
    loop = spec.schema[2]
    assert [type(p) for p in loop.parts] == [Times, Step, While, When, Step]
    assert isinstance(loop.parts[0].n, tuple)
    assert parse_spec(print_spec(spec)) == spec


def error(text: str) -> TSLError:
    with pytest.raises(TSLError) as exc:
        parse_spec(text, 'bad.yaml')
    return exc.value


def test_a_repeat_gets_times_once():
    e = error(SPEC)
    assert 'TIMES given twice' in str(e)


def test_unknown_clause_names_file_line_and_clause():
    e = error(SPEC.replace('monitors:', 'with-monitors:'))
    assert e.source == 'bad.yaml' and e.line == 6 and e.clause == 'with-monitors'
    assert str(e).startswith('bad.yaml:6: with-monitors: unknown clause')


def test_a_step_key_used_twice_is_refused_with_both_lines():
    text = SPEC.replace('      - {step: s2, duration: b}', '      - {step: s1, duration: b}')
    e = error(text.replace('      - times: 3\n', ''))
    assert "step key 's1' is used twice (first at line 30)" in str(e)
    assert e.line == 33


def test_a_constraint_naming_an_unknown_step_is_refused():
    base = SPEC.replace('      - times: 3\n', '')
    e = error(base.replace('{precedes: [s1, s2]}', '{precedes: [s1, s9]}'))
    assert e.line == 8 and "names unknown step 's9'" in str(e)
    e = error(base.replace('release: {task: s2}', 'release: {task: nope}'))
    assert "unknown step 'nope'" in str(e)


def test_a_parameter_never_given_is_refused():
    base = SPEC.replace('      - times: 3\n', '')
    e = error(base.replace('declarations: {c: a + b}', 'declarations: {c: a + z}'))
    assert e.line == 5 and e.clause == 'demo-spec.declarations.c'
    assert "'z' is not a parameter" in str(e)
    e = error(base.replace('do: {op: look, angle: a}', 'do: {op: look, angle: q}'))
    assert "'q' is not a parameter" in str(e) and 'do.angle' in e.clause


@pytest.mark.parametrize('change, reason', [
    ('{deadline: s1}', 'either at:'),
    ('{deadline: s1, at: 1, within: 2, after: s2}', 'either at:'),
    ('{may_start: s1, delay: 2}', 'needs after:'),
    ('{make_finished: [s1]}', 'under if_scheduled'),
    ('{precedes: [s1]}', 'at least two'),
    ('{state_requirement: s1}', "missing field 'test'"),
    ('{bogus: s1}', 'exactly one kind'),
    ('{precedes: [s1, s2], deadline: s1}', 'exactly one kind'),
    ("{deadline: s1, at: 'import os'}", 'syntax error'),
    ('{so_restriction: p, action: {banana: 1}, release: {task: s1}}', 'filter'),
    ('{if_scheduled: s1, then: [x]}', 'one constraint mapping'),
    ('{may_start: s2, delay: 1, after: s1, from: middle}', 'start or end'),
])
def test_malformed_constraints_are_refused(change, reason):
    text = SPEC.replace('      - times: 3\n', '').replace('{precedes: [s1, s2]}', change)
    e = error(text)
    assert reason in str(e) and e.line == 8


@pytest.mark.parametrize('old, new, reason', [
    ('  - [sensor, a, continuous]', '  - [sensor, a, sometimes]', "time 'sometimes'"),
    ('  - [sensor, a, continuous]', '  - [sensor, a]', '[resource, state, time]'),
    ('  - [drive, "\'on\'", start]', '  - [drive, on, start]', 'YAML boolean'),
    ('index: demo\n', '', 'index: required clause is missing'),
    ('  - {step: s1, action: do_it(a), do: {op: look, angle: a}}',
     '  - {step: s1, bogus: 1}', "unknown field 'bogus'"),
    ('  - {step: s1, action: do_it(a), do: {op: look, angle: a}}',
     '  - {step: s1, action: do_it(a), do: {angle: a}}', 'with an op name'),
    ('      - step: l1\n', '      - {when: {change: [position]}}\n',
     'change is [resource, amount]'),
    ('utility: 50 + a', 'utility: 50 + nowhere(a)', 'nowhere() is not a known function'),
    ('parameters: [a, b]', 'parameters: [a, a]', "'a' is listed twice"),
    ('name: demo-spec', 'name: demo-spec\nname: again', 'key used twice'),
])
def test_malformed_clauses_are_refused(old, new, reason):
    text = SPEC.replace('      - times: 3\n', '')
    assert old in text
    e = error(text.replace(old, new))
    assert reason in str(e)
    assert e.line > 0 or 'required' in reason


def test_yaml_errors_and_file_errors_name_the_file():
    e = error('index: [unclosed\n')
    assert e.clause == 'yaml' and e.source == 'bad.yaml'
    with pytest.raises(TSLError, match='cannot read'):
        load_specs('/nonexistent/spec.yaml')
    with pytest.raises(TSLError, match='names two specifications'):
        parse_specs('specs:\n  - {index: a, name: x, schema: [{step: s}]}\n'
                    '  - {index: a, name: x, schema: [{step: t}]}\n')
