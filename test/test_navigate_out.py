"""``navigate --out``: what result.json holds for the benchmarks over DDS (docs/interpreter.md)."""

import argparse
import json
import math

from bumpers_ros import paths
from bumpers_ros.nodes.navigate import _achieved_rtf, _write_out
from bumpers_ros.world import load_map


def test_achieved_rtf_is_sim_seconds_per_wall_second_or_none():
    assert _achieved_rtf((100.0, 20.0), (110.0, 220.0)) == 20.0
    assert _achieved_rtf(None, (110.0, 220.0)) is None
    assert _achieved_rtf((100.0, 20.0), (110.0, None)) is None      # a result without stamp
    assert _achieved_rtf((100.0, 20.0), (100.1, 22.0)) is None      # too short to tell
    assert _achieved_rtf((100.0, 20.0), (110.0, 10.0)) is None      # the clock went back


def test_result_json_has_the_figures_the_ros_benchmark_reads(tmp_path):
    m = load_map(paths.map_path('second_left.yaml'))
    goal = m.resolve_place('lab')
    args = argparse.Namespace(out=str(tmp_path), to='lab', seed=4)
    res = {'goal_id': 'g1', 'outcome': 'arrived', 'reason': 'at the goal', 'time': 400.0,
           'distance': 29.0, 'counters_lag': {'median': 0.001, 'p95': 0.004}}
    truth = [(3.0, 1.0), (goal.x + 0.3, goal.y - 0.4)]
    _write_out(args, m, goal, None, res, truth, [(3.0, 1.0)], [],
               {'goal_id': 'g1', 'wall_s': 21.0, 'route_length_m': 30.19, 'sim_rtf': 19.5})
    doc = json.loads((tmp_path / 'result.json').read_text())
    s = doc['summary']
    assert s['final_pose'] == [round(goal.x + 0.3, 4), round(goal.y - 0.4, 4)]
    assert math.isclose(s['final_error_m'], 0.5)
    assert (s['route_length_m'], s['sim_rtf'], s['wall_s']) == (30.19, 19.5, 21.0)
    assert doc['result']['counters_lag']['p95'] == 0.004
    assert 'sim_rtf' in (tmp_path / 'summary.txt').read_text()
