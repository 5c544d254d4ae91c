"""Issue 7 (hardening) over DDS: hostile input, parameter sets and request bursts, per node.

Each test sends what the fuzzer sent and checks that the node lives, says why it refused and
answers every requester.
"""

import json
import math
import time

from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState, Range
from std_msgs.msg import Empty, String
from std_srvs.srv import Trigger

from bumpers_ros.schedule.generate import random_workstations, strip_meta


def _events(messages, kind=None):
    out = [json.loads(m.data) for m in messages]
    return [d for d in out if d.get('schema') == 'bumpers/event/1'
            and (kind is None or d['kind'] == kind)]


def _set(ros, node: str, name: str, value):
    """``ros2 param set``: the SetParameters result (successful, reason)."""
    req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    return ros.call(SetParameters, f'/{node}/set_parameters', req).results[0]


def _pose(x, y, qx=0.0, qy=0.0, qz=0.0, qw=1.0):
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = 'map'
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = qx, qy, qz, qw
    return msg


def test_simulator_survives_hostile_input_and_says_why(nodes, ros):
    proc = nodes.start('simulator', map='second_left.yaml', seed=3, real_time_factor=5.0)
    events = ros.collect(String, '/bumpers/events')
    truth = ros.collect(Odometry, '/sim/ground_truth')
    sonar = ros.collect(Range, '/robot/sonar')
    cmd = ros.publisher(JointState, '/robot/cmd')
    place = ros.publisher(PoseWithCovarianceStamped, '/initialpose')
    ping = ros.publisher(Empty, '/robot/ping')
    assert ros.wait_for(lambda: cmd.get_subscription_count() and place.get_subscription_count()
                        and truth, 20), nodes.output(proc)
    # item 1: a finite but huge steering target (was OverflowError in the stepper)
    cmd.publish(JointState(name=['steering'], position=[1e308]))
    cmd.publish(JointState(name=['steering'], position=[-1e308]))
    # item 2: a huge quaternion (was yaw NaN and an event that killed the node); a zero one
    place.publish(_pose(5.0, 1.5, 1e200, -1e200, 1e200, 1e200))
    place.publish(_pose(5.0, 1.5, 0.0, 0.0, 0.0, 0.0))
    # item 4: outside the map, outside the building (between the corridors)
    place.publish(_pose(1e300, 1e300))
    place.publish(_pose(15.0, 8.0))
    # item 15: a 10 MB joint name
    cmd.publish(JointState(name=['j' * 10_000_000], position=[0.0]))
    assert ros.wait_for(lambda: len(_events(events, 'place_refused')) >= 2
                        and _events(events, 'malformed_command'), 20), nodes.output(proc)
    refused = ' '.join(e['message'] for e in _events(events, 'place_refused'))
    assert 'outside the map bounds' in refused and 'outside the building' in refused
    assert any('zero quaternion' in e['message'] for e in _events(events, 'malformed_message'))
    placed = _events(events, 'placed')
    assert placed and all(math.isfinite(v) for v in placed[0]['pose'])
    assert max(len(m.data) for m in events) < 5000
    # item 9: REP 117 -- looking down the empty hallway (D_max ~2.6 m) hears nothing: +inf
    place.publish(_pose(5.0, 1.5))
    ros.spin_for(0.5)
    for _ in range(8):
        ping.publish(Empty())
    assert ros.wait_for(lambda: len(sonar) >= 8, 20), nodes.output(proc)
    assert any(r.range == math.inf for r in sonar)
    assert all(r.range == math.inf or r.range <= r.max_range for r in sonar)
    assert proc.poll() is None, nodes.output(proc)


def test_simulator_parameters_are_applied_or_refused_with_a_reason(nodes, ros):
    proc = nodes.start('simulator', map='second_left.yaml', seed=3)
    for name, value in (('step', 0.5), ('map', 'office.yaml'), ('seed', 4), ('start', 'lab')):
        result = _set(ros, 'simulator', name, value)
        assert not result.successful and 'read-only' in result.reason, (name, result.reason)
    bad = _set(ros, 'simulator', 'real_time_factor', -1.0)
    assert not bad.successful and 'real_time_factor' in bad.reason
    assert _set(ros, 'simulator', 'real_time_factor', 3.0).successful
    got = ros.call(GetParameters, '/simulator/get_parameters',
                   GetParameters.Request(names=['real_time_factor', 'step']))
    assert got.values[0].double_value == 3.0 and got.values[1].double_value == 0.02
    sonar = ros.collect(Range, '/robot/sonar')
    assert _set(ros, 'simulator', 'sonar_rate', 5.0).successful     # applied, not ignored
    assert ros.wait_for(lambda: len(sonar) >= 3, 15), nodes.output(proc)
    assert proc.poll() is None


def _burst(ros, srv_type, name, request, clients=4, each=50, timeout=60.0):
    """Send ``clients`` x ``each`` requests at once; return (answered, latencies).

    The clients keep all their requests in flight (a client's own default depth 10 would drop
    its eleventh); what is tested is that the server queues and answers them all.
    """
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    qos = QoSProfile(depth=each * clients, reliability=ReliabilityPolicy.RELIABLE)
    made = [ros.node.create_client(srv_type, name, qos_profile=qos) for _ in range(clients)]
    assert ros.wait_for(lambda: all(c.service_is_ready() for c in made), 20)
    sent, futures = time.monotonic(), []
    for _ in range(each):
        for c in made:
            futures.append(c.call_async(request))
    done_at = {}

    def all_done():
        for k, f in enumerate(futures):
            if k not in done_at and f.done():
                done_at[k] = time.monotonic() - sent
        return len(done_at) == len(futures)
    ros.wait_for(all_done, timeout)
    for c in made:
        ros.node.destroy_client(c)
    return len(done_at), sorted(done_at.values())


def test_every_sim_reset_request_of_a_burst_is_answered(nodes, ros):
    proc = nodes.start('simulator', map='second_left.yaml', seed=3)
    answered, _ = _burst(ros, Trigger, '/sim/reset', Trigger.Request(), timeout=40.0)
    assert answered == 200, nodes.output(proc)          # was a handful, the rest lost


def test_task_scheduler_survives_poison_and_answers_every_refusal(nodes, ros):
    proc = nodes.start('task_scheduler', max_problem_bytes=100000)
    solutions = ros.collect(String, '/task_scheduler/solution')
    schedules = ros.collect(String, '/bumpers/schedule', latched=True)
    events = ros.collect(String, '/bumpers/events')
    plans = ros.publisher(String, '/bumpers/plans', latched=True)
    problem = ros.publisher(String, '/task_scheduler/problem')
    assert ros.wait_for(lambda: plans.get_subscription_count()
                        and problem.get_subscription_count(), 20), nodes.output(proc)
    plans.publish(String(data='[' * 100000))                 # item 3: was RecursionError
    ros.spin_for(0.3)
    plans.publish(String(data=json.dumps({'schema': 'bumpers/plans/1', 'goal_id': {'a': 1},
                                          'problem': {}})))  # item 10: goal_id type
    ros.spin_for(0.3)
    plans.publish(String(data=json.dumps({'schema': 'bumpers/plans/1', 'goal_id': 'big',
                                          'problem': {'x': 'y' * 200000}})))   # item 10: size
    doc = {'domain': 'places', 'name': 'tiny', 'start': {'place': 'a'},
           'coordinates': {'a': [0, 0], 'b': [3e-05, 4e-05]}, 'tasks': [{'name': 'b'}]}
    problem.publish(String(data=json.dumps(doc)))            # item 6: 1e-05 from JSON
    problem.publish(String(data='x: ' + '1' * 5000))         # item 7: cannot read
    problem.publish(String(data='y' * 200000))               # item 7: too large
    assert ros.wait_for(lambda: len(solutions) >= 3, 30), nodes.output(proc)
    docs = [json.loads(m.data) for m in solutions]
    good = [d for d in docs if d.get('name') == 'tiny']
    assert good and good[0]['feasible'] is True, docs
    assert good[0]['finish']['lower'] == pytest.approx(5e-05)
    assert good[0]['time_limit'] == 60.0 and good[0]['solve_time'] >= 0
    errors = [d['error'] for d in docs if d.get('error')]
    assert any('cannot read' in e for e in errors) and any('exceeds' in e for e in errors)
    assert ros.wait_for(lambda: any('/bumpers/plans: message of' in e['message']
                                    for e in _events(events)), 10)
    assert not schedules                                  # nothing valid was planned
    kinds = [e['kind'] for e in _events(events)]
    assert kinds.count('malformed_message') >= 2, kinds
    assert any('goal_id must be' in e['message'] for e in _events(events))
    assert any('nested deeper' in e['message'] for e in _events(events))
    # item 8: a bad value is refused with the reason
    result = _set(ros, 'task_scheduler', 'max_problem_bytes', -1)
    assert not result.successful and 'max_problem_bytes' in result.reason
    assert _set(ros, 'task_scheduler', 'time_limit', 5.0).successful
    assert proc.poll() is None, nodes.output(proc)


def test_task_scheduler_stays_responsive_cancels_and_queues(nodes, ros):
    proc = nodes.start('task_scheduler', time_limit=3.0)
    solutions = ros.collect(String, '/task_scheduler/solution')
    problem = ros.publisher(String, '/task_scheduler/problem')
    assert ros.wait_for(lambda: problem.get_subscription_count(), 20), nodes.output(proc)
    big = json.dumps(strip_meta(random_workstations(2000, 1)))   # ~46 s blocked the node
    small = {'domain': 'places', 'start': {'place': 'a'}, 'coordinates': {'a': [0, 0],
             'b': [3, 4]}, 'tasks': [{'name': 'b'}]}
    problem.publish(String(data=big))
    for k in range(5):                                   # were dropped while it solved
        problem.publish(String(data=json.dumps({**small, 'name': f'small-{k}'})))
    ros.spin_for(0.5)
    # the node answers its parameter service while it solves (it did not for 46 s)
    client = ros.node.create_client(GetParameters, '/task_scheduler/get_parameters')
    assert ros.wait_for(client.service_is_ready, 10)
    t0 = time.monotonic()
    future = client.call_async(GetParameters.Request(names=['time_limit']))
    assert ros.wait_for(future.done, 5.0) and time.monotonic() - t0 < 2.0
    end = time.monotonic() + 15               # the big problem may still be on its way
    cancel = ros.call(Trigger, '/task_scheduler/cancel', Trigger.Request(), timeout=5.0)
    while not cancel.success and time.monotonic() < end:
        ros.spin_for(0.2)
        cancel = ros.call(Trigger, '/task_scheduler/cancel', Trigger.Request(), timeout=5.0)
    assert cancel.success, cancel.message
    assert ros.wait_for(lambda: len(solutions) >= 6, 30), nodes.output(proc)
    docs = [json.loads(m.data) for m in solutions]
    assert docs[0] == {'schema': 'bumpers/solution/1', 'name': None, 'feasible': False,
                       'error': 'cancelled'}
    assert [d['name'] for d in docs[1:6]] == [f'small-{k}' for k in range(5)]
    assert all(d['feasible'] for d in docs[1:6])
    # the time limit ends a solve that takes too long
    problem.publish(String(data=big))
    assert ros.wait_for(lambda: len(solutions) >= 7, 30), nodes.output(proc)
    assert json.loads(solutions[6].data)['error'] == 'time limit of 3 s reached'
    nothing = ros.call(Trigger, '/task_scheduler/cancel', Trigger.Request(), timeout=5.0)
    assert not nothing.success and 'nothing' in nothing.message
    assert proc.poll() is None


def test_every_route_planner_request_of_a_burst_is_answered(nodes, ros):
    from nav_msgs.srv import GetPlan
    proc = nodes.start('route_planner', map='second_left.yaml')
    req = GetPlan.Request()
    for pose, (x, y) in ((req.start, (1.0, 1.0)), (req.goal, (2.0, 1.0))):
        pose.header.frame_id = 'map'
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
    answered, _ = _burst(ros, GetPlan, '/route_planner/plan_route', req, timeout=60.0)
    assert answered == 200, nodes.output(proc)          # 11 of 200 before


def test_task_scheduler_with_sim_time_survives_a_clock_jump_back(nodes, ros):
    """Item 14: a simulator restart sends /clock back to 0 under use_sim_time nodes."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    proc = nodes.start('task_scheduler', use_sim_time=True)
    solutions = ros.collect(String, '/task_scheduler/solution')
    clock = ros.publisher(Clock, '/clock')
    problem = ros.publisher(String, '/task_scheduler/problem')
    assert ros.wait_for(lambda: problem.get_subscription_count(), 20), nodes.output(proc)
    doc = {'domain': 'places', 'start': {'place': 'a'}, 'coordinates': {'a': [0, 0],
           'b': [3, 4]}, 'tasks': [{'name': 'b'}]}
    for k, t in enumerate((100, 0)):              # then the simulator restarts
        clock.publish(Clock(clock=Time(sec=t)))
        ros.spin_for(0.3)
        problem.publish(String(data=json.dumps({**doc, 'name': f'p{k}'})))
        assert ros.wait_for(lambda: len(solutions) > k, 20), nodes.output(proc)
    assert [json.loads(m.data)['name'] for m in solutions] == ['p0', 'p1']
    assert proc.poll() is None


def test_the_solver_process_dies_with_a_killed_task_scheduler(nodes, ros):
    import os
    from pathlib import Path
    import signal
    proc = nodes.start('task_scheduler')
    problem = ros.publisher(String, '/task_scheduler/problem')
    assert ros.wait_for(lambda: problem.get_subscription_count(), 20), nodes.output(proc)
    children = [int(p) for p in
                Path(f'/proc/{proc.pid}/task/{proc.pid}/children').read_text().split()]
    assert children, 'no solver process'
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)

    def gone():
        out = []
        for pid in children:
            try:
                out.append(Path(f'/proc/{pid}/stat').read_text().split()[2] == 'Z')
            except OSError:
                out.append(True)
        return all(out)
    assert ros.wait_for(gone, 10)
