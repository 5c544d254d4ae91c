"""The safe expression evaluator of TSL (seed 2.7): an AST whitelist, never eval/exec.

TSL expressions are written in Python's infix syntax (``max(0.6, region['width'] / 2)``) and
parsed with :mod:`ast`; only arithmetic, comparisons, boolean operators, conditional
expressions, literals, names, calls of the functions handed in by the caller and field access
by a constant key (``region['width']``, the seed's ``(: WIDTH region)``) are accepted. An
attribute access, a call of anything else, a lambda, a comprehension, an import, a dunder
name, an exponent too large, or an expression deeper or longer than the bounds is refused.
"""

import ast
import math
from typing import Any, Callable, Dict, FrozenSet, Mapping, Optional, Tuple

MAX_LENGTH = 400          # characters of one expression
MAX_NODES = 200           # AST nodes of one expression
MAX_DEPTH = 24            # nesting depth of the AST
MAX_EXPONENT = 64         # |b| in a ** b
MAX_MAGNITUDE = 1e12      # |a| in a ** b, and of every arithmetic result
MAX_SEQUENCE = 64         # elements of a list or tuple literal

_BINOPS: Dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
    ast.FloorDiv: lambda a, b: a // b, ast.Mod: lambda a, b: a % b,
    ast.Pow: lambda a, b: a ** b,
}
_UNARY: Dict[type, Callable[[Any], Any]] = {
    ast.USub: lambda a: -a, ast.UAdd: lambda a: +a, ast.Not: lambda a: not a,
}
_COMPARE: Dict[type, Callable[[Any, Any], bool]] = {
    ast.Eq: lambda a, b: a == b, ast.NotEq: lambda a, b: a != b,
    ast.Lt: lambda a, b: a < b, ast.LtE: lambda a, b: a <= b,
    ast.Gt: lambda a, b: a > b, ast.GtE: lambda a, b: a >= b,
    ast.In: lambda a, b: a in b, ast.NotIn: lambda a, b: a not in b,
}
_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp,
            ast.Call, ast.Name, ast.Constant, ast.Subscript, ast.List, ast.Tuple, ast.Load,
            ast.And, ast.Or, *_BINOPS, *_UNARY, *_COMPARE)


def _bounded(x: float) -> float:
    if isinstance(x, float) and not math.isfinite(x):
        raise ExpressionError(f'result {x} is not finite')
    if isinstance(x, (int, float)) and not isinstance(x, bool) and abs(x) > MAX_MAGNITUDE:
        raise ExpressionError(f'result {x:.3g} exceeds {MAX_MAGNITUDE:.0e}')
    return x


# The functions every expression may call (the domain adds its own, such as STATE).
MATH_FUNCTIONS: Dict[str, Callable[..., Any]] = {
    'max': max, 'min': min, 'abs': abs, 'round': round, 'float': float, 'int': int,
    'sin': math.sin, 'cos': math.cos, 'tan': math.tan, 'asin': math.asin,
    'acos': math.acos, 'atan': math.atan, 'atan2': math.atan2, 'sqrt': math.sqrt,
    'floor': math.floor, 'ceil': math.ceil, 'radians': math.radians,
    'degrees': math.degrees, 'len': len,
}
CONSTANTS = {'pi': math.pi}


class ExpressionError(ValueError):
    """An expression is refused or cannot be evaluated; the message says why."""


class Expression:
    """One parsed and checked TSL expression; ``evaluate(env)`` walks the whitelisted AST."""

    __slots__ = ('text', '_tree', 'names', 'calls')

    def __init__(self, text: Any):
        if isinstance(text, bool) or not isinstance(text, (str, int, float)):
            raise ExpressionError(f'expected an expression, got {type(text).__name__}')
        text = str(text) if not isinstance(text, str) else text
        if len(text) > MAX_LENGTH:
            raise ExpressionError(f'longer than {MAX_LENGTH} characters')
        if not text.strip():
            raise ExpressionError('empty expression')
        try:
            tree = ast.parse(text.strip(), mode='eval')
        except SyntaxError as exc:
            raise ExpressionError(f'syntax error in {text!r}: {exc.msg}') from None
        names, calls = set(), set()
        _check(tree, 0, [0], names, calls)
        self.text = text.strip()
        self._tree = tree
        self.names: FrozenSet[str] = frozenset(names - set(CONSTANTS))
        self.calls: FrozenSet[str] = frozenset(calls)

    def __repr__(self) -> str:
        return f'Expression({self.text!r})'

    def __eq__(self, other) -> bool:
        return isinstance(other, Expression) and ast.dump(self._tree) == ast.dump(other._tree)

    def __hash__(self) -> int:
        return hash(ast.dump(self._tree))

    @property
    def tree(self) -> ast.expr:
        """Return the checked AST body (read-only use: pattern matching by the instantiator)."""
        return self._tree.body

    def evaluate(self, env: Mapping[str, Any],
                 functions: Optional[Mapping[str, Callable[..., Any]]] = None) -> Any:
        """Evaluate with variables ``env`` and the callable ``functions`` (plus the math ones)."""
        funcs = dict(MATH_FUNCTIONS)
        funcs.update(functions or {})
        try:
            return _eval(self._tree.body, env, funcs)
        except ExpressionError:
            raise
        except (ArithmeticError, TypeError, ValueError, KeyError, IndexError) as exc:
            raise ExpressionError(f'{self.text}: {type(exc).__name__}: {exc}') from None


def _check(node: ast.AST, depth: int, count: list, names: set, calls: set) -> None:
    count[0] += 1
    if count[0] > MAX_NODES:
        raise ExpressionError(f'more than {MAX_NODES} syntax nodes')
    if depth > MAX_DEPTH:
        raise ExpressionError(f'nested deeper than {MAX_DEPTH}')
    if not isinstance(node, _ALLOWED):
        raise ExpressionError(f'{type(node).__name__} is not allowed')
    if isinstance(node, ast.Name):
        if node.id.startswith('_'):
            raise ExpressionError(f'name {node.id!r} is not allowed (leading underscore)')
        names.add(node.id)
    elif isinstance(node, ast.Constant):
        if not isinstance(node.value, (int, float, str, bool, type(None))):
            raise ExpressionError(f'constant {node.value!r} is not allowed')
        if isinstance(node.value, str) and len(node.value) > 80:
            raise ExpressionError('string constant longer than 80 characters')
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise ExpressionError('only named functions may be called')
        if node.keywords:
            raise ExpressionError(f'{node.func.id}(): keyword arguments are not allowed')
        if node.func.id.startswith('_'):
            raise ExpressionError(f'function {node.func.id!r} is not allowed')
        calls.add(node.func.id)
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                raise ExpressionError('starred arguments are not allowed')
            _check(arg, depth + 1, count, names, calls)
        return
    elif isinstance(node, ast.Subscript):
        key = node.slice
        if (isinstance(key, ast.UnaryOp) and isinstance(key.op, ast.USub)
                and isinstance(key.operand, ast.Constant) and type(key.operand.value) is int):
            key = node.slice = ast.Constant(-key.operand.value)
        if not (isinstance(key, ast.Constant) and isinstance(key.value, (str, int))
                and not isinstance(key.value, bool)):
            raise ExpressionError("a field is read with a constant key: region['width']")
        if isinstance(key.value, str) and key.value.startswith('_'):
            raise ExpressionError(f'field {key.value!r} is not allowed')
        _check(node.value, depth + 1, count, names, calls)
        return
    elif isinstance(node, (ast.List, ast.Tuple)) and len(node.elts) > MAX_SEQUENCE:
        raise ExpressionError(f'more than {MAX_SEQUENCE} elements')
    for child in ast.iter_child_nodes(node):
        _check(child, depth + 1, count, names, calls)


def _number(x: Any, what: str) -> Any:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ExpressionError(f'{what}: {x!r} is not a number')
    return x


def _eval(node: ast.AST, env: Mapping[str, Any], funcs: Mapping[str, Callable]) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name):
        if node.id in env:
            return env[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        raise ExpressionError(f'{node.id!r} has no value')
    if isinstance(node, ast.BinOp):
        a = _eval(node.left, env, funcs)
        b = _eval(node.right, env, funcs)
        if isinstance(node.op, ast.Pow):
            _number(a, 'base')
            _number(b, 'exponent')
            if abs(b) > MAX_EXPONENT or abs(a) > MAX_MAGNITUDE:
                raise ExpressionError(f'power {a!r} ** {b!r} is out of bounds')
        elif isinstance(node.op, ast.Mult) and not (
                isinstance(a, (int, float)) and isinstance(b, (int, float))):
            raise ExpressionError('* is for numbers only')
        return _bounded(_BINOPS[type(node.op)](a, b))
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, env, funcs))
    if isinstance(node, ast.BoolOp):
        if isinstance(node.op, ast.And):
            value = True
            for v in node.values:
                value = _eval(v, env, funcs)
                if not value:
                    return value
            return value
        value = False
        for v in node.values:
            value = _eval(v, env, funcs)
            if value:
                return value
        return value
    if isinstance(node, ast.Compare):
        left = _eval(node.left, env, funcs)
        for op, comp in zip(node.ops, node.comparators):
            right = _eval(comp, env, funcs)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    if isinstance(node, ast.IfExp):
        if _eval(node.test, env, funcs):
            return _eval(node.body, env, funcs)
        return _eval(node.orelse, env, funcs)
    if isinstance(node, ast.Call):
        fn = funcs.get(node.func.id)
        if fn is None:
            raise ExpressionError(f'{node.func.id}() is not a known function')
        return _bounded(fn(*[_eval(a, env, funcs) for a in node.args]))
    if isinstance(node, ast.Subscript):
        container = _eval(node.value, env, funcs)
        key = node.slice.value
        if isinstance(container, Mapping):
            if key not in container:
                raise ExpressionError(f'no field {key!r}')
            return container[key]
        if isinstance(container, (list, tuple)) and isinstance(key, int):
            return container[key]
        raise ExpressionError(f'cannot read field {key!r} of {type(container).__name__}')
    if isinstance(node, (ast.List, ast.Tuple)):
        return [_eval(e, env, funcs) for e in node.elts]
    raise ExpressionError(f'{type(node).__name__} is not allowed')  # pragma: no cover


def compile_expression(text: Any) -> Expression:
    """Parse and check ``text``; raise :class:`ExpressionError` if it is refused."""
    return Expression(text)


def names_of(text: Any) -> Tuple[FrozenSet[str], FrozenSet[str]]:
    """Return the (variable names, called functions) of an expression."""
    e = Expression(text)
    return e.names, e.calls
