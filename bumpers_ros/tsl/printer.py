"""Print TSL specifications back as YAML (seed 2.7); ``parse(print(spec)) == spec``.

With ``values`` the printout is an *instantiated* specification (2.7.1): a comment header
lists every parameter's and declaration's value, so people can read the plan the
instantiator made; the YAML body still parses to the schema itself.
"""

import json
import math
from typing import Any, Dict, List, Mapping, Optional

import yaml

from bumpers_ros.tsl.expr import Expression
from bumpers_ros.tsl.spec import (After, Constraint, Contingency, Prog, Resource, Step,
                                  TaskSpec, Times, VARIED, When, While)


class _Dumper(yaml.SafeDumper):
    """Block style, but flow style for lists of scalars and small leaf mappings."""


def _represent_list(dumper, data):
    flow = all(not isinstance(x, (list, dict)) for x in data)
    return dumper.represent_sequence('tag:yaml.org,2002:seq', data, flow_style=flow)


def _represent_dict(dumper, data):
    flow = len(data) <= 6 and all(not isinstance(v, (list, dict)) for v in data.values()) \
        and sum(len(str(k)) + len(str(v)) for k, v in data.items()) < 70
    return dumper.represent_mapping('tag:yaml.org,2002:map', data.items(), flow_style=flow)


_Dumper.add_representer(list, _represent_list)
_Dumper.add_representer(dict, _represent_dict)


def _dump(doc: Any) -> str:
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False, width=96, allow_unicode=True)


def _text(e: Any) -> Any:
    return e.text if isinstance(e, Expression) else e


def step_doc(s: Step) -> dict:
    """Return the YAML mapping of a STEP."""
    d: Dict[str, Any] = {'step': s.key}
    if s.action is not None:
        d['action'] = s.action.text
    if s.duration is not None:
        d['duration'] = s.duration.text
    if s.do:
        d['do'] = {k: _text(v) for k, v in s.do.items()}
    return d


def statement_doc(s) -> dict:
    """Return the YAML mapping of a STEP, PROG or REPEAT."""
    if isinstance(s, Step):
        return step_doc(s)
    if isinstance(s, Prog):
        return {'prog': s.key, 'body': [statement_doc(x) for x in s.body]}
    parts: List[dict] = []
    for p in s.parts:
        if isinstance(p, When):
            parts.append({'when': {'change': [p.change[0], p.change[1].text]}}
                         if p.change else {'when': p.state.text})
        elif isinstance(p, Times):
            parts.append({'times': [p.n[0].text, p.n[1].text] if isinstance(p.n, tuple)
                          else p.n.text})
        elif isinstance(p, While):
            parts.append({'while': p.condition.text})
        elif isinstance(p, After):
            parts.append({'after': step_doc(p.step)})
        elif isinstance(p, Contingency):
            parts.append({'contingency': step_doc(p.step)})
        else:
            parts.append(statement_doc(p))
    return {'repeat': s.key, 'parts': parts}


def constraint_doc(c: Constraint) -> dict:
    """Return the YAML mapping of one constraint."""
    out: Dict[str, Any] = {}
    for k, v in c.fields.items():
        if isinstance(v, Constraint):
            out[k] = constraint_doc(v)
        elif isinstance(v, dict):
            out[k] = {kk: _text(vv) for kk, vv in v.items()}
        elif isinstance(v, list):
            out[k] = list(v)
        else:
            out[k] = _text(v)
    return out


def resource_doc(r: Resource) -> list:
    """Return the [resource, state, time] triple."""
    return [r.resource, VARIED if r.state == VARIED else r.state.text, r.time]


def spec_doc(spec: TaskSpec) -> dict:
    """Return a specification as plain YAML data, clauses in the seed's order (2.7.1)."""
    d: Dict[str, Any] = {'index': spec.index, 'name': spec.name}
    if spec.description:
        d['description'] = spec.description
    d['parameters'] = list(spec.parameters)
    for key in ('declarations', 'monitors'):
        items = getattr(spec, key)
        if items:
            d[key] = {k: v.text for k, v in items.items()}
    if spec.constraints:
        d['constraints'] = [constraint_doc(c) for c in spec.constraints]
    if spec.resources:
        d['resources'] = [resource_doc(r) for r in spec.resources]
    if spec.relations:
        d['relations'] = {k: v.text for k, v in spec.relations.items()}
    d['schema'] = [statement_doc(s) for s in spec.schema]
    if spec.utility is not None:
        d['utility'] = spec.utility.text
    return d


def _value(v: Any) -> str:
    if isinstance(v, float):
        return 'nan' if not math.isfinite(v) else f'{v:.4g}'
    if isinstance(v, (list, tuple)):
        text = json.dumps(_rounded(list(v)), default=str)
        return text if len(text) <= 200 else text[:197] + '...'
    if isinstance(v, Mapping):
        text = json.dumps(_rounded({k: v[k] for k in list(v)[:10]}), default=str)
        return text if len(text) <= 200 else text[:197] + '...'
    return str(v)


def _rounded(v: Any) -> Any:
    if isinstance(v, float):
        return float(f'{v:.4g}') if math.isfinite(v) else None
    if isinstance(v, (list, tuple)):
        return [_rounded(x) for x in v]
    if isinstance(v, Mapping):
        return {k: _rounded(x) for k, x in v.items()}
    return v


def print_spec(spec: TaskSpec, values: Optional[Mapping[str, Any]] = None) -> str:
    """Return the YAML text of a specification; ``values`` adds the instantiation header."""
    head = ''
    if values:
        lines = [f'# {spec.index} {spec.name}: instantiated']
        for k in [*spec.parameters, *spec.declarations]:
            if k in values:
                lines.append(f'#   {k} = {_value(values[k])}')
        head = '\n'.join(lines) + '\n'
    body = _dump(spec_doc(spec))
    return head + body


def print_specs(specs: List[TaskSpec]) -> str:
    """Return several specifications as one ``specs:`` file."""
    return _dump({'specs': [spec_doc(s) for s in specs]})
