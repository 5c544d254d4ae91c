"""The plan instantiator (seed 1.4, 2.6, 2.7.10): route segments -> one robot problem.

ROS-free. :func:`instantiate` chooses a specification of the plan library for every segment
of a ``bumpers/route/1`` payload, computes its plan variables and emits one scheduling
problem of domain ``robot`` for the whole route, with the instantiated specifications for
people: the ``bumpers/plans/1`` payload (docs/instantiator.md, docs/pipeline.md).
"""

from bumpers_ros.instantiate.emit import InstantiationError
from bumpers_ros.instantiate.instantiator import (instantiate, NoPlan, Plans, PLANS_SCHEMA,
                                                  route_summary)
from bumpers_ros.instantiate.library import LibraryError, load_library, PlanLibrary
from bumpers_ros.instantiate.variables import plan_variables, robot_figures

__all__ = ['instantiate', 'InstantiationError', 'LibraryError', 'load_library', 'NoPlan',
           'plan_variables', 'PlanLibrary', 'Plans', 'PLANS_SCHEMA', 'robot_figures',
           'route_summary']
