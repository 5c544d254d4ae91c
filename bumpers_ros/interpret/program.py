"""The robot program: instructions, loops, and the printer to Figure 1.14's notation (1.3.2).

A program is what the Robot Interpreter assembles from the scheduler's itinerary: a list of
:class:`Instruction` and :class:`Loop`. Each instruction is one of the ops in :data:`OPS`,
covering Figure 1.14 and the five activities of section 2.6.1; a loop repeats its body until
the run-time event of section 5.4 is seen, within the iteration bounds the scheduler gave,
and runs its contingency when the bounds pass without it. docs/interpreter.md lists every op
and its arguments. Units are SI inside; the printer shows feet, fps and degrees.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Dict, List, Optional, Sequence, Union

FOOT = 0.3048

# op -> (required args, optional args)
OPS: Dict[str, tuple] = {
    'set_speed': (('speed',), ()),                  # (set robot-speed 1.0fps)
    'set_drive': (('on',), ()),                     # (set drive on)
    'set_head': (('angle',), ()),                   # (set robot-head +90)
    'set_head_speed': (('speed',), ()),             # (set head-speed 18deg/sec)
    'set_steering': (('angle',), ()),               # (set robot-steering left)
    'home_steering': ((), ()),                      # (home-steering)
    'measure_distance': ((), ('head',)),            # (measure-distance)
    'steering_correction': ((), ('lookahead',)),    # (make-steering-correction)
    'wait': ((), ('seconds', 'distance', 'position', 'course')),   # (wait 4 seconds)
    'follow': (('segment',), ()),                   # (follow segment 1): the path to correct to
    'stop_near_wall': (('distance',), ('head', 'window', 'max', 'check', 'every')),  # 2.15
    'turn': ((), ('angle', 'after', 'yaw', 'speed')),   # (turn left 90): onto the next path
    'goal': ((), ('tolerance',)),                   # (goal): servo to the goal, drive off
    'scan': (('from', 'to'), ('step',)),            # (scan -90 +90): find a landmark
    'stop': ((), ()),                               # (set drive off), wait for the coast
    'fail': (('reason',), ()),                      # (plan-failed "...")
}


class ProgramError(ValueError):
    """A malformed instruction: names the entry, the op and the reason."""

    def __init__(self, entry: str, reason: str):
        self.entry, self.reason = entry, reason
        super().__init__(f'{entry}: {reason}')


@dataclass
class Instruction:
    """One primitive robot instruction (op and SI arguments); ``step`` is its itinerary index."""

    op: str
    args: Dict[str, Any] = field(default_factory=dict)
    step: Optional[int] = None
    segment: Optional[int] = None
    lower: Optional[float] = None
    safe: Optional[float] = None
    upper: Optional[float] = None

    def check(self, entry: str) -> 'Instruction':
        """Refuse an unknown op, a missing or unknown argument, or a non-finite number."""
        if self.op not in OPS:
            raise ProgramError(entry, f'unknown op {self.op!r} (known: {", ".join(OPS)})')
        required, optional = OPS[self.op]
        missing = [a for a in required if a not in self.args]
        if missing:
            raise ProgramError(entry, f'{self.op} needs {", ".join(missing)}')
        extra = [a for a in self.args if a not in required + optional]
        if extra:
            raise ProgramError(entry, f'{self.op} takes no {", ".join(sorted(extra))}')
        for k, v in self.args.items():
            if isinstance(v, bool) or k in ('reason', 'window'):
                continue
            if isinstance(v, (int, float)):
                if not math.isfinite(v):
                    raise ProgramError(entry, f'{self.op} {k}: {v!r} is not finite')
            elif not (k == 'angle' and v in ('left', 'right', 'straight')):
                raise ProgramError(entry, f'{self.op} {k}: {v!r} is not a number')
        if self.op == 'wait' and len(set(self.args) - {'course'}) != 1:
            raise ProgramError(entry, 'wait takes exactly one of seconds, distance, position')
        return self


@dataclass
class Loop:
    """LOOP body UNTIL event (section 5.4), within times [min, max] and its time bounds."""

    body: List[Union['Instruction', 'Loop']]
    until: Optional[Dict[str, Any]] = None
    times: Optional[tuple] = None               # (min, max) iterations; None: unbounded
    contingency: List[Union['Instruction', 'Loop']] = field(default_factory=list)
    step: Optional[int] = None
    segment: Optional[int] = None
    lower: Optional[float] = None
    safe: Optional[float] = None
    upper: Optional[float] = None
    iteration: Optional[Dict[str, float]] = None
    every: Optional[float] = None               # m of travel from one iteration to the next


Node = Union[Instruction, Loop]


@dataclass
class Program:
    """A compiled robot program for one goal, with the route it drives."""

    goal_id: str
    body: List[Node]
    route: Dict[str, Any] = field(default_factory=dict)
    finish: Dict[str, Optional[float]] = field(default_factory=dict)

    def count(self) -> int:
        """Instructions in the program text (loop bodies once)."""
        return _count(self.body)

    def text(self) -> str:
        """Return the program in Figure 1.14's notation."""
        return print_program(self.body)


def _count(nodes: Sequence[Node]) -> int:
    n = 0
    for x in nodes:
        n += 1 + (_count(x.body) + _count(x.contingency) if isinstance(x, Loop) else 0)
    return n


def _deg(angle) -> str:
    if isinstance(angle, str):
        return angle
    d = math.degrees(float(angle))
    return f'{d:+.0f}' if abs(d) >= 0.5 else '0'


def _ft(metres: float) -> str:
    return f'{float(metres) / FOOT:.1f}'


def instruction_text(ins: Instruction) -> str:
    """One instruction in the seed's notation (Figure 1.14)."""
    a, op = ins.args, ins.op
    if op == 'set_speed':
        return f'(set robot-speed {_ft(a["speed"])}fps)'
    if op == 'set_drive':
        return f'(set drive {"on" if a["on"] else "off"})'
    if op == 'set_head':
        return f'(set robot-head {_deg(a["angle"])})'
    if op == 'set_head_speed':
        return f'(set head-speed {math.degrees(float(a["speed"])):.0f}deg/sec)'
    if op == 'set_steering':
        return f'(set robot-steering {_deg(a["angle"])})'
    if op == 'home_steering':
        return '(home-steering)'
    if op == 'measure_distance':
        return '(measure-distance)' if 'head' not in a else \
            f'(measure-distance {_deg(a["head"])})'
    if op == 'steering_correction':
        return '(make-steering-correction)'
    if op == 'wait':
        if 'seconds' in a:
            return f'(wait {float(a["seconds"]):g} seconds)'
        if 'position' in a:
            return f'(wait until {_ft(a["position"])}ft)'
        return f'(wait {_ft(a["distance"])} feet)'
    if op == 'follow':
        return f'(follow-route segment {a["segment"]})'
    if op == 'stop_near_wall':
        return f'(stop-near-wall {_deg(a.get("head", 0.0))} {_ft(a["distance"])}ft)'
    if op == 'turn':
        ang = float(a.get('angle', 0.0))
        return f'(turn {"left" if ang >= 0 else "right"} {abs(math.degrees(ang)):.0f})'
    if op == 'goal':
        return '(stop-at-goal)'
    if op == 'scan':
        step = f' {_deg(a["step"])}' if 'step' in a else ''
        return f'(scan {_deg(a["from"])} {_deg(a["to"])}{step})'
    if op == 'stop':
        return '(set drive off)'
    if op == 'fail':
        return f'(plan-failed "{a["reason"]}")'
    return f'({op})'


def event_text(until: Optional[Dict[str, Any]]) -> str:
    """Print a loop's UNTIL condition in the seed's words: (at corridor), ..."""
    if not until:
        return '(never)'
    ev = until.get('event')
    win = until.get('window')
    where = f' {_ft(win[0])}..{_ft(win[1])}ft' if isinstance(win, (list, tuple)) and \
        len(win) == 2 else ''
    if ev == 'opening':
        return f'(at corridor {until.get("side", "left")} {until.get("n", 1)}{where})'
    if ev == 'far_wall':
        return f'(sees far-wall {_ft(until.get("distance", 0.0))}ft{where})'
    if ev == 'position':
        return f'(at position {_ft(until.get("at", 0.0))}ft)'
    if ev == 'goal':
        return f'(at goal{where})'
    return f'({ev})'


def print_program(nodes: Sequence[Node], indent: int = 0) -> str:
    """Print instructions and loops as Figure 1.14 does (LOOP ... UNTIL (event))."""
    pad = ' ' * indent
    lines: List[str] = []
    for x in nodes:
        if isinstance(x, Loop):
            bounds = ''
            if x.times:
                lo, hi = x.times
                bounds = f'{lo}..{hi if hi is not None else "?"} times'
            lines.append(f'{pad}(LOOP' + (f'{"":33};;; {bounds}' if bounds else ''))
            lines.append(print_program(x.body, indent + 4))
            lines.append(f'{pad} UNTIL {event_text(x.until)}'
                         + (')' if not x.contingency else ''))
            if x.contingency:
                lines.append(f'{pad} OTHERWISE')
                lines.append(print_program(x.contingency, indent + 4) + ')')
        else:
            lines.append(pad + instruction_text(x))
    return '\n'.join(s for s in lines if s)
