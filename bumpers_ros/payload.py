"""JSON payloads carried in std_msgs/String (DESIGN.md section 3).

Every rich message is a JSON object with ``"schema": "bumpers/<name>/<version>"``. Receivers
call :func:`decode` and get a dict or a :class:`PayloadError` that says what is wrong.
"""

import json
import math
from typing import Any, Iterable, Optional


class PayloadError(ValueError):
    """A received payload is malformed; the message says which field and why."""


def encode(schema: str, **fields: Any) -> str:
    """Serialize a payload with its schema tag (NaN and infinity are refused)."""
    doc = {'schema': schema, **fields}
    return json.dumps(doc, allow_nan=False, separators=(',', ':'))


def decode(text: str, schema: str, required: Iterable[str] = ()) -> dict:
    """Parse and check a payload: valid JSON object, the expected schema, required fields."""
    try:
        doc = json.loads(text, parse_constant=_refuse_constant)
    except (TypeError, ValueError) as exc:
        raise PayloadError(f'not valid JSON ({exc})') from None
    if not isinstance(doc, dict):
        raise PayloadError('must be a JSON object')
    got = doc.get('schema')
    if got != schema:
        raise PayloadError(f'schema is {got!r}, expected {schema!r}')
    missing = [k for k in required if k not in doc]
    if missing:
        raise PayloadError(f'missing field(s) {", ".join(missing)}')
    return doc


def finite(value: Any, field: str, low: Optional[float] = None) -> float:
    """Return ``value`` as a finite float or raise a PayloadError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PayloadError(f'{field}: {value!r} is not a finite number')
    if low is not None and value < low:
        raise PayloadError(f'{field}: {value!r} is below {low}')
    return float(value)


def _refuse_constant(name: str):
    raise ValueError(f'{name} is not allowed')
