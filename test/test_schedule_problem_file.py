"""Problem files: what a user writes is accepted, mistakes are named (file, entry, reason)."""

import copy
import json

import pytest

from bumpers_ros.schedule import parse_problem, ProblemError, solve
from bumpers_ros.schedule.problem import load_problem, parse_text

BASE = {
    'domain': 'places', 'name': 'errands', 'start': {'place': 'home', 'time': 0},
    'speed': 1.0, 'coordinates': {'home': [0, 0], 'bank': [3, 4], 'shop': [6, 0]},
    'tasks': [{'name': 'bank', 'place': 'bank', 'duration': [1, 2], 'deadline': 20},
              {'name': 'shop', 'place': 'shop', 'windows': [[0, 2], [12, 30]]}],
}


def _with(**changes):
    doc = copy.deepcopy(BASE)
    doc.update(changes)
    return doc


def _error(doc) -> ProblemError:
    with pytest.raises(ProblemError) as err:
        parse_problem(doc, 'mine.yaml')
    return err.value


def test_a_valid_document_parses_and_solves():
    result = solve(parse_problem(BASE, 'mine.yaml'))
    assert result.feasible
    by = {s['task']: s for s in result.task_steps()}
    assert by['shop']['start'] >= 12                  # missed the first window, waited
    assert set(result.to_json()) >= {'feasible', 'finish', 'steps', 'stats'}


@pytest.mark.parametrize('doc, entry, words', [
    (_with(domain='chess'), 'domain', 'unknown domain'),
    (_with(colour='red'), 'colour', 'unknown key'),
    (_with(speed=-1), 'speed', 'positive'),
    (_with(start={'place': 'moon'}), 'start.place', 'unknown place'),
    (_with(tasks=[]), 'tasks', 'non-empty'),
    (_with(tasks=[{'name': 'x', 'place': 'bank', 'duration': [5, 1]}]),
     'tasks[0] (x).duration', 'lower <= upper'),
    (_with(tasks=[{'name': 'x', 'place': 'mars'}]), 'tasks[0] (x).place', 'unknown place'),
    (_with(tasks=[{'name': 'x', 'place': 'bank'}, {'name': 'x', 'place': 'shop'}]),
     'tasks[1] (x)', 'duplicate'),
    (_with(tasks=[{'name': 'x', 'place': 'bank', 'deadline': 'soon'}]),
     'tasks[0] (x).deadline', 'number'),
    (_with(tasks=[{'name': 'x', 'place': 'bank', 'repeat': [2, 3]}]),
     'tasks[0] (x).repeat', 'loops'),
    (_with(constraints=[{'precedes': ['bank', 'nowhere']}]), 'constraints[0].precedes',
     'unknown task'),
    (_with(constraints=[{'precedes': ['bank', 'shop'], 'may_start': 'shop'}]),
     'constraints[0]', 'exactly one'),
    (_with(constraints=[{'bounded': ['bank', 'shop'], 'delay': 9, 'within': 3}]),
     'constraints[0]', 'shorter than delay'),
    (_with(restrictions=[{'property': 'place', 'filter': 'sometimes'}]),
     'restrictions[0].filter', 'unchanged'),
    (_with(options={'turbo': True}), 'options.turbo', 'unknown key'),
])
def test_mistakes_name_the_entry_and_the_reason(doc, entry, words):
    err = _error(doc)
    assert err.source == 'mine.yaml' and err.entry == entry
    assert words in err.reason
    assert str(err).startswith(f'mine.yaml: {entry}: ')


def test_yaml_and_json_text(tmp_path):
    assert parse_text(json.dumps(BASE), 'x.json').name == 'errands'
    with pytest.raises(ProblemError, match='x.yaml: line 1: not valid YAML'):
        parse_text('domain: [places', 'x.yaml')
    with pytest.raises(ProblemError, match='not-there.yaml: file:'):
        load_problem(tmp_path / 'not-there.yaml')
    with pytest.raises(ProblemError, match='document: must be a mapping'):
        parse_text('- just\n- a list\n', 'x.yaml')


def test_yaml_strings_are_never_evaluated():
    """A filter is data: anything but the documented forms is refused, nothing runs."""
    doc = _with(restrictions=[{'property': 'place', 'filter': "__import__('os')"}])
    assert _error(doc).entry == 'restrictions[0].filter'


def test_distance_tables_must_connect_every_place():
    doc = _with(coordinates=None)
    del doc['coordinates']
    doc['distances'] = {'home': {'bank': 5}, 'shop': {}}
    assert 'no path' in _error(doc).reason
    doc['distances'] = {'home': {'bank': 5, 'shop': 4}}
    assert parse_problem(doc).domain.table.distance('bank', 'shop') == 9   # via home


def test_corrupted_files_give_problem_errors_only():
    """Seeded corruption of the shipped problems: a ProblemError or a solution, no crash."""
    import random
    from pathlib import Path
    import yaml
    docs = [yaml.safe_load(p.read_text()) for p in
            sorted((Path(__file__).resolve().parents[1] / 'config' / 'problems').glob('*.yaml'))]
    junk = [None, 0, -1, 1e308, float('nan'), 'x', [], {}, [1, 2], {'a': 1}, True, [5, 1]]
    rng = random.Random(5)

    def mutate(d, depth=0):
        if isinstance(d, (dict, list)) and d:
            key = rng.choice(list(d)) if isinstance(d, dict) else rng.randrange(len(d))
            if rng.random() < 0.5 and depth < 4:
                mutate(d[key], depth + 1)
            else:
                d[key] = rng.choice(junk)
    for _ in range(300):
        doc = copy.deepcopy(rng.choice(docs))
        mutate(doc)
        try:
            result = solve(parse_problem(doc, 'fuzz.yaml'), optimize_expansions=200)
        except ProblemError as exc:
            assert str(exc).startswith('fuzz.yaml: ')
            continue
        json.dumps(result.to_json(), allow_nan=False)
