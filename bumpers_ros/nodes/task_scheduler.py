"""The ``task_scheduler`` node: scheduling problems in, itineraries out (docs/scheduler.md).

* ``/task_scheduler/problem`` (std_msgs/String: a problem document as YAML or JSON text,
  docs/scheduler.md) -> ``/task_scheduler/solution`` (String, JSON ``bumpers/solution/1``:
  the ``schedule --json`` document plus the request's ``name``, ``time_limit`` and
  ``solve_time``; a refusal is ``{feasible: false, error}``).
* ``/bumpers/plans`` (``bumpers/plans/1``: ``goal_id`` and ``problem``, a problem document
  of domain ``robot`` from the plan instantiator) -> ``/bumpers/schedule`` (latched,
  ``bumpers/schedule/1``: ``goal_id`` plus the same document, or the refusal).
* ``/task_scheduler/cancel`` (std_srvs/Trigger): end the running solve; its requester gets
  ``{feasible: false, error: "cancelled"}``.

Problems are solved one at a time in a worker process (``solve_worker``), so the node keeps
answering while it solves; problems that arrive meanwhile wait in a bounded queue
(``max_queue``), a solve longer than ``time_limit`` is ended. A malformed message or problem
is logged, published on ``/bumpers/events`` and answered; the node keeps serving.
"""

from collections import deque
from dataclasses import dataclass, field
import json
import math
import os
import queue
import subprocess
import sys
import threading
import time
from typing import Any, Deque, Dict, Optional

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock as RclpyClock, ClockType
from std_msgs.msg import String
from std_srvs.srv import Trigger

from bumpers_ros.nodes.children import describe_exit, die_with_parent
from bumpers_ros.nodes.common import (BumpersNode, LATCHED, run, SENSOR_QOS, SERVICE_QOS,
                                      StartupError)
from bumpers_ros.payload import clip, encode
from bumpers_ros.schedule.problem import check_options

SOLUTION_SCHEMA = 'bumpers/solution/1'
PLANS_SCHEMA = 'bumpers/plans/1'
SCHEDULE_SCHEMA = 'bumpers/schedule/1'
PROBLEM_TOPIC = '/task_scheduler/problem'
PLANS_TOPIC = '/bumpers/plans'
MAX_GOAL_ID = 200                # characters of a goal id
WORKER_RSS_LIMIT = 256 * 2 ** 20  # a worker that grew beyond this is replaced after its solve
SEARCH_SHARE = 0.9     # of time_limit the search itself may take (its own budget)
POLL_PERIOD = 0.05               # s between looks at the worker
# name: (type, low, low allowed, high); every parameter is checked when set (issue 7, item 8)
PARAMETERS = {'improve': (bool, None, None, None), 'propagate': (bool, None, None, None),
              'max_problem_bytes': (int, 1, True, 100_000_000),
              'time_limit': (float, 0.0, True, 1e6), 'max_queue': (int, 1, True, 10_000)}


@dataclass
class Job:
    """One problem waiting for, or in, the worker."""

    id: int
    topic: str                        # where it came from: the answer goes back there
    label: str                        # for events: problem or goal
    goal_id: Optional[str] = None
    work: Dict[str, Any] = field(default_factory=dict)     # text or doc, source
    started: float = 0.0              # monotonic time the worker got it
    time_limit: float = 0.0           # s, the node's time_limit when it started


class Worker:
    """The solver child process with its answer reader thread (no rclpy in the child)."""

    def __init__(self):
        env = dict(os.environ, PYTHONUNBUFFERED='1')
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'bumpers_ros.nodes.solve_worker'], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, env=env, text=True, encoding='utf-8',
            preexec_fn=die_with_parent)
        self.answers: 'queue.Queue[Optional[dict]]' = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                self.answers.put(json.loads(line))
            except ValueError:
                self.answers.put({'id': None, 'ok': False, 'kind': 'scheduler_failed',
                                  'message': 'worker: unreadable answer'})
        self.answers.put(None)            # EOF: the worker is gone

    def send(self, job: Job) -> None:
        """Hand a job to the (idle) worker."""
        self.proc.stdin.write(json.dumps({'id': job.id, **job.work}) + '\n')
        self.proc.stdin.flush()

    def rss(self) -> int:
        """Resident memory of the worker (bytes; 0 if unknown)."""
        try:
            with open(f'/proc/{self.proc.pid}/status') as f:
                for line in f:
                    if line.startswith('VmRSS:'):
                        return int(line.split()[1]) * 1024
        except (OSError, ValueError, IndexError):
            pass
        return 0

    def kill(self) -> None:
        """End the worker now (cancel, time limit, shutdown) and reap it."""
        if self.proc.poll() is None:
            self.proc.kill()
        try:
            self.proc.wait(5.0)
        except subprocess.TimeoutExpired:
            pass
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass


class TaskScheduler(BumpersNode):
    """Solves every problem it receives with the domain-independent scheduler."""

    def __init__(self):
        super().__init__('task_scheduler')
        self.declare_parameter('improve', True)
        self.declare_parameter('propagate', True)
        self.declare_parameter('max_problem_bytes', 2000000)
        self.declare_parameter('time_limit', 60.0, ParameterDescriptor(
            description='s of wall time a solve may take (0: no limit)', dynamic_typing=True))
        self.declare_parameter('max_queue', 10)
        for name in PARAMETERS:
            error = _check_parameter(name, self.get_parameter(name).value)
            if error:
                raise StartupError(f'parameter {error}')
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._solutions = self.create_publisher(String, '/task_scheduler/solution', SENSOR_QOS)
        self._schedule = self.create_publisher(String, '/bumpers/schedule', LATCHED)
        self._ids = 0
        self._pending: Deque[Job] = deque()
        self._running: Optional[Job] = None
        self._worker: Optional[Worker] = Worker()
        self.create_subscription(String, PROBLEM_TOPIC, self._on_problem, SENSOR_QOS)
        self.create_subscription(String, PLANS_TOPIC, self._on_plans, LATCHED)
        self.create_service(Trigger, '/task_scheduler/cancel', self._on_cancel,
                            qos_profile=SERVICE_QOS)
        # steady wall clock: with use_sim_time a missing or restarted /clock (a jump back to
        # 0) must not stall the worker's answers
        self.create_timer(POLL_PERIOD, self._poll,
                          clock=RclpyClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info('task_scheduler ready: /task_scheduler/problem, /bumpers/plans, '
                               '/task_scheduler/cancel')

    # --- parameters ---------------------------------------------------------------------
    def _param(self, name: str):
        return self.get_parameter(name).value

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            error = _check_parameter(p.name, p.value) if p.name in PARAMETERS else None
            if error:
                return SetParametersResult(successful=False, reason=error)
        return SetParametersResult(successful=True)

    def _options(self) -> Dict[str, bool]:
        return check_options({'improve': bool(self._param('improve')),
                              'propagate': bool(self._param('propagate'))})

    # --- inputs -------------------------------------------------------------------------
    def _too_large(self, msg: String, topic: str, goal_id=None) -> bool:
        limit = int(self._param('max_problem_bytes'))
        if len(msg.data) <= limit:
            return False
        self._refuse(topic, topic, f'{topic}: message of {len(msg.data)} bytes exceeds '
                                   f'max_problem_bytes {limit}', 'malformed_message', goal_id)
        return True

    def _on_problem(self, msg: String) -> None:
        if self._too_large(msg, PROBLEM_TOPIC):
            return
        self._enqueue(Job(0, PROBLEM_TOPIC, PROBLEM_TOPIC,
                          work={'text': msg.data, 'source': PROBLEM_TOPIC}))

    def _on_plans(self, msg: String) -> None:
        topic = PLANS_TOPIC
        if self._too_large(msg, topic):
            return
        payload = self.receive(msg, PLANS_SCHEMA, topic, required=('goal_id', 'problem'))
        if payload is None:
            return
        goal = payload['goal_id']
        if not isinstance(goal, str) or not goal or len(goal) > MAX_GOAL_ID:
            self.event('error', 'malformed_message', f'{topic}: goal_id must be a non-empty '
                       f'string of at most {MAX_GOAL_ID} characters, got {clip(goal, 60)!r}',
                       topic=topic)
            return
        if not isinstance(payload['problem'], dict):
            self._refuse(topic, f'goal {goal}', f'{topic}: problem must be an object',
                         'malformed_message', goal)
            return
        self._enqueue(Job(0, topic, f'goal {goal}', goal,
                          work={'doc': payload['problem'], 'source': f'{topic} goal {goal}'}))

    def _on_cancel(self, _req, resp):
        job = self._running
        if job is None:
            resp.success, resp.message = False, 'nothing is being solved'
            return resp
        self._restart_worker()
        self._refuse(job.topic, job.label, f'{job.label}: cancelled', 'cancelled', job.goal_id,
                     error='cancelled', level='warn')
        resp.success = True
        resp.message = f'cancelled {job.label}; {len(self._pending)} problem(s) still queued'
        return resp

    # --- the queue and the worker -------------------------------------------------------
    def _enqueue(self, job: Job) -> None:
        bound = int(self._param('max_queue'))
        if len(self._pending) >= bound:
            self._refuse(job.topic, job.label, f'{job.label}: queue full ({bound} problems '
                         'waiting, max_queue); refused', 'queue_full', job.goal_id)
            return
        self._ids += 1
        job.id = self._ids
        job.work['options'] = self._options()
        self._pending.append(job)
        self._dispatch()

    def _dispatch(self) -> None:
        if self._running is not None or not self._pending:
            return
        if self._worker is None or self._worker.proc.poll() is not None:
            self._restart_worker()
        job = self._pending.popleft()
        job.started = time.monotonic()
        job.time_limit = float(self._param('time_limit'))
        if job.time_limit > 0:
            # the search stops itself a little before the node would end the worker, and
            # answers with its best schedule so far (stats.status budget_exhausted)
            job.work['options']['time_limit'] = SEARCH_SHARE * job.time_limit
        self._running = job
        try:
            self._worker.send(job)
        except (OSError, ValueError) as exc:
            self._running = None
            self._restart_worker()
            self._refuse(job.topic, job.label, f'{job.label}: worker unavailable ({exc})',
                         'scheduler_failed', job.goal_id)

    def _restart_worker(self) -> None:
        if self._worker is not None:
            self._worker.kill()
        self._running = None
        self._worker = Worker()

    def _poll(self) -> None:
        worker, job = self._worker, self._running
        if worker is not None and job is not None:
            try:
                answer = worker.answers.get_nowait()
            except queue.Empty:
                answer = False
            if answer is None:              # the worker died under the job
                code = worker.proc.wait()
                self._restart_worker()
                self._refuse(job.topic, job.label, f'{job.label}: the solver process died '
                             f'({describe_exit(code)})', 'scheduler_failed', job.goal_id)
            elif answer and answer.get('id') == job.id:
                self._running = None
                self._answer(job, answer, time.monotonic() - job.started)
                if worker.rss() > WORKER_RSS_LIMIT:     # give a big solve's memory back
                    self._restart_worker()
            elif answer is False:
                limit = job.time_limit
                if limit > 0 and time.monotonic() - job.started > limit:
                    self._restart_worker()
                    self._refuse(job.topic, job.label, f'{job.label}: time limit of {limit:g} s '
                                 'reached', 'time_limit', job.goal_id,
                                 error=f'time limit of {limit:g} s reached', level='warn')
        self._dispatch()

    # --- outputs ------------------------------------------------------------------------
    def _answer(self, job: Job, answer: dict, seconds: float) -> None:
        if not answer.get('ok'):
            self._refuse(job.topic, job.label, answer.get('message', 'failed'),
                         answer.get('kind', 'scheduler_failed'), job.goal_id,
                         name=answer.get('name'), entry=answer.get('entry'),
                         reason=answer.get('reason'))
            return
        result, name = answer['result'], answer.get('name')
        extra = {'time_limit': job.time_limit,
                 'solve_time': round(seconds, 3)}
        if job.topic == PROBLEM_TOPIC:
            self._solutions.publish(String(data=encode(SOLUTION_SCHEMA, name=name, **result,
                                                       **extra)))
        else:
            self._schedule.publish(String(data=encode(SCHEDULE_SCHEMA, goal_id=job.goal_id,
                                                      **result, **extra)))
        feasible = bool(result.get('feasible'))
        finish = (result.get('finish') or {}).get('lower')
        what = f'goal {job.goal_id}' if job.goal_id is not None else name
        text = (f'finish {finish:g}' if feasible and isinstance(finish, (int, float))
                else str(result.get('reason', '')))
        self.event('info' if feasible else 'warn', 'solved' if feasible else 'infeasible',
                   f'{what}: {text} ({seconds:.2f} s)', problem=name, goal_id=job.goal_id)

    def _refuse(self, topic: str, label: str, message: str, kind: str,
                goal_id: Optional[str] = None, error: Optional[str] = None,
                level: str = 'error', name: Optional[str] = None, **extra) -> None:
        """Event plus a ``{feasible: false, error}`` answer where the requester listens."""
        fields = {k: v for k, v in extra.items() if v is not None}
        self.event(level, kind, message, topic=topic, goal_id=goal_id, problem=name, **fields)
        error = clip(error or message, 2000)
        if topic == PROBLEM_TOPIC:
            self._solutions.publish(String(data=encode(SOLUTION_SCHEMA, name=name,
                                                       feasible=False, error=error)))
        elif goal_id is not None:
            self._schedule.publish(String(data=encode(SCHEDULE_SCHEMA, goal_id=goal_id,
                                                      feasible=False, error=error)))

    def destroy_node(self):
        if getattr(self, '_worker', None) is not None:
            self._worker.kill()
            self._worker = None
        return super().destroy_node()


def _check_parameter(name: str, value) -> Optional[str]:
    """Say why ``value`` is no good for parameter ``name``; None if it is."""
    kind, low, _, high = PARAMETERS[name]
    if kind is bool:
        return None if isinstance(value, bool) else f'{name}: {value!r} must be true or false'
    number = isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(value) and (kind is float or value == int(value))
    if not number or value < low or value > high:
        what = 'a whole number' if kind is int else 'a number'
        return f'{name}: {value!r} must be {what} in {low:g}..{high:g}'
    return None


def main(args=None):
    """Run the node."""
    sys.exit(run(TaskScheduler, args))


if __name__ == '__main__':
    main()
