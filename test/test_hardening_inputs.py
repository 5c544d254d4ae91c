"""Issue 7 (hardening), the plain-Python half: each test reproduces a failure a fuzzer found."""

import json
import math
from pathlib import Path
import subprocess
import sys
from types import SimpleNamespace

import pytest

from bumpers_ros import paths
from bumpers_ros.payload import decode, PayloadError
from bumpers_ros.schedule.problem import parse_problem, parse_text, ProblemError
from bumpers_ros.world.map import load_map, Pose2D
from bumpers_ros.world.robot import load_robot

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / 'config' / 'problems'
ERRANDS = {'domain': 'places', 'name': 'errands', 'start': {'place': 'home'},
           'coordinates': {'home': [0, 0], 'bank': [3, 4], 'shop': [6, 0]},
           'tasks': [{'name': 'bank', 'duration': 1}, {'name': 'shop', 'duration': 1}]}


def _with(**changes):
    return {**json.loads(json.dumps(ERRANDS)), **changes}


def _refused(doc, source='p.yaml') -> ProblemError:
    with pytest.raises(ProblemError) as info:
        parse_problem(doc, source)
    return info.value


# --- item 1: a finite but huge steering target ----------------------------------------------

def test_steering_target_of_1e308_is_clamped_to_the_stops():
    from bumpers_ros.sim.errors import SteeringStepper
    from bumpers_ros.sim.model import robot_model
    model = robot_model(load_robot(paths.config_path('robot.yaml')))
    wheel = SteeringStepper(model)
    wheel.command(1e308)                 # was OverflowError: cannot convert float infinity
    assert wheel.target == 0 and wheel.homing          # the left stop: homes the wheel
    wheel.command(-1e308)
    assert wheel.target == 2 * model.steer_max_steps


# --- item 2: huge quaternions, non-finite numbers in events ----------------------------------

def test_yaw_of_a_huge_quaternion_is_its_yaw_and_a_zero_one_is_nan():
    from bumpers_ros.nodes.common import yaw_of
    q = SimpleNamespace(x=1e200, y=-1e200, z=1e200, w=1e200)
    yaw = yaw_of(q)
    assert math.isfinite(yaw)
    unit = SimpleNamespace(x=0.5, y=-0.5, z=0.5, w=0.5)
    assert yaw == pytest.approx(yaw_of(unit))
    assert math.isnan(yaw_of(SimpleNamespace(x=0.0, y=0.0, z=0.0, w=0.0)))


def test_an_event_with_nan_or_infinity_still_encodes():
    from bumpers_ros.nodes.common import event_payload
    text = event_payload('simulator', 'info', 'placed', 'x', pose=[1.0, math.nan, math.inf])
    doc = decode(text, 'bumpers/event/1')
    assert doc['pose'] == [1.0, None, None]


# --- item 3: unbounded nesting ----------------------------------------------------------------

def test_deep_nesting_is_a_payload_error_not_a_recursion_error():
    with pytest.raises(PayloadError, match='nested deeper'):
        decode('[' * 100000, 'bumpers/plans/1')
    deep = '{"schema": "bumpers/plans/1", "x": ' + '[' * 200 + ']' * 200 + '}'
    with pytest.raises(PayloadError, match='nested deeper than 64'):
        decode(deep, 'bumpers/plans/1')


# --- item 4: placement must test the true map -------------------------------------------------

@pytest.mark.parametrize('map_name, pose, words', [
    ('second_left.yaml', (1e300, 1e300, 0.0), 'outside the map bounds'),
    ('second_left.yaml', (15.0, 8.0, 0.0), 'outside the building'),      # between corridors
    ('second_left.yaml', (-5.0, 1.0, 0.0), 'outside the map bounds'),
    ('gymnasium.yaml', (12.0, 8.0, 0.0), 'inside obstacle table'),
    ('second_left.yaml', (5.0, 0.1, 0.0), 'closer than its radius'),
])
def test_placement_outside_the_free_space_is_refused(map_name, pose, words):
    from bumpers_ros.sim.simulation import Simulation
    world = load_map(paths.map_path(map_name))
    table = [w for w in world.walls if w.closed]
    if map_name == 'gymnasium.yaml':     # the table's centre, whatever the file says
        c = table[0].geometry.centroid
        pose = (c.x, c.y, 0.0)
    with Simulation(world, load_robot(paths.config_path('robot.yaml')), seed=1) as sim:
        before = sim.truth().pose
        assert not sim.place(Pose2D(*pose))             # was placed
        assert sim.truth().pose == before
        reason = sim.place_error(Pose2D(*pose))
        assert reason is not None and words in reason, reason
        assert sim.place(Pose2D(5.0, 1.5, 0.3)) or map_name != 'second_left.yaml'


def test_start_parameter_outside_the_building_is_a_startup_error():
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.world.map import MapError
    world = load_map(paths.map_path('second_left.yaml'))
    with pytest.raises(MapError, match='outside the building'):
        Simulation(world, load_robot(paths.config_path('robot.yaml')), start='15,8,0')


# --- item 6: JSON text is JSON ----------------------------------------------------------------

def test_json_problem_text_keeps_its_numbers():
    from bumpers_ros.schedule.problem import read_document
    doc = _with(tasks=[{'name': 'bank', 'duration': 1e-05}, {'name': 'shop', 'duration': 1e16}])
    problem = parse_text(json.dumps(doc), 'p.json')       # was refused: '1e-05' a string
    assert problem.tasks[0].duration.lower == 1e-05 and problem.tasks[1].duration.lower == 1e16
    assert read_document('{domain: places}') == {'domain': 'places'}    # YAML flow still works
    with pytest.raises(ProblemError, match='line 1: not valid JSON'):
        read_document('{"domain": ')


# --- item 10: every bad entry is a ProblemError naming it ------------------------------------

@pytest.mark.parametrize('options, entry, words', [
    ({'strategy': 'foo'}, 'options.strategy', "'depth' or 'best'"),
    ({'weights': {'bogus': 1}}, "options.weights.'bogus'", 'unknown weight'),
    ({'weights': {'rtt': 'x'}}, 'options.weights.rtt', 'finite number'),
    ({'optimize_expansions': 1e8}, 'options.optimize_expansions', '1..10000000'),
    ({'max_expansions': '10'}, 'options.max_expansions', 'whole number'),
    ({'improve': 'yes'}, 'options.improve', 'true or false'),
])
def test_bad_options_are_refused_naming_the_key(options, entry, words):
    err = _refused(_with(options=options))
    assert err.entry == entry and words in err.reason, str(err)
    from bumpers_ros.schedule.problem import check_options
    checked = check_options({'front': 4, 'weights': {'rtt': 5}})
    assert checked == {'front': 4, 'weights': {'rtt': 5.0}}


def test_a_reversed_window_beside_a_valid_one_is_refused():
    err = _refused(_with(tasks=[{'name': 'bank', 'windows': [[0, 0.5], [20, 5]]},
                                {'name': 'shop'}]))
    assert err.entry == 'tasks[0] (bank).windows' and 'ends before it starts' in err.reason


@pytest.mark.parametrize('constraint, entry', [
    ({'may_start': 'shop', 'after': 'bank', 'delay': -5}, 'constraints[0].delay'),
    ({'bounded': ['bank', 'shop'], 'delay': -1, 'within': 5}, 'constraints[0].delay'),
    ({'disjunctive': ['bank', 'shop'], 'gap': -2}, 'constraints[0].gap'),
    ({'deadline': 'shop', 'after': 'bank', 'within': -3}, 'constraints[0].within'),
])
def test_a_negative_delay_is_refused(constraint, entry):
    err = _refused(_with(constraints=[constraint]))
    assert err.entry == entry and 'must be >= 0' in err.reason


def test_duplicate_keys_are_refused_in_yaml_and_json():
    with pytest.raises(ProblemError, match="line 3: .*key 'name' is given twice"):
        parse_text('domain: places\nname: a\nname: b\n', 'p.yaml')
    with pytest.raises(ProblemError, match="key 'name' is given twice"):
        parse_text('{"domain": "places", "name": "a", "name": "b"}', 'p.json')


def test_deep_nesting_and_huge_numbers_are_problem_errors():
    for text in ('[' * 100000, 'a: ' + '[' * 5000 + ']' * 5000, '{"a": ' + '[' * 5000 +
                 ']' * 5000 + '}', 'x: ' + '1' * 5000):
        with pytest.raises(ProblemError, match='p.yaml: (document|line 1): '):
            parse_text(text, 'p.yaml')
    err = _refused(_with(coordinates={'home': [10 ** 400, 0], 'bank': [3, 4], 'shop': [6, 0]}))
    assert 'too large' in err.reason


def _cli(*args):
    return subprocess.run([sys.executable, '-m', 'bumpers_ros.schedule.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


def test_cli_exits_2_for_bad_options_binary_files_and_depth(tmp_path):
    cases = {'strategy.yaml': 'options: {strategy: foo}', 'weights.yaml': 'options: '
             '{weights: {bogus: 1}}', 'delay.yaml': 'constraints: [{may_start: shop, after: '
             'bank, delay: -5}]'}
    base = ('domain: places\nstart: {place: home}\ncoordinates: {home: [0, 0], bank: [3, 4], '
            'shop: [6, 0]}\ntasks: [{name: bank}, {name: shop}]\n')
    for name, line in cases.items():
        (tmp_path / name).write_text(base + line + '\n')
    (tmp_path / 'binary.yaml').write_bytes(b'\xff\xfe\x00domain')
    (tmp_path / 'deep.yaml').write_text('[' * 5000 + ']' * 5000)
    expected = {'strategy.yaml': 'options.strategy:', 'weights.yaml': 'options.weights.',
                'delay.yaml': 'constraints[0].delay: must be >= 0',
                'binary.yaml': 'file: not UTF-8 text', 'deep.yaml': 'document: nested deeper'}
    for name, words in expected.items():
        out = _cli(str(tmp_path / name))
        assert out.returncode == 2, (name, out.stderr)
        assert f'{tmp_path / name}: {words}' in out.stderr, out.stderr
        assert 'Traceback' not in out.stderr


def test_cli_internal_error_exits_3_in_one_line(monkeypatch, capsys):
    from bumpers_ros.schedule import cli

    def broken(*args, **kwargs):
        raise ZeroDivisionError('a bug')
    monkeypatch.setattr(cli, 'solve', broken)
    assert cli.main([str(PROBLEMS / 'forbin_factory.yaml')]) == 3
    err = capsys.readouterr().err
    assert err.strip() == 'schedule: internal error: ZeroDivisionError: a bug'


# --- item 15: echoed input is bounded --------------------------------------------------------

def test_events_echo_at_most_a_few_hundred_characters_of_input():
    from bumpers_ros.nodes.common import event_payload
    from bumpers_ros.nodes.simulator import parse_command
    from bumpers_ros.payload import clip, MAX_ECHO
    huge = 'j' * 10_000_000
    msg = SimpleNamespace(name=[huge, 'x'], position=[], velocity=[])
    with pytest.raises(ValueError) as info:
        parse_command(msg, 0.6)
    text = event_payload('simulator', 'error', 'malformed_command', str(info.value),
                         names=list(msg.name), nested={'k': [huge] * 100})
    assert len(text) < 20 * MAX_ECHO * 3, len(text)
    assert clip('a' * 1000).endswith('...(+700 chars)')
    assert len(clip(list(range(1000)))) == 21


# --- item 9: REP 117 sonar --------------------------------------------------------------------

def test_no_echo_is_inf_and_an_echo_at_max_range_is_an_echo():
    from bumpers_ros.nodes.simulator import sonar_range
    from bumpers_ros.sim.simulation import SonarReading
    none = SonarReading(0.0, 2.57, 'none', 2.57, 0.5, 0.0)
    wall = SonarReading(0.0, 2.57, 'wall', 2.57, 0.5, 0.0, 2.6, 'w:0')
    assert sonar_range(none) == math.inf
    assert sonar_range(wall) == 2.57


# --- item 16: the launch file starts exactly the installed nodes -----------------------------

def _launch_module():
    import importlib.util
    spec = importlib.util.spec_from_file_location('bumpers_launch',
                                                  ROOT / 'launch' / 'bumpers.launch.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)              # no `launch` import at module level
    return module


def _fake_exes(tmp_path, names):
    for name in names:
        exe = tmp_path / name
        exe.write_text('#!/bin/sh\n')
        exe.chmod(0o755)


def test_launch_selects_the_installed_nodes_in_pipeline_order(tmp_path):
    module = _launch_module()
    _fake_exes(tmp_path, ['task_scheduler', 'simulator', 'route_planner', 'schedule'])
    assert module.launched_nodes(tmp_path) == ['simulator', 'route_planner', 'task_scheduler']
    _fake_exes(tmp_path, ['plan_instantiator', 'robot_interpreter'])
    assert module.launched_nodes(tmp_path) == ['simulator', 'route_planner',
                                               'plan_instantiator', 'task_scheduler',
                                               'robot_interpreter']


def test_launch_description_has_one_node_per_installed_executable(tmp_path, monkeypatch):
    """Run generate_launch_description against stand-ins of launch and launch_ros."""
    made = []

    class Recorder:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs
            made.append(self)

    fake = {}
    for name, attrs in {'launch': ['LaunchDescription'],
                        'launch.actions': ['DeclareLaunchArgument', 'Shutdown'],
                        'launch.conditions': ['IfCondition'],
                        'launch.substitutions': ['LaunchConfiguration', 'PythonExpression'],
                        'launch_ros.actions': ['Node'], 'launch_ros': []}.items():
        mod = SimpleNamespace(**{a: type(a, (Recorder,), {}) for a in attrs})
        fake[name] = mod
    for name, mod in fake.items():
        monkeypatch.setitem(sys.modules, name, mod)
    module = _launch_module()
    _fake_exes(tmp_path, ['simulator', 'task_scheduler'])
    monkeypatch.setattr(module, 'lib_dir', lambda: tmp_path)
    module.generate_launch_description()
    started = [r.kwargs['executable'] for r in made if type(r).__name__ == 'Node']
    assert started == ['simulator', 'task_scheduler']
    assert all('on_exit' in r.kwargs for r in made if type(r).__name__ == 'Node')
