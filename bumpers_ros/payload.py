"""JSON payloads carried in std_msgs/String (docs/design.md).

Every rich message is a JSON object with ``"schema": "bumpers/<name>/<version>"``. Receivers
call :func:`decode` and get a dict or a :class:`PayloadError` that says what is wrong.
:func:`encode` never fails on a non-finite number (it is sent as ``null``), so no payload a
node builds from bad input can take the node down; :func:`clip` bounds what is echoed.
"""

import json
import math
from typing import Any, Iterable, Optional

MAX_DEPTH = 64              # nesting a received document may have (lists and mappings)
MAX_ECHO = 300              # characters of received text an event or log line may echo
MAX_ECHO_ITEMS = 20         # items of a received list an event may echo


class PayloadError(ValueError):
    """A received payload is malformed; the message says which field and why."""


def encode(schema: str, **fields: Any) -> str:
    """Serialize a payload with its schema tag; NaN and infinities become ``null``."""
    doc = {'schema': schema, **fields}
    try:
        return json.dumps(doc, allow_nan=False, separators=(',', ':'))
    except ValueError:
        return json.dumps(_finite(doc), allow_nan=False, separators=(',', ':'))


def decode(text: str, schema: str, required: Iterable[str] = ()) -> dict:
    """Parse and check a payload: valid JSON object, the expected schema, required fields."""
    try:
        doc = json.loads(text, parse_constant=_refuse_constant)
    except RecursionError:
        raise PayloadError(f'nested deeper than {MAX_DEPTH} levels') from None
    except (TypeError, ValueError) as exc:
        raise PayloadError(f'not valid JSON ({clip(str(exc))})') from None
    if not isinstance(doc, dict):
        raise PayloadError('must be a JSON object')
    check_depth(doc)
    got = doc.get('schema')
    if got != schema:
        raise PayloadError(f'schema is {clip(got)!r}, expected {schema!r}')
    missing = [k for k in required if k not in doc]
    if missing:
        raise PayloadError(f'missing field(s) {", ".join(missing)}')
    return doc


def check_depth(doc: Any, limit: int = MAX_DEPTH) -> None:
    """Raise PayloadError if lists and mappings nest deeper than ``limit`` (no recursion)."""
    stack = [(doc, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict):
            children = value.values()
        elif isinstance(value, (list, tuple)):
            children = value
        else:
            continue
        if depth > limit:
            raise PayloadError(f'nested deeper than {limit} levels')
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list, tuple)))


def clip(value: Any, limit: int = MAX_ECHO, items: int = MAX_ECHO_ITEMS, _depth: int = 0):
    """Return received input bounded for echoing: long strings cut, long lists shortened."""
    if isinstance(value, str):
        if len(value) <= limit:
            return value
        return f'{value[:limit]}...(+{len(value) - limit} chars)'
    if isinstance(value, (list, tuple)):
        if _depth >= 4:
            return f'[{len(value)} items]'
        out = [clip(v, limit, items, _depth + 1) for v in value[:items]]
        if len(value) > items:
            out.append(f'...(+{len(value) - items} items)')
        return out
    if isinstance(value, dict):
        if _depth >= 4:
            return f'{{{len(value)} keys}}'
        out = {clip(str(k), limit): clip(v, limit, items, _depth + 1)
               for k, v in list(value.items())[:items]}
        if len(value) > items:
            out['...'] = f'+{len(value) - items} keys'
        return out
    if isinstance(value, (bool, int, float)) or value is None:
        return value
    return clip(str(value), limit)


def finite(value: Any, field: str, low: Optional[float] = None) -> float:
    """Return ``value`` as a finite float or raise a PayloadError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PayloadError(f'{field}: {clip(value)!r} is not a finite number')
    if low is not None and value < low:
        raise PayloadError(f'{field}: {value!r} is below {low}')
    return float(value)


def _finite(value: Any) -> Any:
    """Replace every non-finite float by None (JSON has no NaN or infinity)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def _refuse_constant(name: str):
    raise ValueError(f'{name} is not allowed')
