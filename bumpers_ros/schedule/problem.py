"""Scheduling problem files: YAML/JSON documents -> :class:`Problem` (docs/scheduler.md).

A problem names its domain; the domain module (``domains/<name>.py``) reads its own keys
and builds the state objects, everything else is the domain-independent part of TSL's
WITH-CONSTRAINTS: execution windows, durations, PRECEDES, relative MAY-START and DEADLINE,
disjunctive and conjunctive sets, IF-SCHEDULED / IF-NOT-SCHEDULED with MAKE-EVAPORATE and
MAKE-FINISHED, alternative plans and SO restrictions. Every error names the file, the entry
and the reason; nothing in a file is ever evaluated as code.
"""

from dataclasses import dataclass, field
import importlib
import json
import math
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import yaml

from bumpers_ros.payload import check_depth, PayloadError
from bumpers_ros.schedule.loops import Loop, parse_loops, parse_repeat, preprocess
from bumpers_ros.schedule.prerequisites import PrerequisiteObject
from bumpers_ros.schedule.resources import ActiveRestriction, Restriction
from bumpers_ros.schedule.sda import Conditional, SDA
from bumpers_ros.schedule.tasks import ExecutionWindow, Interval, Task

INF = math.inf
DOMAINS = ('places', 'vehicles', 'factory', 'baseball', 'physics', 'workcell', 'robot')
TOP_KEYS = ('domain', 'name', 'description', 'start', 'tasks', 'constraints', 'alternatives',
            'restrictions', 'options', 'meta', 'notes', 'loops')
TASK_KEYS = ('name', 'duration', 'may_start', 'deadline', 'windows', 'utility', 'after',
             'repeat', 'note')
OPTION_KEYS = ('improve', 'propagate', 'front', 'bushiness', 'backup', 'backup_factor',
               'thin', 'max_expansions', 'weights', 'strategy', 'optimize',
               'optimize_expansions', 'loops', 'time_limit')
STRATEGIES = ('best', 'depth', 'score')     # search.STRATEGIES (front orders, section 4.2.1)
MAX_TIME_LIMIT = 1e6            # s
BOOL_KEYS = ('improve', 'propagate', 'optimize', 'loops')
LIMIT_KEYS = ('front', 'bushiness', 'backup', 'backup_factor', 'thin', 'max_expansions',
              'optimize_expansions')
MAX_LIMIT = 10_000_000          # a search limit above this is a typo, not a plan
MAX_DEPTH = 100                 # nesting a problem document may have


class ProblemError(ValueError):
    """A malformed problem: ``source: entry: reason``."""

    def __init__(self, source: str, entry: str, reason: str):
        self.source, self.entry, self.reason = source, entry, reason
        super().__init__(f'{source}: {entry}: {reason}')


@dataclass
class Problem:
    """A scheduling problem ready for the search."""

    name: str
    domain_name: str
    domain: Any
    tasks: List[Task]
    pos: List[PrerequisiteObject]
    conditionals: List[Conditional]
    start_time: float = 0.0
    source: str = '<problem>'
    options: Dict[str, Any] = field(default_factory=dict)
    description: str = ''
    notes: Any = field(default_factory=dict)
    loops: List[Loop] = field(default_factory=list)      # chapter 5 (loops.py)

    def sda(self) -> SDA:
        """Return a fresh SDA over the problem's tasks and constraints."""
        return SDA(self.tasks, self.pos, self.conditionals, self.loops)


def load_problem(path) -> Problem:
    """Read a problem file (YAML or JSON); a bare name is looked up in config/problems/."""
    path = Path(path)
    if not path.is_file():
        from bumpers_ros.paths import share_dir
        candidate = share_dir() / 'config' / 'problems' / path
        if candidate.is_file():
            path = candidate
        elif candidate.with_suffix('.yaml').is_file():
            path = candidate.with_suffix('.yaml')
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ProblemError(str(path), 'file', exc.strerror or str(exc)) from None
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ProblemError(str(path), 'file', f'not UTF-8 text (byte 0x{data[exc.start]:02x} '
                                              f'at offset {exc.start})') from None
    return parse_text(text, str(path))


def parse_text(text: str, source: str = '<problem>') -> Problem:
    """Parse problem text, JSON or YAML (see :func:`read_document`)."""
    return parse_problem(read_document(text, source), source)


def read_document(text: str, source: str = '<problem>') -> Any:
    """Read JSON text as JSON (``1e-05`` is a number there), anything else as YAML.

    YAML is read with the C loader where PyYAML has it; a key given twice in one mapping is
    refused (YAML says keys are unique; PyYAML would keep the last), and so is nesting deeper
    than MAX_DEPTH levels. Every failure of either parser becomes a ProblemError.
    """
    json_error = None
    if text.lstrip()[:1] in ('{', '['):
        try:
            doc = json.loads(text, object_pairs_hook=_unique_pairs)
        except RecursionError:
            raise ProblemError(source, 'document', f'nested deeper than {MAX_DEPTH} levels') \
                from None
        except json.JSONDecodeError as exc:
            doc, json_error = _NOT_JSON, exc    # a YAML flow mapping, or broken JSON
        except ValueError as exc:           # e.g. an integer of 5000 digits
            raise ProblemError(source, 'document', f'cannot read ({exc})') from None
        if doc is not _NOT_JSON:
            return doc
    try:
        doc = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        if json_error is not None:
            raise ProblemError(source, f'line {json_error.lineno}',
                               f'not valid JSON ({json_error.msg} at column '
                               f'{json_error.colno}) nor YAML') from None
        mark = getattr(exc, 'problem_mark', None)
        # the C parser puts an error at the end of the stream on the line after the last
        where = f'line {min(mark.line + 1, text.count(chr(10)) + 1)}' if mark else 'document'
        raise ProblemError(source, where, f'not valid YAML ({getattr(exc, "problem", exc)})') \
            from None
    except RecursionError:
        raise ProblemError(source, 'document', f'nested deeper than {MAX_DEPTH} levels') \
            from None
    except (ValueError, TypeError, OverflowError) as exc:
        raise ProblemError(source, 'document', f'cannot read ({exc})') from None
    return doc


_NOT_JSON = object()


def _unique_pairs(pairs):
    """JSON object hook refusing a repeated key (json.loads keeps the last silently)."""
    doc = {}
    for key, value in pairs:
        if key in doc:
            raise ValueError(f'key {_shown(key)} is given twice in one object')
        doc[key] = value
    return doc


class _UniqueKeyLoader(getattr(yaml, 'CSafeLoader', yaml.SafeLoader)):
    """The safe YAML loader (C parser where available) refusing a repeated mapping key."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            if key_node.tag == 'tag:yaml.org,2002:merge':
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node)
            except TypeError:
                continue                    # unhashable: the base loader says so
            if first is not key_node:
                raise yaml.constructor.ConstructorError(
                    None, None, f'key {_shown(key)} is given twice (first on line '
                    f'{first.start_mark.line + 1})', key_node.start_mark)
        return super().construct_mapping(node, deep)


def _check_depth(doc: Any, source: str) -> None:
    """Refuse nesting deeper than MAX_DEPTH and integers beyond float range (no recursion)."""
    try:
        check_depth(doc, MAX_DEPTH)
    except PayloadError as exc:
        raise ProblemError(source, 'document', str(exc)) from None
    stack = [doc]
    while stack:
        value = stack.pop()
        if isinstance(value, dict):
            stack.extend(value.values())
        elif isinstance(value, list):
            stack.extend(value)
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > 1e308:
            raise ProblemError(source, 'document', f'the number {_shown(value, 40)} is too '
                                                   'large')


def parse_problem(doc: Mapping, source: str = '<problem>') -> Problem:
    """Build a Problem from a document; raise ProblemError naming the entry and reason."""
    _check_depth(doc, source)
    try:
        return _Parser(doc, source).problem()
    except ProblemError:
        raise
    except (TypeError, ValueError, KeyError, AttributeError, OverflowError) as exc:
        # a domain module met a value of the wrong type: still a malformed file, not a crash
        raise ProblemError(source, 'document', f'cannot read ({type(exc).__name__}: '
                                               f'{_shown(str(exc), 200)})') from None


def check_options(opts: Mapping) -> Dict[str, Any]:
    """Check solver options (file ``options:`` or node/CLI overrides); ValueError 'key: reason'.

    Booleans must be booleans, limits whole numbers in 1..MAX_LIMIT, ``strategy`` depth or
    best, ``weights`` a mapping of Table 6.2 factor names to finite numbers.
    """
    from bumpers_ros.schedule.rating import Weights
    out: Dict[str, Any] = {}
    for key, value in opts.items():
        if key not in OPTION_KEYS:
            raise ValueError(f'{key}: unknown option (allowed: {", ".join(OPTION_KEYS)})')
        if value is None and key in LIMIT_KEYS + ('optimize',):
            out[key] = None                     # the default
        elif key in BOOL_KEYS:
            if not isinstance(value, bool):
                raise ValueError(f'{key}: must be true or false, got {_shown(value)}')
            out[key] = value
        elif key in LIMIT_KEYS:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and \
                math.isfinite(value) and value == int(value) and 1 <= value <= MAX_LIMIT
            if not ok:
                raise ValueError(f'{key}: must be a whole number in 1..{MAX_LIMIT}, got '
                                 f'{_shown(value)}')
            out[key] = int(value)
        elif key == 'strategy':
            if value not in STRATEGIES:
                raise ValueError(f"strategy: must be 'depth' or 'best' (or 'score'), got "
                                 f'{_shown(value)}')
            out[key] = value
        elif key == 'time_limit':
            ok = value is None or (isinstance(value, (int, float)) and not isinstance(value, bool)
                                   and math.isfinite(value) and 0 < value <= MAX_TIME_LIMIT)
            if not ok:
                raise ValueError(f'time_limit: must be a number of seconds in (0, '
                                 f'{MAX_TIME_LIMIT:g}], got {_shown(value)}')
            out[key] = None if value is None else float(value)
        else:                                   # weights
            names = [f for f in Weights.__dataclass_fields__]
            if not isinstance(value, Mapping):
                raise ValueError(f'weights: must be a mapping of {", ".join(names)}')
            for name, w in value.items():
                if name not in names:
                    raise ValueError(f'weights.{_shown(name)}: unknown weight (known: '
                                     f'{", ".join(names)})')
                if isinstance(w, bool) or not isinstance(w, (int, float)) or \
                        not math.isfinite(w):
                    raise ValueError(f'weights.{name}: must be a finite number, got {_shown(w)}')
            out[key] = {name: float(w) for name, w in value.items()}
    return out


def _shown(value: Any, limit: int = 80) -> str:
    """Return repr(value) cut to ``limit`` characters (errors echo input, bounded)."""
    try:
        text = repr(value)
    except ValueError:                      # an int too long to print
        text = f'<{type(value).__name__} too large to show>'
    return text if len(text) <= limit else text[:limit] + '...'


class _Parser:
    def __init__(self, doc, source):
        self.doc, self.source = doc, source

    def fail(self, entry: str, reason: str):
        raise ProblemError(self.source, entry, reason)

    def problem(self) -> Problem:
        doc = self.doc
        if not isinstance(doc, Mapping):
            self.fail('document', 'must be a mapping with domain, name, start and tasks')
        self.unknown(doc, TOP_KEYS, '', extra=self.domain_module(doc).KEYS)
        module = self.module
        name = doc.get('name', Path(self.source).stem)
        if not isinstance(name, str) or not name:
            self.fail('name', f'must be a non-empty string, got {name!r}')
        start = doc.get('start', {})
        if not isinstance(start, Mapping):
            self.fail('start', "must be a mapping (time and the domain's initial state)")
        t0 = self.number(start.get('time', 0.0), 'start.time')
        domain = module.build(doc, start, self.fail)
        tasks = self.tasks(doc.get('tasks'), module, domain)
        names = {t.name for t in tasks}
        self.names = names
        if hasattr(domain, 'bind'):
            domain.bind(tasks)
        pos: Dict[Tuple[str, str], PrerequisiteObject] = {}
        extra_pos: List[PrerequisiteObject] = []
        conditionals: List[Conditional] = []
        for k, entry in enumerate(doc.get('tasks') or []):
            for before in self.names_list(entry.get('after', []), f'tasks[{k}].after'):
                self.add_po(pos, self.po(f'tasks[{k}].after', before, entry['name']),
                            f'tasks[{k}].after')
        for k, entry in enumerate(self.seq(doc.get('constraints', []), 'constraints')):
            self.constraint(entry, f'constraints[{k}]', pos, extra_pos, conditionals)
        for k, entry in enumerate(self.seq(doc.get('alternatives', []), 'alternatives')):
            conditionals.extend(self.alternatives(entry, f'alternatives[{k}]'))
        initial = []
        for k, entry in enumerate(self.seq(doc.get('restrictions', []), 'restrictions')):
            r, owner = self.restriction(entry, f'restrictions[{k}]')
            if owner is None:
                release = r.release
                until = INF
                if release and release[0] in ('rel-time', 'abs-time'):
                    until = t0 + release[1] if release[0] == 'rel-time' else release[1]
                initial.append(ActiveRestriction(r, t0, until))
            else:
                conditionals.append(Conditional(owner, restrictions=(r,),
                                                origin='restriction'))
        if initial:
            w = domain.initial_world
            domain.initial_world = w.evolve(restrictions=w.restrictions + tuple(initial))
        options = self.options(doc.get('options', {}))
        all_pos = extra_pos + list(pos.values())
        loops = self.loops(doc, module)
        if loops:
            tasks, all_pos = preprocess(loops, tasks, all_pos, self.fail)
        return Problem(name, doc['domain'], domain, tasks, all_pos,
                       conditionals, t0, self.source, options,
                       str(doc.get('description', '')), doc.get('notes') or {}, loops)

    def loops(self, doc, module) -> List[Loop]:
        """Loops of single tasks (``repeat:``) and groups (``loops:``), chapter 5."""
        out = []
        for k, entry in enumerate(doc.get('tasks') or []):
            if 'repeat' in entry:
                where = f'tasks[{k}] ({entry["name"]}).repeat'
                spec = parse_repeat(entry['repeat'], where, self.fail, module, entry['name'])
                out.append(Loop(entry['name'], [entry['name']], True, spec))
        grouped = parse_loops(doc.get('loops', []), 'loops', self.fail, self.names, module)
        taken = {lp.name for lp in out}
        for name, members, ordered, spec in grouped:
            if name in taken:
                self.fail(f'loops ({name}).name', 'names a loop twice (a task with repeat: '
                                                  'is a loop of its own name)')
            for m in members:
                if m in taken:
                    self.fail(f'loops ({name}).tasks', f'{m} already repeats on its own')
            taken.add(name)
            out.append(Loop(name, members, ordered or len(members) == 1, spec))
        return out

    # --- pieces ---------------------------------------------------------------------------

    def domain_module(self, doc):
        name = doc.get('domain')
        if name not in DOMAINS:
            if name is None:
                self.fail('domain', f'missing (one of {", ".join(DOMAINS)})')
            self.fail('domain', f'unknown domain {name!r} (known: {", ".join(DOMAINS)})')
        self.module = importlib.import_module(f'bumpers_ros.schedule.domains.{name}')
        return self.module

    def tasks(self, entries, module, domain) -> List[Task]:
        if not isinstance(entries, list) or not entries:
            self.fail('tasks', 'must be a non-empty list of tasks')
        out, seen = [], set()
        for k, entry in enumerate(entries):
            where = f'tasks[{k}]'
            if not isinstance(entry, Mapping):
                self.fail(where, 'must be a mapping with at least a name')
            name = entry.get('name')
            if not isinstance(name, str) or not name:
                self.fail(f'{where}.name', f'must be a non-empty string, got {name!r}')
            where = f'tasks[{k}] ({name})'
            if name in seen:
                self.fail(where, 'duplicate task name')
            seen.add(name)
            self.unknown(entry, TASK_KEYS, where, extra=module.TASK_KEYS)
            duration = self.interval(entry.get('duration', 0.0), f'{where}.duration')
            may_start = self.number(entry.get('may_start', -INF), f'{where}.may_start',
                                    allow_inf=True)
            deadline = self.number(entry.get('deadline', INF), f'{where}.deadline',
                                   allow_inf=True)
            windows = entry.get('windows')
            if windows is not None:
                if not isinstance(windows, list) or not windows:
                    self.fail(f'{where}.windows', 'must be a list of [start, end] pairs')
                for w in windows:
                    if (not isinstance(w, (list, tuple)) or len(w) != 2):
                        self.fail(f'{where}.windows', f'{w!r} is not a [start, end] pair')
                    lo, hi = (self.number(v, f'{where}.windows', allow_inf=True) for v in w)
                    if hi < lo:
                        self.fail(f'{where}.windows', f'window [{lo:g}, {hi:g}] ends before it '
                                                      'starts')
            try:
                window = ExecutionWindow.make(may_start if may_start > -INF else -INF,
                                              deadline, windows)
            except ValueError as exc:
                self.fail(f'{where}.windows', str(exc))
            if window.deadline < INF and duration.lower > window.deadline - max(
                    window.opens, -1e300):
                self.fail(where, f'duration {duration.lower:g} does not fit its window')

            def fail_task(entry_name, reason, where=where):
                self.fail(f'{where}.{entry_name}', reason)
            state = module.state(entry, domain, fail_task)
            out.append(Task(name, state, window, duration,
                            self.number(entry.get('utility', 0.0), f'{where}.utility')))
        return out

    def constraint(self, entry, where, pos, extra, conditionals):
        if not isinstance(entry, Mapping):
            self.fail(where, 'must be a mapping')
        kinds = [k for k in ('precedes', 'may_start', 'deadline', 'bounded', 'disjunctive',
                             'conjunctive', 'if_scheduled') if k in entry]
        if len(kinds) != 1:
            self.fail(where, 'needs exactly one of precedes, may_start, deadline, bounded, '
                             'disjunctive, conjunctive, if_scheduled')
        kind = kinds[0]
        allowed = {'precedes': ('precedes',),
                   'may_start': ('may_start', 'after', 'delay'),
                   'deadline': ('deadline', 'after', 'within'),
                   'bounded': ('bounded', 'delay', 'within'),
                   'disjunctive': ('disjunctive', 'gap'),
                   'conjunctive': ('conjunctive', 'within'),
                   'if_scheduled': ('if_scheduled', 'if_not_scheduled', 'also_scheduled',
                                    'make_evaporate', 'make_finished')}[kind]
        self.unknown(entry, allowed + ('note',), where)
        if kind == 'precedes':
            chain = self.names_list(entry['precedes'], f'{where}.precedes')
            if len(chain) < 2:
                self.fail(f'{where}.precedes', 'needs at least two tasks')
            for a, b in zip(chain, chain[1:]):
                self.add_po(pos, self.po(where, a, b), where)
        elif kind == 'may_start':
            b, a = self.task_name(entry['may_start'], where), self.task_name(
                entry.get('after'), f'{where}.after')
            d = self.number(entry.get('delay'), f'{where}.delay', low=0.0)
            self.add_po(pos, self.po(where, a, b, delay=d, origin='may-start'), where)
        elif kind == 'deadline':
            b, a = self.task_name(entry['deadline'], where), self.task_name(
                entry.get('after'), f'{where}.after')
            d = self.number(entry.get('within'), f'{where}.within', low=0.0)
            self.add_po(pos, self.po(where, a, b, delay=-INF, deadline=d,
                                     origin='deadline'), where)
        elif kind == 'bounded':
            pair = self.names_list(entry['bounded'], f'{where}.bounded')
            if len(pair) != 2:
                self.fail(f'{where}.bounded', 'needs [prerequisite, dependent]')
            d = self.number(entry.get('delay', 0.0), f'{where}.delay', low=0.0)
            w = self.number(entry.get('within', INF), f'{where}.within', allow_inf=True)
            if w < d:
                self.fail(where, f'within {w:g} is shorter than delay {d:g}')
            self.add_po(pos, self.po(where, pair[0], pair[1], delay=d, deadline=w,
                                     origin='may-start'), where)
        elif kind == 'disjunctive':
            group = self.names_list(entry['disjunctive'], f'{where}.disjunctive')
            gap = self.number(entry.get('gap', 0.0), f'{where}.gap', low=0.0)
            for a in group:
                for b in group:
                    if a != b:
                        k = len(extra)
                        extra.append(self.po(where, a, b, delay=gap, active=False,
                                             origin='disjunctive'))
                        conditionals.append(Conditional(a, activate=(k,),
                                                        origin='disjunctive'))
        elif kind == 'conjunctive':
            group = self.names_list(entry['conjunctive'], f'{where}.conjunctive')
            within = self.number(entry.get('within'), f'{where}.within', low=0.0)
            for a in group:
                for b in group:
                    if a != b:
                        k = len(extra)
                        extra.append(self.po(where, a, b, delay=-INF, deadline=within,
                                             active=False, origin='conjunctive'))
                        conditionals.append(Conditional(a, activate=(k,), unless=(b,),
                                                        origin='conjunctive'))
        else:
            owner = self.task_name(entry['if_scheduled'], f'{where}.if_scheduled')
            unless = self.names_list(entry.get('if_not_scheduled', []),
                                     f'{where}.if_not_scheduled')
            also = self.names_list(entry.get('also_scheduled', []), f'{where}.also_scheduled')
            evap = self.names_list(entry.get('make_evaporate', []), f'{where}.make_evaporate')
            fin = self.names_list(entry.get('make_finished', []), f'{where}.make_finished')
            if not evap and not fin:
                self.fail(where, 'needs make_evaporate or make_finished')
            conditionals.append(Conditional(owner, tuple(unless), tuple(also), tuple(evap),
                                            tuple(fin)))

    def alternatives(self, entry, where) -> List[Conditional]:
        if not isinstance(entry, Mapping) or 'plans' not in entry:
            self.fail(where, 'must be a mapping with plans: [[task, ...], ...]')
        self.unknown(entry, ('name', 'plans', 'note'), where)
        plans = entry['plans']
        if not isinstance(plans, list) or len(plans) < 2:
            self.fail(f'{where}.plans', 'needs at least two plans')
        plans = [self.names_list(p, f'{where}.plans[{k}]') for k, p in enumerate(plans)]
        out = []
        for k, plan in enumerate(plans):
            others = tuple(t for m, p in enumerate(plans) if m != k for t in p)
            for t in plan:
                out.append(Conditional(t, make_evaporate=others, origin='alternative'))
        return out

    def restriction(self, entry, where) -> Tuple[Restriction, Optional[str]]:
        if not isinstance(entry, Mapping):
            self.fail(where, 'must be a mapping')
        self.unknown(entry, ('name', 'property', 'filter', 'behaviour', 'trigger', 'release',
                             'note'), where)
        name = entry.get('name', where)
        prop = entry.get('property')
        if not isinstance(prop, str):
            self.fail(f'{where}.property', 'must name the restricted property')
        if ('filter' in entry) == ('behaviour' in entry):
            self.fail(where, 'needs exactly one action: filter or behaviour')
        action = 'filter' if 'filter' in entry else 'behaviour'
        rule = entry[action]
        if action == 'filter':
            ok = rule == 'unchanged' or (isinstance(rule, Mapping) and len(rule) == 1
                                         and next(iter(rule)) in ('in', 'not_in', 'equals'))
            if not ok:
                self.fail(f'{where}.filter', "must be 'unchanged' or one of {in: [...]}, "
                                             '{not_in: [...]}, {equals: value}')
        elif isinstance(rule, Mapping) and 'max_rate' in rule:
            self.number(rule['max_rate'], f'{where}.behaviour.max_rate', low=0.0)
        trigger, owner = None, None
        if 'trigger' in entry:
            t = entry['trigger']
            if not isinstance(t, Mapping) or not ({'if_scheduled', 'may_start'} & set(t)):
                self.fail(f'{where}.trigger', 'must be {if_scheduled: task} or '
                                              '{may_start: task, delay: d}')
            if 'if_scheduled' in t:
                owner = self.task_name(t['if_scheduled'], f'{where}.trigger')
                trigger = ('if-scheduled', owner, 0.0)
            else:
                owner = self.task_name(t['may_start'], f'{where}.trigger')
                trigger = ('may-start', owner, self.number(t.get('delay', 0.0),
                                                           f'{where}.trigger.delay', low=0.0))
        release = None
        if 'release' in entry:
            rel = entry['release']
            if not isinstance(rel, Mapping) or len(rel) != 1 or \
                    next(iter(rel)) not in ('task', 'rel_time', 'abs_time'):
                self.fail(f'{where}.release', 'must be {task: t}, {rel_time: s} or '
                                              '{abs_time: s}')
            key, value = next(iter(rel.items()))
            if key == 'task':
                release = ('task', self.task_name(value, f'{where}.release'))
            else:
                release = (key.replace('_', '-'), self.number(value, f'{where}.release'))
        return Restriction(str(name), prop, action, rule, trigger, release), owner

    def options(self, opts) -> Dict[str, Any]:
        if not isinstance(opts, Mapping):
            self.fail('options', 'must be a mapping')
        self.unknown(opts, OPTION_KEYS, 'options')
        try:
            return check_options(opts)
        except ValueError as exc:
            key, _, reason = str(exc).partition(': ')
            self.fail(f'options.{key}', reason)

    # --- helpers --------------------------------------------------------------------------

    def po(self, where, *args, **kwargs) -> PrerequisiteObject:
        try:
            return PrerequisiteObject(*args, **kwargs)
        except ValueError as exc:
            self.fail(where, str(exc))

    def add_po(self, pos, po: PrerequisiteObject, where):
        for n in (po.prerequisite, po.dependent):
            self.task_name(n, where)
        key = (po.prerequisite, po.dependent)
        old = pos.get(key)
        if old is not None:
            delay = max(old.delay, po.delay)
            deadline = min(old.deadline, po.deadline)
            if delay > deadline:
                self.fail(where, f'{key[0]} -> {key[1]}: delay {delay:g} exceeds deadline '
                                 f'{deadline:g}')
            origin = old.origin if po.origin == 'precedes' else po.origin
            po = self.po(where, key[0], key[1], delay, deadline, origin=origin)
        elif po.delay == -INF:
            po = self.po(where, key[0], key[1], 0.0, po.deadline, po.active,
                         origin=po.origin)
        try:
            pos[key] = po
        except ValueError as exc:
            self.fail(where, str(exc))

    def task_name(self, name, where) -> str:
        if not isinstance(name, str) or name not in self.names:
            self.fail(where, f'unknown task {name!r}')
        return name

    def names_list(self, value, where) -> List[str]:
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list):
            self.fail(where, f'must be a task name or a list of them, got {value!r}')
        return [self.task_name(v, where) for v in value]

    def seq(self, value, where):
        if not isinstance(value, list):
            self.fail(where, 'must be a list')
        return value

    def number(self, value, where, allow_inf=False, low=None) -> float:
        if isinstance(value, str) and allow_inf and value.strip().lower() in ('inf', '.inf'):
            return INF
        if isinstance(value, int) and not isinstance(value, bool):
            try:
                value = float(value)
            except OverflowError:
                self.fail(where, f'{_shown(value)} is too large')
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                math.isnan(value) or (not allow_inf and not math.isfinite(value)):
            self.fail(where, f'must be a {"" if allow_inf else "finite "}number, '
                             f'got {_shown(value)}')
        if low is not None and value < low:
            self.fail(where, f'must be >= {low:g}, got {value!r}')
        return float(value)

    def interval(self, value, where) -> Interval:
        if isinstance(value, (list, tuple)):
            if len(value) != 2:
                self.fail(where, f'must be a number or [lower, upper], got {value!r}')
            lo, hi = (self.number(v, where) for v in value)
        else:
            lo = hi = self.number(value, where)
        if lo < 0 or hi < lo:
            self.fail(where, f'needs 0 <= lower <= upper, got [{lo:g}, {hi:g}]')
        return Interval(lo, hi)

    def unknown(self, mapping, allowed: Sequence[str], where: str, extra: Sequence[str] = ()):
        for key in mapping:
            if key not in allowed and key not in extra:
                self.fail(f'{where}.{key}' if where else str(key),
                          f'unknown key (allowed: {", ".join(list(allowed) + list(extra))})')
