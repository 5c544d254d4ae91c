"""The ``schedule`` command: table, --json, --trace and its exit status."""

import json
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / 'config' / 'problems'


def _run(*args):
    return subprocess.run([sys.executable, '-m', 'bumpers_ros.schedule.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


def test_table_like_table_6_3():
    out = _run(str(PROBLEMS / 'vehicle_errands.yaml'), '--no-optimize')
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].split()[:7] == ['Origin', 'Destination', 'Speed', 'Task', 'Earliest',
                                    'Latest', 'Safe']
    assert any('go-home' in ln and '254' in ln for ln in lines)
    assert 'prefixes expanded' in lines[-2] or 'prefixes expanded' in lines[-1]


def test_json_document():
    out = _run('forbin_factory', '--json')              # a bare name: config/problems/
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc['feasible'] is True and doc['finish']['lower'] <= 46
    assert {'task', 'kind', 'lower', 'safe', 'upper', 'reasons'} <= set(doc['steps'][0])
    assert doc['stats']['prefixes_expanded'] > 0


def test_trace_prints_the_search():
    out = _run(str(PROBLEMS / 'baseball_bunt.yaml'), '--trace')
    assert out.returncode == 0
    assert 'are ready to be scheduled' in out.stdout and '-----Weights-----' in out.stdout


def test_infeasible_exits_1_with_the_reason():
    out = _run(str(PROBLEMS / 'cyclic.yaml'))
    assert out.returncode == 1
    assert 'cash-cheque -> buy-bread -> go-home -> cash-cheque' in out.stdout
    out = _run(str(PROBLEMS / 'impossible_deadline.yaml'), '--json')
    assert out.returncode == 1
    assert json.loads(out.stdout)['feasible'] is False
    assert 'cash-cheque' in out.stderr


def test_malformed_file_exits_2_naming_the_entry(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('domain: places\nstart: {place: a}\ncoordinates: {a: [0, 0]}\n'
                   'tasks:\n  - {name: t, place: a, duration: [3, 1]}\n')
    out = _run(str(bad))
    assert out.returncode == 2
    assert f'{bad}: tasks[0] (t).duration:' in out.stderr
