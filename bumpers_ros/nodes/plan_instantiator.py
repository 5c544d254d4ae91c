"""The ``plan_instantiator`` node: routes in, plans out (seed 1.4, 2.7.10; pipeline.md).

* ``/bumpers/route`` (latched ``bumpers/route/1``) -> ``/bumpers/plans`` (latched
  ``bumpers/plans/1``: ``goal_id``, the instantiated ``specs`` and one ``problem`` of domain
  ``robot`` for the whole route).
* ``/bumpers/events``: ``plans_published``, ``no_plan`` (the segment no specification covers:
  nothing is published), ``instantiation_failed``, ``malformed_message``.

Parameters: the shared ``plan_library`` (checked at start-up: a bad library makes the node
print the parser's ``file:line: clause: reason`` and exit 2), ``robot`` and ``deadline``
(s for the whole route; 0: the library's ``deadline_factor`` rule). A goal id already
answered is ignored (the latched topic replays the last route). Malformed input never stops
the node.
"""

import sys
import time

from std_msgs.msg import String

from bumpers_ros.instantiate import (instantiate, InstantiationError, LibraryError,
                                     load_library, NoPlan, PLANS_SCHEMA)
from bumpers_ros.nodes.common import BumpersNode, LATCHED, run, StartupError
from bumpers_ros.payload import encode, PayloadError
from bumpers_ros.world import load_robot, RobotConfigError

ROUTE_SCHEMA = 'bumpers/route/1'     # bumpers_ros.route.ROUTE_SCHEMA (not imported: slow)
ROUTE_TOPIC = '/bumpers/route'
PLANS_TOPIC = '/bumpers/plans'
MAX_DONE = 100          # goal ids remembered


class PlanInstantiator(BumpersNode):
    """Instantiates the plan library for every new route."""

    def __init__(self):
        super().__init__('plan_instantiator')
        self.declare_parameter('deadline', 0.0)
        try:
            self.library = load_library(self.plan_library_file())
            self.robot = load_robot(self.robot_file())
        except (LibraryError, RobotConfigError) as exc:
            raise StartupError(str(exc)) from None
        deadline = self.get_parameter('deadline').value
        if isinstance(deadline, bool) or not isinstance(deadline, (int, float)) or deadline < 0:
            raise StartupError(f'parameter deadline: must be a number >= 0 s, got {deadline!r}')
        self.deadline = float(deadline) or None
        self._done = []
        self._plans = self.create_publisher(String, PLANS_TOPIC, LATCHED)
        self.create_subscription(String, ROUTE_TOPIC, self._on_route, LATCHED)
        self.get_logger().info(f'plan_instantiator ready: {len(self.library.specs)} '
                               f'specifications from {self.library.source}')

    def _on_route(self, msg: String) -> None:
        route = self.receive(msg, ROUTE_SCHEMA, ROUTE_TOPIC, required=('goal_id', 'segments'))
        if route is None:
            return
        goal_id = route['goal_id']
        if not isinstance(goal_id, str) or not goal_id or len(goal_id) > 200:
            self.event('error', 'malformed_message', f'{ROUTE_TOPIC}: goal_id must be a '
                       'non-empty string', topic=ROUTE_TOPIC)
            return
        if goal_id in self._done:
            return
        self._done = (self._done + [goal_id])[-MAX_DONE:]
        t0 = time.perf_counter()
        try:
            plans = instantiate(route, self.library, self.robot, self.deadline)
            text = encode(PLANS_SCHEMA, **plans.payload())
        except NoPlan as exc:
            self.event('error', 'no_plan', f'goal {goal_id}: {exc}', goal_id=goal_id,
                       segment=exc.segment, reason=exc.reason)
            return
        except (InstantiationError, LibraryError, PayloadError, ValueError) as exc:
            self.event('error', 'instantiation_failed', f'goal {goal_id}: {exc}',
                       goal_id=goal_id, reason=str(exc))
            return
        except (KeyError, TypeError, IndexError, AttributeError) as exc:
            self.event('error', 'instantiation_failed', f'goal {goal_id}: malformed route '
                       f'({type(exc).__name__}: {exc})', goal_id=goal_id, reason=str(exc))
            return
        self._plans.publish(String(data=text))
        elapsed = time.perf_counter() - t0
        self.event('info', 'plans_published', f'goal {goal_id}: {len(plans.specs)} specs, '
                   f'{len(plans.problem["tasks"])} tasks in {elapsed * 1000:.0f} ms',
                   goal_id=goal_id, specs=len(plans.specs), tasks=len(plans.problem['tasks']),
                   seconds=round(elapsed, 4))


def main(args=None):
    sys.exit(run(PlanInstantiator, args))


if __name__ == '__main__':
    main()
