"""TSL task specifications as dataclasses (seed 2.7): clauses, constraints, plan schema.

A specification is ``(index name parameters [declarations] [monitors] [constraints]
[resources] [relations] plan-schema [utility])`` (2.7.1). Expressions are
:class:`~bumpers_ros.tsl.expr.Expression` objects; source lines are kept for messages but do
not take part in equality, so a printed and re-parsed specification equals the original.
"""

from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Optional, Tuple, Union

from bumpers_ros.tsl.expr import Expression

VARIED = '*varied*'
RESOURCE_TIMES = ('continuous', 'discontinuous', 'start', 'end', 'overall')   # 2.7.5


@dataclass
class Step:
    """(STEP key action): a primitive action (2.7.7); ``do`` is the interpreter's instruction."""

    key: str
    action: Optional[Expression] = None
    do: Dict[str, Any] = field(default_factory=dict)   # op: literal; other values: Expression
    duration: Optional[Expression] = None
    line: int = field(default=0, compare=False)


@dataclass
class Prog:
    """(PROG key step...): steps done in the order listed (Figure 2.17)."""

    key: str
    body: List['Statement'] = field(default_factory=list)
    line: int = field(default=0, compare=False)


@dataclass
class When:
    """(WHEN s) or (WHEN (CHANGE resource amount)): what must hold before each iteration."""

    state: Optional[Expression] = None
    change: Optional[Tuple[str, Expression]] = None
    line: int = field(default=0, compare=False)


@dataclass
class Times:
    """(TIMES n): repeat n times; ``n`` may be a [min, max] pair of expressions."""

    n: Union[Expression, Tuple[Expression, Expression]]
    line: int = field(default=0, compare=False)


@dataclass
class While:
    """(WHILE c): the loop ends at this point of the body when c becomes false."""

    condition: Expression
    line: int = field(default=0, compare=False)


@dataclass
class After:
    """(AFTER action) of Figure 2.15: what is done once when the loop has ended."""

    step: Step
    line: int = field(default=0, compare=False)


@dataclass
class Contingency:
    """What runs when a loop's iteration bound passes without its event (seed 5.4)."""

    step: Step
    line: int = field(default=0, compare=False)


@dataclass
class Repeat:
    """(REPEAT key [WHEN s] [TIMES n] [WHILE c] step...): the parts in any order (Fig. 2.18)."""

    key: str
    parts: List[Union[When, Times, While, After, Contingency, 'Statement']] = field(
        default_factory=list)
    line: int = field(default=0, compare=False)

    @property
    def body(self) -> List['Statement']:
        """Return the STEPs, PROGs and REPEATs of the loop, in order."""
        return [p for p in self.parts if isinstance(p, (Step, Prog, Repeat))]

    def clauses(self, kind) -> list:
        """Return the parts of one kind (When, Times, While, After, Contingency)."""
        return [p for p in self.parts if isinstance(p, kind)]


Statement = Union[Step, Prog, Repeat]


@dataclass
class Constraint:
    """One WITH-CONSTRAINTS entry (2.7.8, Figure 3.7).

    ``kind`` is one of :data:`CONSTRAINT_KINDS`; ``fields`` holds its arguments: step keys
    (str), lists of keys, expressions, and for the conditional kinds ``then`` (a Constraint).
    """

    kind: str
    fields: Dict[str, Any] = field(default_factory=dict)
    line: int = field(default=0, compare=False)


# kind -> (required fields, optional fields); the parser checks the YAML against it.
CONSTRAINT_KINDS: Dict[str, Tuple[Tuple[str, ...], Tuple[str, ...]]] = {
    'precedes': (('precedes',), ()),
    'follows': (('follows',), ()),
    'true': (('true',), ()),
    'deadline': (('deadline',), ('at', 'within', 'after')),
    'may_start': (('may_start',), ('at', 'delay', 'after', 'from')),
    'state_requirement': (('state_requirement', 'test'), ()),
    'tt': (('tt', 'fact'), ()),
    'if_scheduled': (('if_scheduled', 'then'), ()),
    'if_not_scheduled': (('if_not_scheduled', 'then'), ()),
    'make_evaporate': (('make_evaporate',), ()),
    'make_finished': (('make_finished',), ()),
    'so_restriction': (('so_restriction', 'action', 'release'), ()),
}


@dataclass
class Resource:
    """(resource state time) of WITH-RESOURCES (2.7.5); state is an Expression or *varied*."""

    resource: str
    state: Union[str, Expression]
    time: str
    line: int = field(default=0, compare=False)


@dataclass
class TaskSpec:
    """One task specification (2.7.1): the clauses of Figures 2.15 and 2.23."""

    index: str
    name: str
    parameters: List[str] = field(default_factory=list)
    declarations: Dict[str, Expression] = field(default_factory=dict)
    monitors: Dict[str, Expression] = field(default_factory=dict)
    constraints: List[Constraint] = field(default_factory=list)
    resources: List[Resource] = field(default_factory=list)
    relations: Dict[str, Expression] = field(default_factory=dict)
    schema: List[Statement] = field(default_factory=list)
    utility: Optional[Expression] = None
    description: str = ''
    source: str = field(default='<tsl>', compare=False)
    line: int = field(default=0, compare=False)

    def statements(self) -> Iterator[Statement]:
        """Yield every STEP, PROG and REPEAT of the schema, depth first."""
        stack = list(reversed(self.schema))
        while stack:
            s = stack.pop()
            yield s
            if isinstance(s, Prog):
                stack.extend(reversed(s.body))
            elif isinstance(s, Repeat):
                stack.extend(reversed(s.body))
                stack.extend(a.step for a in reversed(s.clauses((After, Contingency))))

    def keys(self) -> Dict[str, Statement]:
        """Return every statement by its key."""
        return {s.key: s for s in self.statements()}

    def preconditions(self) -> List[Expression]:
        """Return the TRUE constraints' expressions (used to choose among schemas, 2.7.10)."""
        return [c.fields['true'] for c in self.constraints if c.kind == 'true']
