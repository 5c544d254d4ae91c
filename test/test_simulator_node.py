"""The ``simulator`` node over DDS: docs/design.md's robot and sim interfaces."""

import json
import math
from pathlib import Path
import time

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Range
from std_msgs.msg import Empty, String
from std_srvs.srv import Trigger

FAST = 0.3048


def cmd(names, position=(), velocity=()):
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    return msg


def kinds(events):
    return [json.loads(e.data)['kind'] for e in events]


def test_simulator_node_interface(nodes, ros):
    # an integer real_time_factor is accepted; use_sim_time must not stall the sim's own clock
    proc = nodes.start('simulator', map='second_left.yaml', seed=3, real_time_factor=20,
                       uncertain_amounts='second_corridor=0.5', use_sim_time=True)
    truth = ros.collect(Odometry, '/sim/ground_truth')
    true_pose = ros.collect(PoseStamped, '/sim/true_pose')
    joints = ros.collect(JointState, '/robot/joint_states')
    true_joints = ros.collect(JointState, '/sim/true_joint_states')
    clock = ros.collect(Clock, '/clock')
    sonar = ros.collect(Range, '/robot/sonar')
    events = ros.collect(String, '/bumpers/events')
    bumps = ros.collect(String, '/sim/collision')
    pub = ros.publisher(JointState, '/robot/cmd')
    ping = ros.publisher(Empty, '/robot/ping')
    place = ros.publisher(PoseWithCovarianceStamped, '/initialpose')
    assert ros.wait_for(lambda: truth and joints and len(clock) > 5, 15), nodes.output(proc)
    assert ros.wait_for(lambda: pub.get_subscription_count() and ping.get_subscription_count()
                        and place.get_subscription_count(), 10)
    out = nodes.output(proc)
    assert 'second_corridor=+0.500 m' in out and 'first_corridor=' in out   # amounts logged
    start = truth[-1].pose.pose.position
    assert (start.x, start.y) == pytest.approx((3.0, 1.0))
    assert joints[-1].name == ['drive_wheel', 'steering', 'head']
    # the true pose for RViz (no TF): a PoseStamped in map, the same pose as the Odometry
    assert ros.wait_for(lambda: true_pose, 5)
    assert true_pose[-1].header.frame_id == 'map'
    assert (true_pose[-1].pose.position.x, true_pose[-1].pose.position.y) == pytest.approx(
        (3.0, 1.0))

    # sim time follows real_time_factor: never faster than asked (the tick budget caps it);
    # the lower bound is loose, because a loaded 2-core machine may starve the node for a while
    def sim_time():
        return clock[-1].clock.sec + clock[-1].clock.nanosec * 1e-9
    stamps = [sim_time()]
    t0, w0 = sim_time(), time.monotonic()
    while time.monotonic() - w0 < 2.0:
        ros.spin_for(0.1)
        stamps.append(sim_time())
    t1, w1 = sim_time(), time.monotonic()
    assert stamps == sorted(stamps) and t1 > t0                  # /clock is monotonic
    assert 1.0 < (t1 - t0) / (w1 - w0) < 40.0, 'sim time does not follow rtf 20'

    # commands move the robot; the encoder counts
    pub.publish(cmd(['drive_wheel', 'steering'], position=[0.0, 0.0], velocity=[FAST, 0.0]))
    assert ros.wait_for(lambda: truth[-1].pose.pose.position.x > start.x + 0.5, 10)
    assert ros.wait_for(lambda: joints[-1].position[0] > 0.4, 5)
    pub.publish(cmd(['drive_wheel'], velocity=[0.0]))

    # steering is open loop: commanding the left stop homes it, counter and wheel agree there
    pub.publish(cmd(['steering'], position=[math.pi / 2]))
    limit = math.radians(59.4)
    assert ros.wait_for(lambda: true_joints and true_joints[-1].position[1] == pytest.approx(
        limit) and joints[-1].position[1] == pytest.approx(limit), 5)
    pub.publish(cmd(['steering'], position=[0.0]))
    assert ros.wait_for(lambda: joints[-1].position[1] == 0.0, 5)

    # one ping on request
    n = len(sonar)
    ping.publish(Empty())
    assert ros.wait_for(lambda: len(sonar) > n, 5)
    r = sonar[-1]
    assert r.max_range == pytest.approx(0.45 / math.sin(math.radians(10)), rel=1e-6)
    assert r.field_of_view == pytest.approx(math.radians(20), rel=1e-6)
    # REP 117: an echo lies in [min_range, max_range]; no return is +inf
    assert (r.min_range <= r.range <= r.max_range or r.range == math.inf) \
        and r.header.frame_id == 'sonar_link'

    # malformed commands are reported and ignored; the node keeps serving
    pub.publish(cmd(['wheel'], velocity=[0.1]))
    pub.publish(cmd(['drive_wheel'], velocity=[float('nan')]))
    pub.publish(cmd(['drive_wheel', 'head'], position=[0.0], velocity=[0.1, 0.2]))
    assert ros.wait_for(lambda: kinds(events).count('malformed_command') >= 3, 5), kinds(events)
    assert proc.poll() is None

    # reset: back to the start, counters zeroed
    resp = ros.call(Trigger, '/sim/reset', Trigger.Request())
    assert resp.success
    ros.wait_for(lambda: abs(truth[-1].pose.pose.position.x - start.x) < 1e-6
                 and joints[-1].position[0] == 0.0, 5)
    assert truth[-1].pose.pose.position.x == pytest.approx(start.x)
    assert joints[-1].position[0] == 0.0

    # place the robot facing the south wall and drive into it: a collision is reported
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = 'map'
    msg.pose.pose.position.x, msg.pose.pose.position.y = 5.0, 0.8
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = -math.sqrt(0.5), math.sqrt(0.5)
    place.publish(msg)
    assert ros.wait_for(lambda: abs(truth[-1].pose.pose.position.x - 5.0) < 1e-6, 5)
    pub.publish(cmd(['drive_wheel'], velocity=[FAST]))
    assert ros.wait_for(lambda: bumps, 10)
    bump = json.loads(bumps[-1].data)
    assert bump['schema'] == 'bumpers/event/1' and bump['kind'] == 'collision'
    assert bump['wall'].startswith('hall_south')
    # the bump switched the drive off and the robot stays at the wall
    assert ros.wait_for(lambda: joints[-1].velocity[0] == 0.0, 5)
    ros.spin_for(0.3)
    assert truth[-1].pose.pose.position.y == pytest.approx(0.2286, abs=0.02)
    assert joints[-1].velocity[0] == 0.0
    assert proc.poll() is None


def test_parse_command_refuses_what_it_cannot_execute():
    from bumpers_ros.nodes.simulator import parse_command
    ok = parse_command(cmd(['head', 'drive_wheel'], position=[0.5, 0.0], velocity=[0.1, 0.2]),
                       FAST)
    assert ok == {'head': 0.5, 'head_speed': 0.1, 'drive': 0.2}
    bad = [(cmd([]), 'no joint names'),
           (cmd(['wheel'], velocity=[0.1]), "unknown joint.*'wheel'"),
           (cmd(['head', 'head'], position=[0, 0]), 'named twice'),
           (cmd(['steering', 'head'], position=[0.1]), r'position\[\] has 1 values for 2'),
           (cmd(['steering'], position=[float('inf')]), 'non-finite'),
           (cmd(['drive_wheel'], position=[0.1]), 'drive_wheel needs velocity'),
           (cmd(['steering'], velocity=[0.1]), 'steering needs position'),
           (cmd(['drive_wheel'], velocity=[2.0]), 'beyond FAST')]
    for msg, reason in bad:
        with pytest.raises(ValueError, match=reason):
            parse_command(msg, FAST)


def test_bad_files_exit_nonzero_with_the_loaders_message(nodes, tmp_path):
    bad_robot = tmp_path / 'robot.yaml'
    text = Path(__file__).resolve().parents[1].joinpath('config', 'robot.yaml').read_text()
    bad_robot.write_text(text.replace('lost_step_probability: 0.02', 'lost_step_probability: 2'))
    bad_map = tmp_path / 'map.yaml'
    bad_map.write_text('name: x\nwalls: []\n')
    procs = [nodes.start('simulator', robot=str(bad_robot)),
             nodes.start('simulator', map=str(bad_map))]
    import os
    display = os.environ.pop('DISPLAY', None)
    try:
        procs.append(nodes.start('simulator', gui=True))
    finally:
        if display is not None:
            os.environ['DISPLAY'] = display
    for p in procs:
        p.wait(20)
    assert procs[0].returncode != 0
    assert 'steering.lost_step_probability' in nodes.output(procs[0])
    assert procs[1].returncode != 0
    assert 'walls' in nodes.output(procs[1]) and str(bad_map) in nodes.output(procs[1])
    assert procs[2].returncode == 2 and 'DISPLAY is unset' in nodes.output(procs[2])


def test_periodic_sonar_and_refused_placements(nodes, ros):
    proc = nodes.start('simulator', map='second_left.yaml', seed=5, real_time_factor=10.0,
                       sonar_rate=5.0)
    sonar = ros.collect(Range, '/robot/sonar')
    truth = ros.collect(Odometry, '/sim/ground_truth')
    events = ros.collect(String, '/bumpers/events')
    place = ros.publisher(PoseWithCovarianceStamped, '/initialpose')
    # sonar_rate > 0 pings without being asked: 5 per sim second at 10x is ~50 per wall second
    assert ros.wait_for(lambda: len(sonar) >= 10, 15), nodes.output(proc)
    stamps = [r.header.stamp.sec + r.header.stamp.nanosec * 1e-9 for r in sonar]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    gaps = sorted(b - a for a, b in zip(stamps, stamps[1:]))
    assert gaps[len(gaps) // 2] == pytest.approx(0.2, abs=0.05)   # median gap = 1 / sonar_rate
    assert ros.wait_for(lambda: place.get_subscription_count() > 0 and truth, 10)
    before = truth[-1].pose.pose.position

    # a pose whose body would touch a wall, and one in another frame, are refused with events
    inside = PoseWithCovarianceStamped()
    inside.header.frame_id = 'map'
    inside.pose.pose.position.x, inside.pose.pose.position.y = 5.0, 0.1   # 0.1 m off the wall
    inside.pose.pose.orientation.w = 1.0
    other = PoseWithCovarianceStamped()
    other.header.frame_id = 'odom'
    other.pose.pose.position.x, other.pose.pose.position.y = 5.0, 1.5
    other.pose.pose.orientation.w = 1.0
    place.publish(inside)
    place.publish(other)
    assert ros.wait_for(lambda: 'place_refused' in kinds(events)
                        and 'malformed_message' in kinds(events), 10), kinds(events)
    ros.spin_for(0.3)
    now = truth[-1].pose.pose.position
    assert (now.x, now.y) == pytest.approx((before.x, before.y), abs=1e-6)
    assert proc.poll() is None
