"""Read TSL specifications from YAML (seed 2.7); every error names file, line and clause.

The YAML form is documented in docs/tsl.md. A file holds one specification (a mapping with
``index``, ``name``, ...) or several under ``specs:``. The parser checks the clauses, the
constraints' step keys, the names used by every expression (a name that is neither a
parameter, a declaration, a monitor nor a domain name is refused: a parameter never given)
and that no step key is used twice.
"""

from pathlib import Path
from typing import Any, Dict, Iterable, List, Set

import yaml

from bumpers_ros.tsl.expr import Expression, ExpressionError, MATH_FUNCTIONS
from bumpers_ros.tsl.spec import (After, Constraint, CONSTRAINT_KINDS, Contingency, Prog,
                                  Repeat,
                                  Resource, RESOURCE_TIMES, Step, TaskSpec, Times, VARIED,
                                  When, While)

SPEC_KEYS = ('index', 'name', 'description', 'parameters', 'declarations', 'monitors',
             'constraints', 'resources', 'relations', 'schema', 'utility')
# Functions the robot domain knows at scheduling time (STATE of a resource, section 2.7.8)
# and at execution time (monitors and actions; never called by the instantiator).
DOMAIN_FUNCTIONS = frozenset({'STATE', 'SONAR', 'EVALUATE', 'OPENINGS', 'POSITION', 'GOAL',
                              'drift_speed'})
# Names the scheduler binds: its variables (?drive-speed is written drive_speed) and the four
# arguments of a utility function (2.7.9).
SCHEDULER_NAMES = frozenset({'drive_speed'})
UTILITY_ARGUMENTS = frozenset({'schedule', 'world', 'time', 'step'})


class TSLError(ValueError):
    """A specification is malformed: ``file:line: clause: reason``."""

    def __init__(self, source: str, line: int, clause: str, reason: str):
        self.source, self.line, self.clause, self.reason = source, line, clause, reason
        super().__init__(f'{source}:{line}: {clause}: {reason}')


class _Map(dict):
    line = 0
    key_lines: Dict[Any, int]


class _List(list):
    line = 0
    item_lines: List[int]


class _Loader(yaml.SafeLoader):
    """A safe YAML loader that keeps the line of every mapping key and list item."""


def _build(loader: _Loader, node: yaml.Node, source: str) -> Any:
    if isinstance(node, yaml.MappingNode):
        out = _Map()
        out.line = node.start_mark.line + 1
        out.key_lines = {}
        for knode, vnode in node.value:
            key = _build(loader, knode, source)
            if not isinstance(key, (str, int, float, bool)):
                raise TSLError(source, knode.start_mark.line + 1, 'yaml', 'keys must be scalars')
            if key in out:
                raise TSLError(source, knode.start_mark.line + 1, str(key),
                               'key used twice in one mapping')
            out[key] = _build(loader, vnode, source)
            out.key_lines[key] = knode.start_mark.line + 1
        return out
    if isinstance(node, yaml.SequenceNode):
        items = _List(_build(loader, n, source) for n in node.value)
        items.line = node.start_mark.line + 1
        items.item_lines = [n.start_mark.line + 1 for n in node.value]
        return items
    return loader.construct_object(node)


def _load_yaml(text: str, source: str) -> Any:
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        line = mark.line + 1 if mark else 0
        raise TSLError(source, line, 'yaml', str(getattr(exc, 'problem', exc))) from None
    finally:
        loader.dispose()
    if node is None:
        raise TSLError(source, 1, 'file', 'empty file')
    return _build(loader, node, source)


def load_specs(path, functions: Iterable[str] = ()) -> List[TaskSpec]:
    """Read every specification of a TSL YAML file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise TSLError(str(path), 0, 'file', f'cannot read ({exc.strerror})') from None
    return parse_specs(text, str(path), functions)


def parse_specs(text: str, source: str = '<tsl>',
                functions: Iterable[str] = ()) -> List[TaskSpec]:
    """Parse YAML text holding one specification or several under ``specs:``."""
    doc = _load_yaml(text, source)
    if not isinstance(doc, dict):
        raise TSLError(source, 1, 'file', 'a specification must be a YAML mapping')
    if 'specs' in doc:
        extra = set(doc) - {'specs', 'description'}
        if extra:
            key = sorted(map(str, extra))[0]
            raise TSLError(source, doc.key_lines.get(key, doc.line), key,
                           'a file with specs: holds only specs and description')
        items = doc['specs']
        if not isinstance(items, list) or not items:
            raise TSLError(source, doc.key_lines['specs'], 'specs', 'must be a non-empty list')
        out = [_SpecParser(source, functions).spec(d) for d in items]
    else:
        out = [_SpecParser(source, functions).spec(doc)]
    names = [s.name for s in out]
    for s in out:
        if names.count(s.name) > 1:
            raise TSLError(source, s.line, 'name', f'{s.name!r} names two specifications')
    return out


def parse_spec(text: str, source: str = '<tsl>', functions: Iterable[str] = ()) -> TaskSpec:
    """Parse YAML text holding exactly one specification."""
    specs = parse_specs(text, source, functions)
    if len(specs) != 1:
        raise TSLError(source, 1, 'specs', f'expected one specification, got {len(specs)}')
    return specs[0]


class _SpecParser:
    """Builds one TaskSpec; keeps the file name for messages."""

    def __init__(self, source: str, functions: Iterable[str]):
        self.source = source
        self.functions = set(MATH_FUNCTIONS) | DOMAIN_FUNCTIONS | set(functions)
        self.steps: Dict[str, int] = {}

    def fail(self, line: int, clause: str, reason: str):
        raise TSLError(self.source, line, clause, reason)

    def expr(self, value: Any, line: int, clause: str) -> Expression:
        try:
            return Expression(value)
        except ExpressionError as exc:
            self.fail(line, clause, str(exc))

    def spec(self, d: Any) -> TaskSpec:
        if not isinstance(d, dict):
            self.fail(getattr(d, 'line', 0), 'spec', 'a specification must be a mapping')
        lines = d.key_lines
        for key in d:
            if key not in SPEC_KEYS:
                self.fail(lines[key], str(key),
                          f'unknown clause (known: {", ".join(SPEC_KEYS)})')
        for key in ('index', 'name', 'schema'):
            if key not in d:
                self.fail(d.line, key, 'required clause is missing')
        for key in ('index', 'name'):
            if not isinstance(d[key], str) or not d[key].strip():
                self.fail(lines[key], key, 'must be a non-empty string')
        self.steps = {}
        spec = TaskSpec(index=d['index'], name=d['name'], source=self.source, line=d.line)
        clause = f'{spec.name}.'
        spec.description = str(d.get('description', '') or '')
        spec.parameters = self.parameters(d, lines)
        spec.declarations = self.named(d, 'declarations')
        spec.monitors = self.named(d, 'monitors')
        spec.relations = self.named(d, 'relations')
        schema = d['schema']
        if not isinstance(schema, list) or not schema:
            self.fail(lines['schema'], clause + 'schema', 'must be a non-empty list of statements')
        spec.schema = [self.statement(s, ln, clause + 'schema')
                       for s, ln in zip(schema, schema.item_lines)]
        if 'constraints' in d:
            items = self.list_of(d, 'constraints')
            spec.constraints = [self.constraint(c, ln, f'{clause}constraints[{i}]')
                                for i, (c, ln) in enumerate(zip(items, items.item_lines))]
        if 'resources' in d:
            items = self.list_of(d, 'resources')
            spec.resources = [self.resource(r, ln, f'{clause}resources[{i}]')
                              for i, (r, ln) in enumerate(zip(items, items.item_lines))]
        if d.get('utility') is not None:
            spec.utility = self.expr(d['utility'], lines['utility'], clause + 'utility')
        self.check_names(spec, d)
        return spec

    def parameters(self, d, lines) -> List[str]:
        params = d.get('parameters', [])
        if params is None:
            return []
        if not isinstance(params, list) or not all(isinstance(p, str) for p in params):
            self.fail(lines.get('parameters', d.line), 'parameters', 'must be a list of names')
        for p in params:
            if params.count(p) > 1:
                self.fail(lines['parameters'], 'parameters', f'{p!r} is listed twice')
            if not p.isidentifier() or p.startswith('_'):
                self.fail(lines['parameters'], 'parameters', f'{p!r} is not a valid name')
        return list(params)

    def named(self, d, key) -> Dict[str, Expression]:
        items = d.get(key)
        if items is None:
            return {}
        if not isinstance(items, dict):
            self.fail(d.key_lines[key], key, 'must be a mapping name: expression')
        out = {}
        for name, value in items.items():
            line = items.key_lines[name]
            if not isinstance(name, str) or not name.isidentifier() or name.startswith('_'):
                self.fail(line, key, f'{name!r} is not a valid name')
            out[name] = self.expr(value, line, f'{key}.{name}')
        return out

    def list_of(self, d, key):
        items = d[key]
        if items is None:
            items = _List()
            items.item_lines = []
        if not isinstance(items, list):
            self.fail(d.key_lines[key], key, 'must be a list')
        return items

    # --- plan schema (2.7.7) ---------------------------------------------------------
    def key(self, d, field_name: str, line: int, clause: str) -> str:
        key = d[field_name]
        if not isinstance(key, str) or not key.strip():
            self.fail(line, clause, f'{field_name} needs a key (a non-empty string)')
        if key in self.steps:
            self.fail(line, clause, f'step key {key!r} is used twice (first at line '
                      f'{self.steps[key]})')
        self.steps[key] = line
        return key

    def statement(self, s: Any, line: int, clause: str):
        if not isinstance(s, dict):
            self.fail(line, clause, 'a statement is a mapping with step, prog or repeat')
        kinds = [k for k in ('step', 'prog', 'repeat') if k in s]
        if len(kinds) != 1:
            self.fail(line, clause, 'a statement has exactly one of step, prog, repeat')
        kind = kinds[0]
        if kind == 'step':
            return self.step(s, line, clause)
        self.allowed(s, {kind, 'body'} if kind == 'prog' else {kind, 'parts'}, line, clause)
        key = self.key(s, kind, line, clause)
        sub = f'{clause}.{key}'
        items = s.get('body' if kind == 'prog' else 'parts')
        if not isinstance(items, list) or not items:
            self.fail(line, sub, f'{"body" if kind == "prog" else "parts"} must be a '
                      'non-empty list')
        if kind == 'prog':
            return Prog(key, [self.statement(x, ln, sub)
                              for x, ln in zip(items, items.item_lines)], line)
        parts = [self.repeat_part(x, ln, sub) for x, ln in zip(items, items.item_lines)]
        rep = Repeat(key, parts, line)
        if not rep.body:
            self.fail(line, sub, 'a REPEAT needs at least one STEP, PROG or REPEAT')
        if len(rep.clauses(Times)) > 1:
            self.fail(line, sub, 'TIMES given twice')
        if len(rep.clauses(Contingency)) > 1:
            self.fail(line, sub, 'contingency given twice')
        return rep

    def allowed(self, d, keys, line, clause):
        for k in d:
            if k not in keys:
                self.fail(d.key_lines.get(k, line), clause,
                          f'unknown field {k!r} (known: {", ".join(sorted(keys))})')

    def step(self, s, line, clause) -> Step:
        self.allowed(s, {'step', 'action', 'do', 'duration'}, line, clause)
        key = self.key(s, 'step', line, clause)
        sub = f'{clause}.{key}'
        step = Step(key, line=line)
        if s.get('action') is not None:
            step.action = self.expr(s['action'], s.key_lines['action'], sub + '.action')
        if s.get('duration') is not None:
            step.duration = self.expr(s['duration'], s.key_lines['duration'], sub + '.duration')
        do = s.get('do')
        if do is not None:
            if not isinstance(do, dict) or not isinstance(do.get('op'), str):
                self.fail(s.key_lines['do'], sub + '.do', 'must be a mapping with an op name')
            for k, v in do.items():
                if k == 'op':
                    step.do[k] = v
                elif isinstance(v, bool):
                    self.fail(do.key_lines[k], f'{sub}.do.{k}', 'write true/false as '
                              'True/False in quotes, or a symbol as a quoted string')
                else:
                    step.do[k] = self.expr(v, do.key_lines[k], f'{sub}.do.{k}')
        return step

    def repeat_part(self, x, line, clause):
        if not isinstance(x, dict):
            self.fail(line, clause, 'a REPEAT part is a mapping')
        if 'when' in x:
            self.allowed(x, {'when'}, line, clause)
            w = x['when']
            if isinstance(w, dict):
                self.allowed(w, {'change'}, line, clause + '.when')
                ch = w.get('change')
                if not (isinstance(ch, list) and len(ch) == 2 and isinstance(ch[0], str)):
                    self.fail(line, clause + '.when', 'change is [resource, amount]')
                return When(change=(ch[0], self.expr(ch[1], line, clause + '.when.change')),
                            line=line)
            return When(state=self.expr(w, line, clause + '.when'), line=line)
        if 'times' in x:
            self.allowed(x, {'times'}, line, clause)
            t = x['times']
            if isinstance(t, list):
                if len(t) != 2:
                    self.fail(line, clause + '.times', 'a range is [min, max]')
                return Times((self.expr(t[0], line, clause + '.times'),
                              self.expr(t[1], line, clause + '.times')), line)
            return Times(self.expr(t, line, clause + '.times'), line)
        if 'while' in x:
            self.allowed(x, {'while'}, line, clause)
            return While(self.expr(x['while'], line, clause + '.while'), line)
        if 'after' in x:
            self.allowed(x, {'after'}, line, clause)
            a = x['after']
            if not isinstance(a, dict) or 'step' not in a:
                self.fail(line, clause + '.after', 'after holds one step mapping')
            return After(self.step(a, line, clause + '.after'), line)
        if 'contingency' in x:
            self.allowed(x, {'contingency'}, line, clause)
            a = x['contingency']
            if not isinstance(a, dict) or 'step' not in a:
                self.fail(line, clause + '.contingency', 'contingency holds one step mapping')
            return Contingency(self.step(a, line, clause + '.contingency'), line)
        return self.statement(x, line, clause)

    # --- constraints (2.7.8) -----------------------------------------------------------
    def constraint(self, c: Any, line: int, clause: str) -> Constraint:
        if not isinstance(c, dict) or not c:
            self.fail(line, clause, 'a constraint is a mapping')
        c = dict(c.items()) if not hasattr(c, 'key_lines') else c
        if True in c:                       # an unquoted YAML `true:` key
            c = _rekey(c, True, 'true')
        kinds = [k for k in c if k in CONSTRAINT_KINDS]
        if len(kinds) != 1:
            self.fail(line, clause, 'a constraint names exactly one kind of '
                      f'{", ".join(CONSTRAINT_KINDS)}; got {", ".join(map(str, c))}')
        kind = kinds[0]
        required, optional = CONSTRAINT_KINDS[kind]
        for k in c:
            if k not in required and k not in optional:
                self.fail(line, f'{clause} ({kind})', f'unknown field {k!r}')
        for k in required:
            if k not in c:
                self.fail(line, f'{clause} ({kind})', f'missing field {k!r}')
        sub = f'{clause} ({kind})'
        f: Dict[str, Any] = {}
        if kind in ('precedes', 'follows', 'make_evaporate', 'make_finished'):
            keys = c[kind]
            if isinstance(keys, str):
                keys = [keys]
            if not isinstance(keys, list) or not keys or not all(isinstance(k, str)
                                                                 for k in keys):
                self.fail(line, sub, 'needs a list of step keys')
            if kind in ('precedes', 'follows') and len(keys) < 2:
                self.fail(line, sub, 'needs at least two step keys')
            f[kind] = list(keys)
        elif kind == 'true':
            f['true'] = self.expr(c['true'], line, sub)
        elif kind in ('deadline', 'may_start'):
            f[kind] = self.step_name(c[kind], line, sub)
            absolute = 'at' in c
            amount = 'within' if kind == 'deadline' else 'delay'
            if absolute == (amount in c):
                self.fail(line, sub, f'give either at: (absolute) or {amount}: with after: '
                          '(relative)')
            if absolute:
                if 'after' in c or 'from' in c:
                    self.fail(line, sub, 'an absolute time takes no after:')
                f['at'] = self.expr(c['at'], line, sub + '.at')
            else:
                if 'after' not in c:
                    self.fail(line, sub, f'a relative {kind} needs after: (a step key)')
                f[amount] = self.expr(c[amount], line, f'{sub}.{amount}')
                f['after'] = self.step_name(c['after'], line, sub + '.after')
                if 'from' in c:
                    if c['from'] not in ('start', 'end'):
                        self.fail(line, sub + '.from', 'is start or end')
                    f['from'] = c['from']
        elif kind == 'state_requirement':
            f[kind] = self.step_name(c[kind], line, sub)
            f['test'] = self.expr(c['test'], line, sub + '.test')
        elif kind == 'tt':
            f['tt'] = self.step_name(c['tt'], line, sub)
            f['fact'] = self.expr(c['fact'], line, sub + '.fact')
        elif kind in ('if_scheduled', 'if_not_scheduled'):
            f[kind] = self.step_name(c[kind], line, sub)
            then = c['then']
            if not isinstance(then, dict):
                self.fail(line, sub + '.then', 'is one constraint mapping')
            f['then'] = self.constraint(then, line, sub + '.then')
        elif kind == 'so_restriction':
            f[kind] = self.step_name(c[kind], line, sub)        # the restricted property
            act = c['action']
            if not (isinstance(act, dict) and len(act) == 1
                    and next(iter(act)) in ('filter', 'behavior')):
                self.fail(line, sub + '.action', 'is {filter: expr} or {behavior: expr}')
            k = next(iter(act))
            f['action'] = {k: self.expr(act[k], line, f'{sub}.action.{k}')}
            rel = c['release']
            if not (isinstance(rel, dict) and len(rel) == 1
                    and next(iter(rel)) in ('rel_time', 'abs_time', 'task')):
                self.fail(line, sub + '.release', 'is {rel_time: t}, {abs_time: t} or '
                          '{task: key}')
            k = next(iter(rel))
            f['release'] = {k: (self.step_name(rel[k], line, sub + '.release') if k == 'task'
                                else self.expr(rel[k], line, f'{sub}.release.{k}'))}
        if kind in ('make_evaporate', 'make_finished') and not clause.endswith('.then'):
            self.fail(line, sub, 'is a consequence: put it under if_scheduled/then')
        return Constraint(kind, f, line)

    def step_name(self, value, line, clause) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(line, clause, 'needs a step key')
        return value

    def resource(self, r: Any, line: int, clause: str) -> Resource:
        if not (isinstance(r, list) and len(r) == 3 and isinstance(r[0], str)):
            self.fail(line, clause, 'a resource is [resource, state, time]')
        name, state, time = r
        if time not in RESOURCE_TIMES:
            self.fail(line, clause, f'time {time!r} is not one of {", ".join(RESOURCE_TIMES)}')
        if isinstance(state, bool):
            self.fail(line, clause, 'an unquoted on/off reads as a YAML boolean: write a '
                      "symbol as \"'on'\"")
        if state != VARIED:
            state = self.expr(state, line, clause + '.state')
        return Resource(name, state, time, line)

    # --- names -------------------------------------------------------------------------
    def check_names(self, spec: TaskSpec, d) -> None:
        steps = set(self.steps)
        for c in spec.constraints:
            self.check_constraint_keys(c, steps, spec.name)
        known: Set[str] = set(spec.parameters)
        for name, e in spec.declarations.items():
            self.need(e, known | {name} if name in spec.relations else known,
                      d['declarations'].key_lines[name], f'{spec.name}.declarations.{name}')
            known.add(name)
        known |= set(spec.monitors) | SCHEDULER_NAMES
        for name, e in spec.monitors.items():
            self.need(e, known, d['monitors'].key_lines[name], f'{spec.name}.monitors.{name}')
        known |= set(spec.relations)
        for name, e in spec.relations.items():
            self.need(e, known, d['relations'].key_lines[name],
                      f'{spec.name}.relations.{name}')
        for c in spec.constraints:
            self.check_constraint_names(c, known, spec.name)
        for r in spec.resources:
            if r.state != VARIED:
                self.need(r.state, known, r.line, f'{spec.name}.resources.{r.resource}')
        for s in spec.statements():
            where = f'{spec.name}.schema.{s.key}'
            if isinstance(s, Step):
                if s.action is not None:
                    self.need(s.action, known, s.line, where + '.action', actions=True)
                if s.duration is not None:
                    self.need(s.duration, known, s.line, where + '.duration')
                for k, v in s.do.items():
                    if k != 'op':
                        self.need(v, known, s.line, f'{where}.do.{k}')
            if isinstance(s, Repeat):
                for p in s.parts:
                    if isinstance(p, When):
                        self.need(p.change[1] if p.change else p.state, known, p.line,
                                  where + '.when')
                    elif isinstance(p, Times):
                        for e in (p.n if isinstance(p.n, tuple) else (p.n,)):
                            self.need(e, known, p.line, where + '.times')
                    elif isinstance(p, While):
                        self.need(p.condition, known, p.line, where + '.while')
        if spec.utility is not None:
            self.need(spec.utility, known | UTILITY_ARGUMENTS, d.key_lines['utility'],
                      f'{spec.name}.utility')

    def need(self, e: Expression, known: Set[str], line: int, clause: str,
             actions: bool = False) -> None:
        """Refuse a name that nothing defines, and (outside actions) an unknown function."""
        unknown = sorted(e.names - known - (e.calls if actions else set()))
        if unknown:
            self.fail(line, clause, f'{unknown[0]!r} is not a parameter, declaration or '
                      'monitor (a parameter never given)')
        if not actions:
            bad = sorted(e.calls - self.functions)
            if bad:
                self.fail(line, clause, f'{bad[0]}() is not a known function')

    def check_constraint_keys(self, c: Constraint, steps: Set[str], name: str) -> None:
        where = f'{name}.constraints ({c.kind})'
        refs: List[str] = []
        for k, v in c.fields.items():
            if k in ('precedes', 'follows', 'make_evaporate', 'make_finished'):
                refs.extend(v)
            elif k in ('deadline', 'may_start', 'after', 'state_requirement', 'tt',
                       'if_scheduled', 'if_not_scheduled'):
                refs.append(v)
            elif k == 'release' and 'task' in v:
                refs.append(v['task'])
            elif k == 'then':
                self.check_constraint_keys(v, steps, name)
        for r in refs:
            if r not in steps:
                self.fail(c.line, where, f'names unknown step {r!r}')

    def check_constraint_names(self, c: Constraint, known: Set[str], name: str) -> None:
        where = f'{name}.constraints ({c.kind})'
        for k, v in c.fields.items():
            if isinstance(v, Expression):
                self.need(v, known, c.line, where)
            elif isinstance(v, Constraint):
                self.check_constraint_names(v, known, name)
            elif isinstance(v, dict):
                for e in v.values():
                    if isinstance(e, Expression):
                        self.need(e, known | {'route'}, c.line, where, actions=True)


def _rekey(d, old, new) -> dict:
    out = _Map()
    out.line = getattr(d, 'line', 0)
    out.key_lines = {}
    for k, v in d.items():
        k2 = new if k == old else k
        out[k2] = v
        out.key_lines[k2] = d.key_lines.get(k, out.line) if hasattr(d, 'key_lines') else 0
    return out
