"""The whole pipeline over DDS: a goal on /bumpers/navigate runs through every node.

Route planner, plan instantiator, task scheduler, robot interpreter and simulator run as
processes.
What the robot achieves depends on the itinerary the scheduler writes (docs/interpreter.md,
"With the scheduler's itineraries"); these tests check that every goal is carried through
every node to an outcome with its reason and the robot stopped, that a collision is
reported as one, also after the task scheduler is restarted between two goals.
"""

import json

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.srv import GetPlan
import pytest
from ros_harness import stop
from std_msgs.msg import String
from std_srvs.srv import Trigger

pytestmark = pytest.mark.slow
NODES = ('route_planner', 'plan_instantiator', 'task_scheduler', 'robot_interpreter')


def _goal(x, y):
    req = GetPlan.Request()
    req.goal.header.frame_id = 'map'
    req.goal.pose.position.x, req.goal.pose.position.y = x, y
    return req


def _run_goal(ros, nodes, procs, routes, results, programs, x, y):
    known = {json.loads(r.data)['goal_id'] for r in routes}
    answer = ros.call(GetPlan, '/bumpers/navigate', _goal(x, y), timeout=60)
    assert answer.plan.poses, 'the route planner refused the goal'
    assert ros.wait_for(lambda: any(json.loads(r.data)['goal_id'] not in known
                                    for r in routes), 20)
    goal_id = [json.loads(r.data)['goal_id'] for r in routes
               if json.loads(r.data)['goal_id'] not in known][-1]
    done = lambda: any(json.loads(r.data)['goal_id'] == goal_id for r in results)  # noqa
    assert ros.wait_for(done, 300), {n: nodes.output(p)[-1500:] for n, p in procs.items()}
    res = [json.loads(r.data) for r in results if json.loads(r.data)['goal_id'] == goal_id][-1]
    progs = [json.loads(p.data) for p in programs if json.loads(p.data)['goal_id'] == goal_id]
    return goal_id, res, progs


def test_goals_run_through_every_node_also_after_a_scheduler_restart(nodes, ros):
    sim = nodes.start('simulator', map='second_left.yaml', seed=3, real_time_factor=20)
    procs = {'simulator': sim}
    for name in NODES:
        procs[name] = nodes.start(name, map='second_left.yaml')
    routes = ros.collect(String, '/bumpers/route', latched=True)
    results = ros.collect(String, '/bumpers/result', latched=True)
    programs = ros.collect(String, '/bumpers/program', latched=True)
    bumps = ros.collect(String, '/sim/collision')
    truth = ros.collect(Odometry, '/sim/ground_truth')
    belief = ros.collect(PoseStamped, '/bumpers/belief_pose')
    assert ros.wait_for(lambda: truth, 30)
    # no planning or interpreting node reads the truth (the graph, not the source, says so)
    assert ros.wait_for(lambda: set(NODES) <= set(ros.node.get_node_names()), 20)
    readers = {i.node_name for i in ros.node.get_subscriptions_info_by_topic(
        '/sim/ground_truth')}
    assert not readers & set(NODES), readers

    goal_id, res, progs = _run_goal(ros, nodes, procs, routes, results, programs, 24.75, 9.0)
    print('first goal:', res['outcome'], res['reason'])
    # with the scheduler's itineraries of today the robot may also touch a wall (see
    # docs/interpreter.md); the interpreter must end every goal with a reason, stopped
    assert res['outcome'] in ('arrived', 'plan_failed', 'collided'), res
    assert res['reason'] and res['distance'] > 1.0
    assert progs and 'LOOP' in progs[-1]['text'], res      # the scheduler's itinerary ran
    assert belief and belief[-1].header.frame_id == 'map'
    assert (res['outcome'] == 'collided') == bool(bumps), (res, [b.data for b in bumps])
    ros.spin_for(1.0)
    x0 = truth[-1].pose.pose.position.x
    ros.spin_for(1.0)
    assert abs(truth[-1].pose.pose.position.x - x0) < 0.01      # stopped

    # restart the task scheduler between two goals; the second goal is carried through
    stop(procs['task_scheduler'])
    procs['task_scheduler'] = nodes.start('task_scheduler', map='second_left.yaml')
    assert ros.call(Trigger, '/sim/reset', Trigger.Request()).success
    ros.spin_for(2.0)
    goal2, res2, progs2 = _run_goal(ros, nodes, procs, routes, results, programs, 28.5, 1.5)
    assert goal2 != goal_id and progs2, res2
    print('second goal:', res2['outcome'], res2['reason'])
    assert res2['outcome'] in ('arrived', 'plan_failed', 'collided'), res2
    assert all(p.poll() is None for p in procs.values())
