"""The task scheduler's solver process: one JSON job a line in, one JSON answer a line out.

The ``task_scheduler`` node runs this module as a child process (``python -m
bumpers_ros.nodes.solve_worker``) so that a long solve never blocks the node: the node stays
responsive, a cancel or a time limit ends the solve by ending the process, and the memory of
a large solve goes back to the system (issue 7, item 12). No rclpy here.

Job: ``{"id", "source", "text": problem text | "doc": problem mapping, "options": {...}}``.
Answer: ``{"id", "ok": true, "name", "result": Result.to_json()}`` or ``{"id", "ok": false,
"kind": "bad_problem" | "scheduler_failed", "message", "entry"?, "reason"?}``.
"""

import json
import os
import signal
import sys
from typing import Any, Dict


def work(job: Dict[str, Any]) -> Dict[str, Any]:
    """Parse and solve one job; every failure becomes an answer, never an exception."""
    from bumpers_ros.schedule import parse_problem, ProblemError, solve
    from bumpers_ros.schedule.problem import parse_text
    source = str(job.get('source', '<problem>'))
    answer: Dict[str, Any] = {'id': job.get('id')}
    try:
        if 'text' in job:
            problem = parse_text(job['text'], source)
        else:
            problem = parse_problem(job['doc'], source)
    except ProblemError as exc:
        return {**answer, 'ok': False, 'kind': 'bad_problem', 'message': str(exc),
                'entry': exc.entry, 'reason': exc.reason}
    except Exception as exc:                # e.g. a YAML bomb: refuse, keep serving
        return {**answer, 'ok': False, 'kind': 'bad_problem',
                'message': f'{source}: cannot read problem ({exc!r})'[:2000]}
    try:
        result = solve(problem, **job.get('options', {}))
    except Exception as exc:                # a solver bug must not take the node down
        return {**answer, 'ok': False, 'kind': 'scheduler_failed', 'name': problem.name,
                'message': f'{problem.name}: {exc!r}'[:2000]}
    return {**answer, 'ok': True, 'name': problem.name, 'result': result.to_json()}


def main() -> int:
    """Serve jobs from stdin until it closes; answers go to the original stdout only."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # Ctrl-C is the node's; it ends us
    out = os.fdopen(os.dup(1), 'w')
    os.dup2(2, 1)                           # a stray print must not corrupt the protocol
    for line in sys.stdin:
        try:
            job = json.loads(line)
        except ValueError as exc:
            answer = {'id': None, 'ok': False, 'kind': 'scheduler_failed',
                      'message': f'worker: bad job line ({exc})'}
        else:
            answer = work(job)
        try:
            text = json.dumps(answer)
        except (TypeError, ValueError) as exc:
            text = json.dumps({'id': answer.get('id'), 'ok': False, 'kind': 'scheduler_failed',
                               'message': f'cannot encode the result ({exc})'})
        out.write(text + '\n')
        out.flush()
    return 0


if __name__ == '__main__':
    sys.exit(main())
