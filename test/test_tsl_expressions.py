"""The safe TSL expression evaluator: what it computes, and every escape it refuses."""

import math
from pathlib import Path
import re
import time

import pytest

from bumpers_ros.tsl import Expression, ExpressionError
from bumpers_ros.tsl.expr import MAX_LENGTH

ROOT = Path(__file__).resolve().parents[1]


def ev(text, **env):
    return Expression(text).evaluate(env)


def test_arithmetic_comparisons_booleans_and_domain_functions():
    region = {'width': 1.2, 'min_length': 10.35}
    assert ev("max(6 * 0.3048, region['width'] / 2.0)", region=region) == pytest.approx(1.8288)
    assert ev('2.59 * sin(radians(30))') == pytest.approx(1.295)
    assert ev('a > 1 and not b or c == 3', a=2, b=True, c=3) is True
    assert ev('1 < x <= 3', x=3) is True
    assert ev("'left' if s > 0 else 'right'", s=-1) == 'right'
    assert ev('xs[-1] + xs[0]', xs=[1, 2, 5]) == 6
    assert ev('2 ** 10') == 1024
    assert ev("side in ['left', 'right']", side='left') is True
    e = Expression("STATE('position') - start >= lo")
    assert e.names == {'start', 'lo'} and e.calls == {'STATE'}
    assert e.evaluate({'start': 1.0, 'lo': 2.0}, {'STATE': lambda r: 4.0}) is True


@pytest.mark.parametrize('text', [
    "__import__('os').system('true')",
    '().__class__.__bases__[0].__subclasses__()',
    'x.real',
    'region.__dict__',
    'lambda: 1',
    '[x for x in range(10 ** 9)]',
    '{x: 1 for x in range(3)}',
    '(x for x in [1])',
    '{1, 2}',
    "{'a': 1}",
    'f(*args)',
    'max(a=1)',
    "getattr(x, 'y')",
    '_secret',
    "d['__class__']",
    'd[k]',
    'd[1:2]',
    'import os',
    'x := 1',
    "f'{x}'",
    '...',
    'eval("1")',
])
def test_escape_attempts_are_refused(text):
    with pytest.raises(ExpressionError):
        e = Expression(text)
        e.evaluate({'x': 1, 'region': {}, 'd': {}, 'k': 'a', 'args': [1]})


@pytest.mark.parametrize('text', ['9 ** 9 ** 9', '10 ** 100', '2 ** 0.5 ** -1000',
                                  '(10 ** 12) ** 64', '1e308 * 10', '10.0 ** 400',
                                  "'a' * 1000000000", '[1] * 100000'])
def test_huge_numbers_are_refused_quickly(text):
    t0 = time.perf_counter()
    with pytest.raises(ExpressionError):
        Expression(text).evaluate({})
    assert time.perf_counter() - t0 < 0.05


def test_length_depth_and_size_bounds():
    with pytest.raises(ExpressionError, match='longer than'):
        Expression('1 + ' * (MAX_LENGTH // 4) + '1')
    with pytest.raises(ExpressionError, match='deeper'):
        Expression('(' * 40 + '1' + ')' * 40 + ' + -' * 0 + '-' * 30 + '1')
    with pytest.raises(ExpressionError, match='syntax nodes'):
        Expression('max(' + 'x, ' * 110 + 'x)')
    with pytest.raises(ExpressionError, match='more than'):
        Expression('[' + ', '.join(['1'] * 70) + ']')


def test_unknown_function_and_missing_name_fail_at_evaluation():
    with pytest.raises(ExpressionError, match='not a known function'):
        ev('launch(1)')
    with pytest.raises(ExpressionError, match='has no value'):
        ev('y + 1')
    with pytest.raises(ExpressionError, match='ZeroDivisionError'):
        ev('1 / 0')
    with pytest.raises(ExpressionError, match='no field'):
        ev("r['width']", r={})
    assert math.isclose(ev('pi'), math.pi)


def test_no_eval_or_exec_anywhere_in_tsl_and_the_instantiator():
    for folder in ('bumpers_ros/tsl', 'bumpers_ros/instantiate'):
        for path in (ROOT / folder).glob('*.py'):
            text = path.read_text()
            assert not re.search(r'(?<![\w.])(eval|exec|compile)\(', text), path.name
