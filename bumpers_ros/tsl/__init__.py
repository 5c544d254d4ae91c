"""The Task Specification Language of seed section 2.7, written as YAML (docs/tsl.md).

ROS-free: :func:`load_specs` / :func:`parse_specs` read specifications (every error names
file, line and clause), :func:`print_spec` prints them back, :class:`Expression` is the safe
expression evaluator (an AST whitelist; nothing is ever passed to eval or exec).
"""

from bumpers_ros.tsl.expr import Expression, ExpressionError
from bumpers_ros.tsl.parser import load_specs, parse_spec, parse_specs, TSLError
from bumpers_ros.tsl.printer import print_spec, print_specs, spec_doc
from bumpers_ros.tsl.spec import (After, Constraint, Contingency, Prog, Repeat, Resource,
                                  Step, TaskSpec, Times, VARIED, When, While)

__all__ = ['After', 'Constraint', 'Contingency', 'Expression', 'ExpressionError',
           'load_specs', 'parse_spec', 'parse_specs', 'print_spec', 'print_specs', 'Prog',
           'Repeat', 'Resource', 'spec_doc', 'Step', 'TaskSpec', 'Times', 'TSLError', 'VARIED',
           'When', 'While']
