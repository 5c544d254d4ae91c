"""Instantiated specifications -> robot-domain scheduler tasks (seed 1.4, 2.7, 5.4).

A chosen specification with its plan variables becomes tasks of one ``domain: robot``
problem (robot_domain.md): a STEP is a task; a REPEAT of one STEP is a task with ``repeat:``
(WHEN CHANGE position d -> a spacing of d m, WHEN CHANGE lateral_drift e -> ``{drift: e}``,
TIMES -> ``times``, WHILE on a monitor -> the ``until`` event, a contingency -> the task run
when the bounds pass without the event); STATE-REQUIREMENTs become ``requires`` (sensor ->
head) and a loop's ``from`` / ``to``; PRECEDES/FOLLOWS, DEADLINE and MAY-START become task
keys or constraints; IF-SCHEDULED a MAKE-FINISHED b ends loop b with loop a (``while:
{loop: a}``); the utility is evaluated to the task's ``utility``.
"""

import ast
import math
from typing import Any, Callable, Dict, List, Mapping, Optional

from bumpers_ros.tsl import (After, Constraint, Contingency, Expression, ExpressionError,
                             Prog, Repeat, Step, TaskSpec, Times, When, While)

HEAD_RESOURCES = ('sensor', 'head')
EVENT_MONITORS = ('SONAR', 'OPENINGS', 'POSITION', 'GOAL')
_OPS = {ast.Eq: '==', ast.GtE: '>=', ast.Gt: '>=', ast.LtE: '<=', ast.Lt: '<='}


class InstantiationError(ValueError):
    """A specification cannot be instantiated; names file:line, spec, clause and reason."""


def _num(x: Any) -> Any:
    """Round floats for the problem document (millimetres, milliradians are plenty)."""
    if isinstance(x, float):                # numpy floats too: plain floats out
        return round(float(x), 4)
    if isinstance(x, (list, tuple)):
        return [_num(v) for v in x]
    if isinstance(x, dict):
        return {k: _num(v) for k, v in x.items()}
    return x


class SpecInstance:
    """One specification bound to its plan variables for one segment."""

    def __init__(self, spec: TaskSpec, env: Mapping[str, Any], prefix: str, segment: int,
                 state: Mapping[str, Any]):
        self.spec, self.prefix, self.segment = spec, prefix, segment
        self.state = dict(state)
        self.functions: Dict[str, Callable] = {'STATE': self._state}
        self.values: Dict[str, Any] = {}
        for p in spec.parameters:
            if p not in env:
                self.fail(spec.line, 'parameters', f'{p!r} is never given (no plan variable '
                          'of that name)')
            self.values[p] = env[p]
        for name, e in spec.declarations.items():
            self.values[name] = self.compute(e, f'declarations.{name}')
        self.tasks: Dict[str, dict] = {}
        self.constraints: List[dict] = []
        self.contingencies: set = set()

    def _state(self, resource: str) -> Any:
        if resource not in self.state:
            raise ExpressionError(f'STATE({resource!r}) is not known at instantiation')
        return self.state[resource]

    def fail(self, line: int, clause: str, reason: str):
        raise InstantiationError(f'{self.spec.source}:{line}: {self.spec.name}.{clause}: '
                                 f'{reason}')

    def compute(self, e: Expression, clause: str, line: int = 0, extra=None) -> Any:
        env = self.values if extra is None else {**self.values, **extra}
        try:
            return e.evaluate(env, self.functions)
        except ExpressionError as exc:
            self.fail(line or self.spec.line, clause, str(exc))

    def name(self, key: str) -> str:
        return f'{self.prefix}{key}'

    # --- the schema -----------------------------------------------------------------------
    def build(self) -> None:
        order: List[str] = []
        for s in self.spec.schema:
            order.extend(self.statement(s))
        for c in self.spec.constraints:
            self.constraint(c)
        self.windows()
        if self.spec.utility is not None:
            for key, task in self.tasks.items():
                u = self.compute(self.spec.utility, 'utility', extra={
                    'schedule': [], 'world': dict(self.state), 'time': 0.0, 'step': key})
                if isinstance(u, bool) or not isinstance(u, (int, float)) or not 0 <= u <= 100:
                    self.fail(self.spec.line, 'utility', f'must give 0..100, got {u!r}')
                task['utility'] = _num(float(u))

    def statement(self, s) -> List[str]:
        if isinstance(s, Step):
            self.tasks[s.key] = self.step_task(s)
            return [s.key]
        if isinstance(s, Prog):
            keys: List[str] = []
            for x in s.body:
                keys.extend(self.statement(x))
            self.constraints.append({'precedes': [self.name(k) for k in keys]})
            return keys
        return [self.repeat_task(s)]

    def step_task(self, s: Step, key: Optional[str] = None) -> dict:
        task: Dict[str, Any] = {'name': self.name(key or s.key), 'segment': self.segment}
        if s.duration is not None:
            d = self.compute(s.duration, f'schema.{s.key}.duration', s.line)
            if isinstance(d, bool) or not isinstance(d, (int, float)) or d < 0:
                self.fail(s.line, f'schema.{s.key}.duration', f'must be >= 0 s, got {d!r}')
            task['duration'] = _num(float(d))
        do = {}
        for k, v in s.do.items():
            do[k] = v if k == 'op' else _num(self.compute(v, f'schema.{s.key}.do.{k}', s.line))
        if do:
            task['do'] = do
        return task

    def repeat_task(self, r: Repeat) -> str:
        body = r.body
        if len(body) != 1 or not isinstance(body[0], Step):
            self.fail(r.line, f'schema.{r.key}', 'the robot domain repeats one STEP per REPEAT '
                      '(write one REPEAT per looped step)')
        step = body[0]
        task = self.step_task(step, key=r.key)
        rep: Dict[str, Any] = {'from': _num(self.state['position'])}
        for p in r.parts:
            if isinstance(p, When):
                if p.change is None:
                    self.fail(p.line, f'schema.{r.key}.when', 'the robot domain spaces loops '
                              'by (CHANGE position d) or (CHANGE lateral_drift e)')
                resource, amount = p.change
                by = self.compute(amount, f'schema.{r.key}.when', p.line)
                if isinstance(by, bool) or not isinstance(by, (int, float)) or by <= 0:
                    self.fail(p.line, f'schema.{r.key}.when', f'spacing must be > 0, got {by!r}')
                if resource == 'position':
                    rep['when'] = {'change': {'property': 'position', 'by': _num(by)}}
                elif resource == 'lateral_drift':
                    rep['when'] = {'change': {'property': 'position',
                                              'by': {'drift': _num(by)}}}
                else:
                    self.fail(p.line, f'schema.{r.key}.when', f'cannot space a loop by '
                              f'{resource!r} (position or lateral_drift)')
            elif isinstance(p, Times):
                if isinstance(p.n, tuple):
                    lo, hi = (self.compute(e, f'schema.{r.key}.times', p.line) for e in p.n)
                    rep['times'] = {'min': int(lo), 'max': int(hi)}
                else:
                    rep['times'] = int(self.compute(p.n, f'schema.{r.key}.times', p.line))
            elif isinstance(p, While):
                rep['until'] = self.event(p, r)
            elif isinstance(p, Contingency):
                self.tasks[p.step.key] = self.step_task(p.step)
                self.contingencies.add(p.step.key)
                rep['contingency'] = self.name(p.step.key)
            elif isinstance(p, After):
                t = self.step_task(p.step)
                t['after'] = [self.name(r.key)]
                self.tasks[p.step.key] = t
        until = rep.get('until') or {}
        if until.get('event') == 'position' and 'to' not in rep:
            rep['to'] = until['at']                 # the loop ends where the event is
        if until.get('event') == 'goal' and 'to' not in rep and 'window' in until:
            rep['to'] = until['window'][1]          # ... or where the goal may be at most
        task['repeat'] = rep
        self.tasks[r.key] = task
        return r.key

    def windows(self) -> None:
        """Give a far-wall event its loop's position range as window: where the wall may appear.

        Run after the STATE-REQUIREMENTs have set the loop's ``from`` and ``to``.
        """
        for t in self.tasks.values():
            rep = t.get('repeat') or {}
            until = rep.get('until') or {}
            if until.get('event') == 'far_wall' and 'window' not in until and 'to' in rep:
                until['window'] = [rep['from'], rep['to']]

    def event(self, w: While, r: Repeat) -> dict:
        """Turn (WHILE monitor op value) into the run-time event that ends the loop (5.4)."""
        clause = f'schema.{r.key}.while'
        tree = w.condition.tree
        if not (isinstance(tree, ast.Compare) and len(tree.ops) == 1
                and isinstance(tree.left, ast.Name) and tree.left.id in self.spec.monitors):
            self.fail(w.line, clause, 'the robot domain ends a loop on (WHILE (op monitor '
                      'value)), the monitor one of SONAR, OPENINGS, POSITION, GOAL')
        monitor = self.spec.monitors[tree.left.id].tree
        if not (isinstance(monitor, ast.Call) and monitor.func.id in EVENT_MONITORS):
            self.fail(w.line, clause, f'monitor {tree.left.id!r} is not one of '
                      f'{", ".join(EVENT_MONITORS)}')
        value = self.compute(Expression(ast.unparse(tree.comparators[0])), clause, w.line)
        args = [self.compute(Expression(ast.unparse(a)), clause, w.line) for a in monitor.args]
        kind = monitor.func.id
        if kind == 'SONAR':
            return {'event': 'far_wall', 'distance': _num(value)}
        if kind == 'OPENINGS':
            if len(args) != 4:
                self.fail(w.line, clause, 'OPENINGS(side, wall_distance, depth, window)')
            side, wall_distance, depth, window = args
            return {'event': 'opening', 'side': side, 'n': int(value), 'window': _num(window),
                    'wall_distance': _num(wall_distance), 'depth': _num(depth)}
        if kind == 'POSITION':
            return {'event': 'position', 'at': _num(value)}
        goal = self.values.get('goal') or {}
        out = {'event': 'goal', 'distance': _num(value)}
        if 'window' in goal:
            out['window'] = _num(goal['window'])
        return out

    # --- constraints -----------------------------------------------------------------------
    def task(self, key: str, c: Constraint) -> dict:
        if key not in self.tasks:
            self.fail(c.line, f'constraints ({c.kind})', f'{key!r} is not a task of the '
                      'robot problem (a step inside a REPEAT is its loop)')
        return self.tasks[key]

    def constraint(self, c: Constraint) -> None:
        k, f = c.kind, c.fields
        where = f'constraints ({k})'
        if k == 'true':
            return
        if k in ('precedes', 'follows'):
            keys = f[k] if k == 'precedes' else list(reversed(f[k]))
            for key in keys:
                self.task(self.key_of(key), c)
            self.constraints.append({'precedes': [self.name(self.key_of(x)) for x in keys]})
        elif k == 'state_requirement':
            self.state_requirement(c)
        elif k in ('deadline', 'may_start'):
            t = self.task(self.key_of(f[k]), c)
            if 'at' in f:
                t[k] = _num(float(self.compute(f['at'], where, c.line)))
            elif k == 'may_start' and f.get('from') == 'start':
                delay = self.compute(f['delay'], where, c.line)
                a = self.task(self.key_of(f['after']), c)
                if delay != 0 or 'repeat' not in t or 'repeat' not in a:
                    self.fail(c.line, where, 'MAY-START from the start of another step is '
                              'supported between loops with delay 0 (position order)')
                t['repeat']['from'] = max(t['repeat']['from'], a['repeat']['from'])
            else:
                amount = 'within' if k == 'deadline' else 'delay'
                self.task(self.key_of(f['after']), c)
                self.constraints.append({k: t['name'], 'after': self.name(self.key_of(
                    f['after'])), amount: _num(float(self.compute(f[amount], where, c.line)))})
        elif k == 'if_scheduled':
            self.conditional(c)
        else:
            self.fail(c.line, where, f'{k} is not used by the robot domain (TT, SO-RESTRICTION '
                      'and IF-NOT-SCHEDULED constraints are for the other domains)')

    def key_of(self, key: str) -> str:
        """Map a step key inside a REPEAT to the REPEAT (its task)."""
        if key in self.tasks:
            return key
        for s in self.spec.statements():
            if isinstance(s, Repeat) and any(isinstance(b, Step) and b.key == key
                                             for b in s.body):
                return s.key
        return key

    def conditional(self, c: Constraint) -> None:
        where = 'constraints (if_scheduled)'
        then = c.fields['then']
        a = self.key_of(c.fields['if_scheduled'])
        ta = self.task(a, c)
        if then.kind == 'make_finished':
            for b in then.fields['make_finished']:
                tb = self.task(self.key_of(b), c)
                if 'repeat' in tb and 'repeat' in ta:
                    tb['repeat']['while'] = {'loop': ta['name']}
                else:
                    self.constraints.append({'if_scheduled': ta['name'],
                                             'make_finished': [tb['name']]})
        elif then.kind == 'make_evaporate':
            names = [self.task(self.key_of(b), c)['name'] for b in then.fields['make_evaporate']]
            self.constraints.append({'if_scheduled': ta['name'], 'make_evaporate': names})
        else:
            self.fail(c.line, where, f'IF-SCHEDULED ... {then.kind} is not used by the robot '
                      'domain (MAKE-FINISHED, MAKE-EVAPORATE are)')

    def state_requirement(self, c: Constraint) -> None:
        """STATE-REQUIREMENT key (op (STATE r) [+- base] value): requires, from, to."""
        where = 'constraints (state_requirement)'
        key = self.key_of(c.fields['state_requirement'])
        t = self.task(key, c)
        tree = c.fields['test'].tree
        if not (isinstance(tree, ast.Compare) and len(tree.ops) == 1
                and type(tree.ops[0]) in _OPS):
            self.fail(c.line, where, 'is (op (STATE resource) value), op one of = >= <=')
        left, offset = tree.left, 0.0
        if isinstance(left, ast.BinOp) and isinstance(left.op, (ast.Add, ast.Sub)):
            base = float(self.compute(Expression(ast.unparse(left.right)), where, c.line))
            offset = base if isinstance(left.op, ast.Sub) else -base
            left = left.left
        if not (isinstance(left, ast.Call) and left.func.id == 'STATE' and len(left.args) == 1
                and isinstance(left.args[0], ast.Constant)):
            self.fail(c.line, where, "the left side is STATE('resource') [+- value]")
        resource = left.args[0].value
        value = float(self.compute(Expression(ast.unparse(tree.comparators[0])), where, c.line))
        op = _OPS[type(tree.ops[0])]
        if resource in HEAD_RESOURCES:
            if op != '==':
                self.fail(c.line, where, 'the head is required at one direction (=)')
            t.setdefault('requires', {})['head'] = _num(value)
        elif resource == 'position':
            at = value + offset
            if 'repeat' in t:
                if op == '==':
                    self.fail(c.line, where, 'a loop has a position range (>=, <=), not one')
                t['repeat']['from' if op == '>=' else 'to'] = _num(
                    max(at, t['repeat']['from']) if op == '>=' else at)
            else:
                if op != '==' and op != '>=':
                    self.fail(c.line, where, 'a step is required at a position (= or >=)')
                t.setdefault('requires', {})['position'] = _num(max(at, 0.0))
        else:
            self.fail(c.line, where, f'the robot domain has no resource {resource!r} '
                      '(sensor, position)')

    # --- the segment's boundary tasks ------------------------------------------------------
    def entry_tasks(self) -> List[dict]:
        """Tasks with no prerequisite inside the segment (they follow the previous one)."""
        afters = {n for c in self.constraints if 'precedes' in c for n in c['precedes'][1:]}
        return [t for k, t in self.tasks.items() if k not in self.contingencies
                and not t.get('after') and t['name'] not in afters]

    def exit_tasks(self) -> List[dict]:
        """Tasks nothing in the segment waits for (the next segment waits for them)."""
        before = {n for c in self.constraints if 'precedes' in c for n in c['precedes'][:-1]}
        before |= {a for t in self.tasks.values() for a in t.get('after', [])}
        out = [t for k, t in self.tasks.items() if k not in self.contingencies
               and t['name'] not in before]
        # a loop that runs while another runs ends with it: the other is the exit
        return [t for t in out if 'while' not in t.get('repeat', {})] or out


def share_drift_budget(tasks: List[dict], drift: Mapping[str, float]) -> Optional[float]:
    """Give every drift-spaced loop the smallest budget; count those that end at a position.

    The robot domain keeps each loop's own budget (robot_domain.md), but the closed loop
    on second_left stays clear of the walls with the smallest one, the most cautious
    (docs/instantiator.md). A loop that ends at ``to`` (not with another loop, nor on an
    event window) gets ``times``: its iterations within [from, to] at the slowest speed's
    spacing (e / bound, the fewest) and at the fastest's (the most). Returns the budget
    (None: no drift-spaced loop).
    """
    loops = [t['repeat'] for t in tasks if isinstance(
        ((t.get('repeat') or {}).get('when') or {}).get('change', {}).get('by'), dict)]
    if not loops:
        return None
    e = min(r['when']['change']['by']['drift'] for r in loops)
    for rep in loops:
        rep['when']['change']['by'] = {'drift': e}
        if 'times' in rep or 'while' in rep or 'to' not in rep:
            continue
        stretch = max(0.0, rep['to'] - rep['from'])       # iterations at from + k spacing
        lo = math.floor(stretch * min(drift.values()) / e + 1e-9) + 1
        hi = math.floor(stretch * max(drift.values()) / e + 1e-9) + 1
        rep['times'] = {'min': lo, 'max': max(lo, hi)}
    return e
