"""The domain-independent task scheduler of seed chapters 3 and 4 (docs/scheduler.md).

``load_problem(path)`` / ``parse_problem(doc)`` read a problem; ``solve(problem)`` returns a
:class:`Result` whose ``to_json()`` is the ``schedule --json`` document.
"""

from bumpers_ros.schedule.itinerary import Result
from bumpers_ros.schedule.problem import load_problem, parse_problem, parse_text, Problem, \
    ProblemError
from bumpers_ros.schedule.solver import simulate, solve

__all__ = ['load_problem', 'parse_problem', 'parse_text', 'Problem', 'ProblemError', 'Result',
           'simulate', 'solve']
