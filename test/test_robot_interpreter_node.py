"""The ``robot_interpreter`` node over DDS with the ``simulator`` node (issue 11).

The itinerary is published directly (the test fixture's hand-built ``bumpers/schedule/1`` for
a real route from the route planner), so these tests do not depend on the scheduler; the
pipeline tests (test_closed_loop_pipeline.py) run every node.
"""

import json
import math
import time

from interpret_fixtures import itinerary, plan_route
from nav_msgs.msg import Odometry
import pytest
from ros_harness import stop
from std_msgs.msg import String
from std_srvs.srv import Trigger

from bumpers_ros.payload import encode

pytestmark = pytest.mark.slow
RTF = 10          # joint_states every 0.1 s of sim time (the simulator: once per 10 ms tick)


def _docs(goal_id):
    m, route = plan_route('maps/second_left.yaml', 'lab', goal_id=goal_id)
    return m, json.loads(encode('bumpers/route/1', **route)), itinerary(route, m)


def _results(msgs, goal_id):
    out = [json.loads(x.data) for x in msgs]
    return [r for r in out if r.get('goal_id') == goal_id]


def _send(ros, route_pub, sched_pub, route, sched, settle=0.3):
    """Publish a goal's route, then (once it has settled) its schedule."""
    route_pub.publish(String(data=json.dumps(route)))
    ros.spin_for(settle)
    sched_pub.publish(String(data=json.dumps(sched)))


def _start(nodes, amount):
    sim = nodes.start('simulator', map='second_left.yaml', seed=3, real_time_factor=RTF,
                      uncertain_amounts=f'second_corridor={amount}')
    interp = nodes.start('robot_interpreter', map='second_left.yaml')
    return sim, interp


@pytest.mark.parametrize('amount', [1.5])
def test_closed_loop_over_topics_reaches_the_lab(nodes, ros, amount):
    sim, interp = _start(nodes, amount)
    results = ros.collect(String, '/bumpers/result', latched=True)
    status = ros.collect(String, '/bumpers/status')
    program = ros.collect(String, '/bumpers/program', latched=True)
    events = ros.collect(String, '/bumpers/events')
    truth = ros.collect(Odometry, '/sim/ground_truth')
    route_pub = ros.publisher(String, '/bumpers/route', latched=True)
    sched_pub = ros.publisher(String, '/bumpers/schedule', latched=True)
    assert ros.wait_for(lambda: truth and sched_pub.get_subscription_count(), 20), \
        nodes.output(interp)
    m, route, sched = _docs('g-topics')
    _send(ros, route_pub, sched_pub, route, sched, settle=0.5)
    assert ros.wait_for(lambda: _results(results, 'g-topics'), 240), nodes.output(interp)
    res = _results(results, 'g-topics')[-1]
    ros.spin_for(1.0)
    p = truth[-1].pose.pose.position
    lab = m.places['lab']
    err = math.hypot(p.x - (lab.x + amount), p.y - lab.y)
    assert res['outcome'] == 'arrived', (res, nodes.output(interp)[-3000:])
    assert err <= 0.5, (err, res)
    assert program and 'LOOP' in json.loads(program[-1].data)['text']
    st = [json.loads(x.data) for x in status]
    assert st and {'phase', 'position', 'progress', 'eta', 'belief'} <= set(st[-1])
    assert max(s['progress'] for s in st) > 0.9
    # what the robot noticed reaches /bumpers/events: the second left corridor's opening
    seen = [json.loads(e.data) for e in events]
    seen = [e['observation'] for e in seen if e['kind'] == 'observation']
    assert any(o['kind'] == 'opening' and o.get('group') == 'second_corridor'
               for o in seen), seen


def test_cancel_stops_the_robot_and_bad_payloads_are_survived(nodes, ros):
    sim, interp = _start(nodes, 0.0)
    results = ros.collect(String, '/bumpers/result', latched=True)
    events = ros.collect(String, '/bumpers/events')
    truth = ros.collect(Odometry, '/sim/ground_truth')
    route_pub = ros.publisher(String, '/bumpers/route', latched=True)
    sched_pub = ros.publisher(String, '/bumpers/schedule', latched=True)
    assert ros.wait_for(lambda: truth and sched_pub.get_subscription_count(), 20)
    # malformed input on both pipeline topics: logged as events, the node keeps serving
    for bad in ('not json', '{"schema": "bumpers/schedule/1"}', json.dumps(
            {'schema': 'bumpers/schedule/1', 'goal_id': 'bad', 'steps': [{'kind': 'task',
                                                                         'do': {'op': 'fly'}}],
             'route': {'segments': []}})):
        sched_pub.publish(String(data=bad))
        route_pub.publish(String(data=bad))
        ros.spin_for(0.3)
    assert ros.wait_for(lambda: any(r.get('goal_id') == 'bad' for r in
                                    (json.loads(x.data) for x in results)), 10)
    bad = _results(results, 'bad')[-1]
    assert bad['outcome'] == 'plan_failed' and 'unknown op' in bad['reason']
    assert any(json.loads(e.data)['kind'] == 'malformed_message' for e in events)
    m, route, sched = _docs('g-cancel')
    _send(ros, route_pub, sched_pub, route, sched)
    moved = lambda: truth and truth[-1].pose.pose.position.x > 5.0  # noqa: E731
    assert ros.wait_for(moved, 60), nodes.output(interp)
    # a second goal while one runs is refused with the reason
    other = dict(sched, goal_id='g-second')
    sched_pub.publish(String(data=json.dumps(other)))
    assert ros.wait_for(lambda: _results(results, 'g-second'), 10)
    assert _results(results, 'g-second')[-1]['outcome'] == 'refused'
    answer = ros.call(Trigger, '/bumpers/cancel', Trigger.Request())
    assert answer.success, answer.message
    assert ros.wait_for(lambda: _results(results, 'g-cancel'), 10)
    assert _results(results, 'g-cancel')[-1]['outcome'] == 'cancelled'
    ros.spin_for(2.0)                 # a few sim seconds at RTF 20: the coast is over
    x0 = truth[-1].pose.pose.position.x
    ros.spin_for(1.0)
    assert abs(truth[-1].pose.pose.position.x - x0) < 0.01
    assert interp.poll() is None


def test_no_planning_or_interpreting_node_reads_ground_truth(nodes, ros):
    nodes.start('robot_interpreter', map='second_left.yaml')
    nodes.start('route_planner', map='second_left.yaml')
    deadline = time.monotonic() + 20
    names = set()
    while time.monotonic() < deadline and not {'robot_interpreter', 'route_planner'} <= names:
        ros.spin_for(0.3)
        names = set(ros.node.get_node_names())
    assert {'robot_interpreter', 'route_planner'} <= names
    ros.spin_for(1.0)
    subs = ros.node.get_subscriptions_info_by_topic('/sim/ground_truth')
    readers = {s.node_name for s in subs}
    assert not readers & {'robot_interpreter', 'route_planner', 'plan_instantiator',
                          'task_scheduler'}, readers
    # and the interpreter does read the robot's own counters and sonar
    joint_readers = {s.node_name for s in
                     ros.node.get_subscriptions_info_by_topic('/robot/joint_states')}
    assert 'robot_interpreter' in joint_readers


def test_a_simulator_restart_ends_the_running_goal_with_the_robot_stopped(nodes, ros):
    sim, interp = _start(nodes, 0.0)
    results = ros.collect(String, '/bumpers/result', latched=True)
    truth = ros.collect(Odometry, '/sim/ground_truth')
    route_pub = ros.publisher(String, '/bumpers/route', latched=True)
    sched_pub = ros.publisher(String, '/bumpers/schedule', latched=True)
    assert ros.wait_for(lambda: truth and sched_pub.get_subscription_count(), 20)
    m, route, sched = _docs('g-restart')
    _send(ros, route_pub, sched_pub, route, sched)
    assert ros.wait_for(lambda: truth and truth[-1].pose.pose.position.x > 4.0, 60)
    # the simulator dies and a new run starts: /clock and the counters begin again at 0
    stop(sim)
    sim = nodes.start('simulator', map='second_left.yaml', seed=3, real_time_factor=RTF)
    assert ros.wait_for(lambda: _results(results, 'g-restart'), 30), nodes.output(interp)
    res = _results(results, 'g-restart')[-1]
    assert res['outcome'] == 'plan_failed' and 'restarted' in res['reason'], res
    # the new run's robot stays at its start: the interpreter drove nothing more
    truth.clear()
    assert ros.wait_for(lambda: len(truth) > 5, 30)
    ros.spin_for(1.0)
    assert truth[-1].pose.pose.position.x == pytest.approx(3.0, abs=0.01)
    assert interp.poll() is None


def test_a_restarted_interpreter_does_not_drive_a_stale_latched_schedule(nodes, ros):
    sim, interp = _start(nodes, 0.0)
    results = ros.collect(String, '/bumpers/result', latched=True)
    events = ros.collect(String, '/bumpers/events')
    route_pub = ros.publisher(String, '/bumpers/route', latched=True)
    sched_pub = ros.publisher(String, '/bumpers/schedule', latched=True)
    assert ros.wait_for(lambda: sched_pub.get_subscription_count(), 20)
    m, route, sched = _docs('g-stale')
    _send(ros, route_pub, sched_pub, route, sched)
    assert ros.wait_for(lambda: any(json.loads(e.data)['kind'] == 'program_started'
                                    for e in events), 20)
    stop(interp)                      # the interpreter dies while its goal runs
    events.clear()
    # (a whole number for a setting in m is taken: the executor's parameters are any type)
    interp = nodes.start('robot_interpreter', map='second_left.yaml', door_lead=1,
                         unexplained_stops=3)
    assert ros.wait_for(lambda: any(json.loads(e.data)['kind'] == 'stale_schedule'
                                    for e in events), 60), nodes.output(interp)
    assert not any(json.loads(e.data)['kind'] == 'program_started' for e in events)
    # a new goal is driven as usual
    sched_pub.publish(String(data=json.dumps(dict(sched, goal_id='g-fresh'))))
    assert ros.wait_for(lambda: any(json.loads(e.data)['kind'] == 'program_started'
                                    for e in events), 20), nodes.output(interp)
    ros.call(Trigger, '/bumpers/cancel', Trigger.Request())
    assert ros.wait_for(lambda: _results(results, 'g-fresh'), 10)


@pytest.mark.parametrize('param, words', [
    ({'home_dwell': -1.0}, 'home_dwell: -1.0 must be a number >= 0'),
    ({'door_lead': 'far'}, "door_lead: 'far' must be a number"),
    ({'unexplained_stops': 1.5}, 'unexplained_stops: 1.5 must be a whole number')])
def test_a_bad_executor_parameter_stops_the_node_at_its_start_naming_it(nodes, param, words):
    # of any type (the parameters are dynamically typed: door_lead:=1 is a number too), the
    # executor's settings are checked by name, not left to a type error's traceback
    proc = nodes.start('robot_interpreter', map='second_left.yaml', **param)
    proc.wait(20)
    assert proc.returncode != 0
    assert words in nodes.output(proc), nodes.output(proc)
    assert 'Traceback' not in nodes.output(proc), nodes.output(proc)
