"""The ``task_scheduler`` node: scheduling problems in, itineraries out (DESIGN.md 3, 8).

* ``/task_scheduler/problem`` (std_msgs/String: a problem document as YAML or JSON text,
  docs/scheduler.md) -> ``/task_scheduler/solution`` (String, JSON ``bumpers/solution/1``:
  the ``schedule --json`` document plus the request's ``name``).
* ``/bumpers/plans`` (``bumpers/plans/1``: ``goal_id`` and ``problem``, a problem document
  of domain ``robot`` from the plan instantiator) -> ``/bumpers/schedule`` (latched,
  ``bumpers/schedule/1``: ``goal_id`` plus the same document).

A malformed message or problem is logged and published on ``/bumpers/events``; the node
keeps serving.
"""

import sys

from std_msgs.msg import String

from bumpers_ros.nodes.common import BumpersNode, LATCHED, run, SENSOR_QOS
from bumpers_ros.payload import encode
from bumpers_ros.schedule import parse_problem, ProblemError, solve
from bumpers_ros.schedule.problem import parse_text

SOLUTION_SCHEMA = 'bumpers/solution/1'
PLANS_SCHEMA = 'bumpers/plans/1'
SCHEDULE_SCHEMA = 'bumpers/schedule/1'


class TaskScheduler(BumpersNode):
    """Solves every problem it receives with the domain-independent scheduler."""

    def __init__(self):
        super().__init__('task_scheduler')
        self.declare_parameter('improve', True)
        self.declare_parameter('propagate', True)
        self.declare_parameter('max_problem_bytes', 2000000)
        self._solutions = self.create_publisher(String, '/task_scheduler/solution', SENSOR_QOS)
        self._schedule = self.create_publisher(String, '/bumpers/schedule', LATCHED)
        self.create_subscription(String, '/task_scheduler/problem', self._on_problem,
                                 SENSOR_QOS)
        self.create_subscription(String, '/bumpers/plans', self._on_plans, LATCHED)
        self.get_logger().info('task_scheduler ready: /task_scheduler/problem, /bumpers/plans')

    def _options(self):
        return {'improve': bool(self.get_parameter('improve').value),
                'propagate': bool(self.get_parameter('propagate').value)}

    def _solve(self, problem):
        try:
            return solve(problem, **self._options())
        except Exception as exc:            # a solver bug must not take the node down
            self.event('error', 'scheduler_failed', f'{problem.name}: {exc!r}',
                       problem=problem.name)
            return None

    def _publish(self, publisher, schema: str, label: str, **fields) -> bool:
        """Encode and publish a payload; an unencodable result becomes an event."""
        try:
            publisher.publish(String(data=encode(schema, **fields)))
            return True
        except (TypeError, ValueError) as exc:
            self.event('error', 'scheduler_failed', f'{label}: cannot encode result ({exc})',
                       problem=label)
            return False

    def _on_problem(self, msg: String) -> None:
        topic = '/task_scheduler/problem'
        limit = int(self.get_parameter('max_problem_bytes').value)
        if len(msg.data) > limit:
            self.event('error', 'malformed_message',
                       f'{topic}: problem of {len(msg.data)} bytes exceeds {limit}')
            return
        try:
            problem = parse_text(msg.data, topic)
        except ProblemError as exc:
            self.event('error', 'bad_problem', str(exc), topic=topic, entry=exc.entry,
                       reason=exc.reason)
            self._publish(self._solutions, SOLUTION_SCHEMA, topic, name=None, feasible=False,
                          error=str(exc))
            return
        except Exception as exc:             # e.g. a YAML bomb: refuse, keep serving
            self.event('error', 'bad_problem', f'{topic}: cannot read problem ({exc!r})',
                       topic=topic)
            return
        result = self._solve(problem)
        if result is None:
            return
        if not self._publish(self._solutions, SOLUTION_SCHEMA, problem.name,
                             name=problem.name, **result.to_json()):
            return
        level = 'info' if result.feasible else 'warn'
        self.event(level, 'solved' if result.feasible else 'infeasible',
                   f'{problem.name}: ' + (f'finish {result.finish["lower"]:g}'
                                          if result.feasible else result.reason),
                   problem=problem.name)

    def _on_plans(self, msg: String) -> None:
        topic = '/bumpers/plans'
        payload = self.receive(msg, PLANS_SCHEMA, topic, required=('goal_id', 'problem'))
        if payload is None:
            return
        goal = payload['goal_id']
        if not isinstance(payload['problem'], dict):
            self.event('error', 'malformed_message', f'{topic}: problem must be an object',
                       goal_id=goal)
            return
        try:
            problem = parse_problem(payload['problem'], f'{topic} goal {goal}')
        except ProblemError as exc:
            self.event('error', 'bad_problem', str(exc), topic=topic, goal_id=goal,
                       entry=exc.entry, reason=exc.reason)
            return
        except Exception as exc:
            self.event('error', 'bad_problem', f'{topic}: cannot read problem ({exc!r})',
                       topic=topic, goal_id=goal)
            return
        result = self._solve(problem)
        if result is None:
            return
        if not self._publish(self._schedule, SCHEDULE_SCHEMA, problem.name, goal_id=goal,
                             **result.to_json()):
            return
        if not result.feasible:
            self.event('warn', 'infeasible', f'goal {goal}: {result.reason}', goal_id=goal)


def main(args=None):
    """Run the node."""
    sys.exit(run(TaskScheduler, args))


if __name__ == '__main__':
    main()
