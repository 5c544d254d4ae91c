"""Compile the scheduler's itinerary (``bumpers/schedule/1``) into a robot program (1.3.2, 5.4).

"The Robot Interpreter assembles the final code for the robot from the instructions provided
by the Scheduler's plan." Transition steps become the state changes they stand for (the head
direction, the drive speed the scheduler chose, the route segment whose path to follow);
task steps pass their ``do:`` mapping through as one instruction (or a list of them); repeat
blocks become :class:`Loop` with their iteration bounds, their ``every`` spacing, their UNTIL
event and their contingency. docs/interpreter.md has the vocabulary.
"""

import math
from typing import Any, Dict, List, Optional

from bumpers_ros.interpret.program import Instruction, Loop, Node, OPS, Program, ProgramError

SCHEDULE_SCHEMA = 'bumpers/schedule/1'
ALIASES = {
    'make_steering_correction': 'steering_correction', 'correct_steering': 'steering_correction',
    'set_robot_speed': 'set_speed', 'set_robot_head': 'set_head',
    'set_robot_steering': 'set_steering', 'drive_off': 'stop', 'stop_drive': 'stop',
    'measure': 'measure_distance', 'plan_failed': 'fail',
}
EVENTS = ('opening', 'far_wall', 'position', 'goal')
HEAD_WAIT = 0.1             # s: a transition waiting longer for the head stops the drive
DRIVEN = ('turn', 'goal', 'stop_near_wall', 'follow')     # ops that drive on after such a stop


class CompileError(ProgramError):
    """The itinerary cannot be compiled: names the step (``steps[3].repeat.body[1]``) and why."""


def op_name(raw: Any, entry: str) -> str:
    """Normalise an op name (``make-steering-correction`` -> ``steering_correction``)."""
    if not isinstance(raw, str) or not raw.strip():
        raise CompileError(entry, f'op must be a name, got {raw!r}')
    name = raw.strip().lower().replace('-', '_').replace(' ', '_')
    return ALIASES.get(name, name)


SIDES = {'left': math.pi / 2, 'right': -math.pi / 2, 'ahead': 0.0}


def _side_angle(args: Dict[str, Any], step: Optional[dict], default: float = 0.0) -> float:
    """Return a look's head angle: its ``angle``, else the step's ``head``, else its side."""
    for v in (args.get('angle'), (step or {}).get('head')):
        if _num(v) is not None:
            return float(v)
    return SIDES.get(str(args.get('side', '')), default)


def expand(op: str, args: Dict[str, Any], step: Optional[dict],
           where: str) -> List[Instruction]:
    """Expand the instantiator's ops (instantiator.md) and the ``action:`` forms."""
    if op in ('wall_check', 'follow_wall'):
        return [Instruction('measure_distance', {'head': _side_angle(args, step)}),
                Instruction('steering_correction')]
    if op == 'look':
        return [Instruction('measure_distance', {'head': _side_angle(args, step)})]
    if op == 'orient':
        angles = args.get('angles') or []
        if not (isinstance(angles, list) and all(_num(a) is not None for a in angles)):
            raise CompileError(f'{where}.angles', f'{angles!r} is not a list of angles')
        return [Instruction('measure_distance', {'head': float(a)}) for a in angles]
    if op == 'course':
        d = _num(args.get('distance'))
        if d is None or d < 0:
            raise CompileError(f'{where}.distance', f'{args.get("distance")!r} is not m >= 0')
        return [Instruction('wait', {'distance': d, 'course': True})]
    if op == 'stop_near_wall' and 'distance' not in args:
        d = _num(args.get('max'))
        if d is None:
            raise CompileError(f'{where}.max', f'{args.get("max")!r} is not a distance in m')
        return [Instruction('stop_near_wall', {'distance': d,
                                               'head': _side_angle(args, step)})]
    if op == 'turn':
        out = {k: args[k] for k in ('angle', 'after', 'yaw', 'speed') if k in args}
        if 'angle' not in out and args.get('side') in ('left', 'right'):
            out['angle'] = SIDES[args['side']]
        return [Instruction('turn', out)]
    if op == 'follow' and 'speed' in args:      # turn onto the next path at a speed
        return [Instruction('set_speed', {'speed': args['speed']}),
                Instruction('follow', {'segment': args.get('segment')})]
    if op == 'goal':
        return [Instruction('goal', {k: args[k] for k in ('tolerance',) if k in args})]
    if op == 'stop' and 'reason' in args:
        return [Instruction('stop')]
    if op == 'scan':
        return [Instruction('scan', {k: args[k] for k in ('from', 'to', 'step') if k in args})]
    return [Instruction(op, args)]


def instruction_from(do: Any, entry: str, step: Optional[dict] = None) -> List[Instruction]:
    """Turn a ``do:`` mapping (or a list of them) into checked instructions."""
    items = do if isinstance(do, list) else [do]
    out = []
    for k, item in enumerate(items):
        where = f'{entry}[{k}]' if isinstance(do, list) else entry
        if not isinstance(item, dict):
            raise CompileError(where, f'must be a mapping with an op, got {type(item).__name__}')
        key = 'op' if 'op' in item else ('action' if 'action' in item else None)
        if key is None:
            raise CompileError(where, 'has no op (or action)')
        args = {a: v for a, v in item.items() if a != key}
        for ins in expand(op_name(item[key], where), args, step, where):
            if step:
                ins.step = step.get('_index')
                ins.segment = _int(step.get('segment'))
                ins.lower, ins.safe, ins.upper = (_num(step.get(k))
                                                  for k in ('lower', 'safe', 'upper'))
            try:
                out.append(ins.check(where))
            except CompileError:
                raise
            except ProgramError as exc:
                raise CompileError(exc.entry, exc.reason) from None
    return out


class _State:
    """The robot state the program has set so far, to emit only the changes."""

    def __init__(self):
        self.head: Optional[float] = None
        self.speed: Optional[float] = None
        self.drive = False
        self.held = False           # the drive is off only to wait for the head
        self.ever_held = False      # ... at some point (a loop's event may come there)
        self.segment: Optional[int] = None


def compile_schedule(doc: Dict[str, Any], route: Optional[Dict[str, Any]] = None) -> Program:
    """Compile a ``bumpers/schedule/1`` document; ``route`` (bumpers/route/1) adds the paths."""
    if not isinstance(doc, dict):
        raise CompileError('schedule', 'must be a mapping')
    if doc.get('feasible') is False:
        raise CompileError('schedule', f'the itinerary is infeasible: {doc.get("reason", "")}')
    steps = doc.get('steps')
    if not isinstance(steps, list) or not steps:
        raise CompileError('schedule.steps', 'must be a non-empty list')
    summary = doc.get('route')
    if not isinstance(summary, dict) or not isinstance(summary.get('segments'), list):
        raise CompileError('schedule.route', "must be the problem's route: entry with "
                           'segments (docs/pipeline.md)')
    state = _State()
    body = _compile_steps(rebase(steps, summary), 'steps', state)
    merged = merge_route(summary, route)
    finish = dict(doc.get('finish') or {})
    last = steps[-1] if isinstance(steps[-1], dict) else {}
    finish.setdefault('lower', _num(last.get('lower')))
    finish.setdefault('upper', _num(last.get('upper')))
    finish['safe'] = _num(last.get('safe'))
    return Program(str(doc.get('goal_id', '')), body, merged, finish)


def _offsets(summary: Dict[str, Any]) -> Dict[Any, float]:
    """Return each segment's planned_start less its start (instantiator.md, pipeline.md)."""
    out = {}
    for s in summary.get('segments') or []:
        if isinstance(s, dict) and _num(s.get('planned_start')) is not None and \
                _num(s.get('start')) is not None:
            out[s.get('index')] = float(s['planned_start']) - float(s['start'])
    return out


def rebase(steps: List[Any], summary: Dict[str, Any]) -> List[Any]:
    """Return the steps with each segment's positions from its start, not its planned_start.

    The instantiator plans a segment that follows a run-time event from the latest the event
    may come (its window's end); the executor measures positions from the segment's start,
    re-based where the event is seen, so a step's positions move back by the difference.
    """
    off = _offsets(summary)
    if not any(abs(v) > 1e-9 for v in off.values()):
        return steps

    def shift(step: Any, seg: Any) -> Any:
        if not isinstance(step, dict):
            return step
        seg = step.get('segment', seg)
        d = off.get(seg, 0.0)
        out = dict(step)
        for k in ('position', 'to', 'from'):
            if _num(out.get(k)) is not None:
                out[k] = float(out[k]) - d
        do = out.get('do')
        if isinstance(do, dict) and _num(do.get('max')) is not None:
            out['do'] = dict(do, max=float(do['max']) - d)
        rep = out.get('repeat')
        if out.get('kind') == 'repeat' and isinstance(rep, dict):
            body = rep.get('body') if isinstance(rep.get('body'), list) else []
            first = next((b.get('segment') for b in body if isinstance(b, dict)
                          and b.get('segment') is not None), seg)
            rep = dict(rep, body=[shift(b, first) for b in body])
            if isinstance(rep.get('contingency'), list):
                rep['contingency'] = [shift(b, first) for b in rep['contingency']]
            u = rep.get('until')
            if isinstance(u, dict):
                du = off.get(out.get('segment', first), 0.0)
                u = dict(u)
                if _num(u.get('at')) is not None:
                    u['at'] = float(u['at']) - du
                w = u.get('window')
                if isinstance(w, (list, tuple)) and len(w) == 2 and \
                        all(_num(x) is not None for x in w):
                    u['window'] = [float(w[0]) - du, float(w[1]) - du]
                rep['until'] = u
            out['repeat'] = rep
        return out

    return [shift(s, None) for s in steps]


def _compile_steps(steps: List[Any], entry: str, state: _State) -> List[Node]:
    out: List[Node] = []
    for i, step in enumerate(steps):
        where = f'{entry}[{i}]'
        if not isinstance(step, dict):
            raise CompileError(where, 'must be a mapping')
        step = dict(step, _index=i)
        kind = step.get('kind')
        seg = step.get('segment')
        if seg is not None:
            k = _int(seg)
            if k is None or k < 0:
                raise CompileError(f'{where}.segment', f'{seg!r} is not a segment index')
            if k != state.segment:
                state.segment = k
                out.append(Instruction('follow', {'segment': k}, step=i, segment=k))
        if kind == 'repeat':
            out.append(_compile_repeat(step, where, state))
            continue
        head = step.get('head')
        if head is not None:
            h = _num(head)
            if h is None:
                raise CompileError(f'{where}.head', f'{head!r} is not an angle in rad')
            if state.head is None or abs(h - state.head) > 1e-6:
                state.head = h
                out.append(Instruction('set_head', {'angle': h}, step=i, segment=state.segment))
        speed = step.get('?drive-speed')
        if speed is not None:
            v = _num(speed)
            if v is None or v < 0:
                raise CompileError(f'{where}.?drive-speed', f'{speed!r} is not a speed in m/s')
            if v == 0 and state.drive:
                state.drive = False
                out.append(Instruction('stop', step=i, segment=state.segment))
            elif v > 0 and (state.speed is None or abs(v - state.speed) > 1e-9):
                state.speed = v
                out.append(Instruction('set_speed', {'speed': v}, step=i,
                                       segment=state.segment))
            if v > 0 and not state.drive:
                state.drive = True
                out.append(Instruction('set_drive', {'on': True}, step=i,
                                       segment=state.segment))
            to = _num(step.get('to', step.get('position')))
            if v > 0 and kind == 'transition' and to is not None:
                # (drive to P): the step's position, metres along the route (robot_domain.md)
                out.append(Instruction('wait', {'position': to}, step=i,
                                       segment=state.segment))
                hold = _num(step.get('wait'))
                if hold is not None and hold > HEAD_WAIT:
                    # the robot stands still while the head turns on (robot_domain.md
                    # `wait`; Figure 1.14's (set robot-speed 0.0fps) (wait 10 seconds))
                    state.drive, state.held, state.ever_held = False, True, True
                    out.append(Instruction('stop', step=i, segment=state.segment))
        if kind == 'task' or 'do' in step:
            if 'do' not in step:
                raise CompileError(where, f'task {step.get("task", "")!r} has no do: mapping '
                                   "(the interpreter's instruction, docs/interpreter.md)")
            for ins in instruction_from(step['do'], f'{where}.do', step):
                if state.held and ins.op in DRIVEN:
                    # stopped for the head only: the driven op goes on at the speed set
                    out.append(Instruction('set_drive', {'on': True}, step=i,
                                           segment=state.segment))
                    state.drive, state.held = True, False
                _track(ins, state)
                out.append(ins)
        elif kind not in (None, 'transition'):
            raise CompileError(f'{where}.kind', f'{kind!r} is not task, transition or repeat')
    return out


def _track(ins: Instruction, state: _State) -> None:
    if ins.op == 'set_head':
        state.head = ins.args['angle'] if not isinstance(ins.args['angle'], str) else None
    elif ins.op == 'set_speed':
        state.speed = float(ins.args['speed'])
    elif ins.op in ('stop', 'stop_near_wall', 'home_steering'):
        state.drive = False
    elif ins.op == 'set_drive':
        state.drive, state.held = bool(ins.args['on']), False
    elif ins.op == 'measure_distance' and 'head' in ins.args:
        state.head = ins.args['head']


def _compile_repeat(step: Dict[str, Any], where: str, state: _State) -> Loop:
    rep = step.get('repeat')
    if not isinstance(rep, dict):
        raise CompileError(f'{where}.repeat', 'must be a mapping')
    body = rep.get('body')
    if not isinstance(body, list) or not body:
        raise CompileError(f'{where}.repeat.body', 'must be a non-empty list of steps')
    times = rep.get('times')
    if isinstance(times, dict):
        lo, hi = times.get('min', 0), times.get('max')
    elif times is None:
        lo, hi = 0, None
    else:
        lo, hi = times, times
    lo_i, hi_i = _int(lo), (None if hi is None else _int(hi))
    if lo_i is None or lo_i < 0 or (hi is not None and (hi_i is None or hi_i < lo_i)):
        raise CompileError(f'{where}.repeat.times', f'{times!r}: needs 0 <= min <= max')
    until = rep.get('until')
    if until is not None:
        if not isinstance(until, dict) or until.get('event') not in EVENTS:
            raise CompileError(f'{where}.repeat.until',
                               f'{until!r}: event must be one of {", ".join(EVENTS)}')
        win = until.get('window')
        if win is not None and not (isinstance(win, (list, tuple)) and len(win) == 2):
            raise CompileError(f'{where}.repeat.until.window', f'{win!r} is not [lo, hi]')
    if until is None and hi is None:
        raise CompileError(f'{where}.repeat', 'a loop needs times.max or an until event')
    every = rep.get('every')
    spacing = None
    if every is not None:
        if not isinstance(every, dict) or _num(every.get('by')) is None or \
                _num(every.get('by')) <= 0:
            raise CompileError(f'{where}.repeat.every', f'{every!r}: needs by > 0 (m)')
        spacing = _num(every['by'])
    seg0 = state.segment
    # every iteration starts from where the previous one left the head and the drive: the
    # body sets what it needs each time (the state before the loop holds for the first only)
    inner_state = _State()
    inner_state.segment = state.segment
    inner = _compile_steps(body, f'{where}.repeat.body', inner_state)
    cont: List[Node] = []
    if rep.get('contingency'):
        cstate = _State()
        cstate.segment = inner_state.segment
        cont = _compile_steps(rep['contingency'], f'{where}.repeat.contingency', cstate)
    # after a loop (ended on its event at any point of its body) nothing is known; if the
    # body stops for the head somewhere, the next op that drives turns the drive on again
    state.head, state.speed, state.drive = None, None, False
    state.held = state.held or inner_state.ever_held
    state.ever_held = state.ever_held or inner_state.ever_held
    state.segment = inner_state.segment
    loop = Loop(inner, dict(until) if until else None, (lo_i, hi_i), cont, step.get('_index'),
                seg0, _num(step.get('lower')), _num(step.get('safe')), _num(step.get('upper')),
                rep.get('iteration') if isinstance(rep.get('iteration'), dict) else None,
                spacing)
    return loop


def merge_route(summary: Dict[str, Any], route: Optional[Dict[str, Any]]) -> Dict[str, Any]:
    """Merge the problem's route entry with the route payload's segment paths, if known."""
    merged = dict(summary)
    segs = [dict(s) for s in summary.get('segments', [])]
    full = (route or {}).get('segments') or []
    for s in segs:
        k = _int(s.get('index'))
        if k is not None and 0 <= k < len(full):
            for key in ('path', 'max_length', 'min_length', 'landmark', 'openings', 'entry',
                        'exit', 'length', 'wall'):
                if key in full[k] and (key not in s or (key == 'wall' and
                                                        not isinstance(s[key], dict))):
                    s[key] = full[k][key]
        if isinstance(s.get('length'), (list, tuple)):
            lo, hi = s['length']
            s.setdefault('min_length', lo)
            s.setdefault('max_length', hi)
            nominal = full[k]['length'] if k is not None and 0 <= k < len(full) else \
                0.5 * (lo + hi)
            s['length'] = nominal
    merged['segments'] = segs
    if route:
        merged.setdefault('path', route.get('path'))
        merged.setdefault('length', route.get('length'))
        g = route.get('goal')
        if g is not None and 'goal' not in merged:
            merged['goal'] = g
    g = merged.get('goal')
    if isinstance(g, dict):
        merged['goal'] = (float(g.get('x', 0.0)), float(g.get('y', 0.0)))
    st = merged.get('start')
    if isinstance(st, dict):
        merged['start_pose'] = (float(st.get('x', 0.0)), float(st.get('y', 0.0)),
                                float(st.get('yaw', 0.0)))
    return merged


def _num(v) -> Optional[float]:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def _int(v) -> Optional[int]:
    if isinstance(v, bool):
        return None
    if isinstance(v, int):
        return v
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return None


__all__ = ['compile_schedule', 'CompileError', 'OPS', 'SCHEDULE_SCHEMA']
