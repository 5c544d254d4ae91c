"""The plan_instantiator node over DDS: route in, plans out, the chain to a schedule, bad input."""

import json

from nav_msgs.srv import GetPlan
import pytest
from std_msgs.msg import String

pytestmark = pytest.mark.timeout(120)


def request(start, goal):
    req = GetPlan.Request()
    req.start.header.frame_id = req.goal.header.frame_id = 'map'
    req.start.pose.position.x, req.start.pose.position.y = start
    req.goal.pose.position.x, req.goal.pose.position.y = goal
    return req


def docs(messages, schema=None):
    out = []
    for m in messages:
        try:
            d = json.loads(m.data)
        except ValueError:
            continue
        if schema is None or d.get('schema') == schema:
            out.append(d)
    return out


def events(messages, kind):
    return [d for d in docs(messages, 'bumpers/event/1') if d.get('kind') == kind]


def test_a_goal_ends_in_a_feasible_schedule_for_that_goal_id(nodes, ros):
    procs = [nodes.start('route_planner', map='hall_132.yaml'),
             nodes.start('plan_instantiator'),
             nodes.start('task_scheduler')]
    plans = ros.collect(String, '/bumpers/plans', latched=True)
    schedules = ros.collect(String, '/bumpers/schedule', latched=True)
    ev = ros.collect(String, '/bumpers/events')
    assert ros.wait_for(lambda: ros.node.count_subscribers('/bumpers/plans') >= 2
                        and ros.node.count_publishers('/bumpers/events') >= 3, 30.0), \
        nodes.output(procs[1])
    path = ros.call(GetPlan, '/bumpers/navigate', request((2.0, 2.0), (18.0, 2.0)),
                    timeout=40.0)
    assert path.plan.poses
    assert ros.wait_for(lambda: docs(plans, 'bumpers/plans/1'), 20.0), nodes.output(procs[1])
    payload = docs(plans, 'bumpers/plans/1')[-1]
    goal_id = payload['goal_id']
    assert payload['problem']['domain'] == 'robot'
    schemas = {s['segment']: s['schema'] for s in payload['specs']}
    assert schemas[1] == 'end-1f-perpendicular-wall'            # hall_132's vr2: Figure 2.23
    assert ros.wait_for(lambda: any(e['goal_id'] == goal_id
                                    for e in events(ev, 'plans_published')), 10.0)

    def done():
        return [d for d in docs(schedules, 'bumpers/schedule/1') if d['goal_id'] == goal_id]
    assert ros.wait_for(done, 40.0), nodes.output(procs[2])
    schedule = done()[-1]
    assert schedule['feasible'] is True, schedule.get('reason') or schedule.get('error')
    assert schedule['route']['goal_id'] == goal_id
    assert any(s.get('kind') == 'repeat' for s in schedule['steps'])
    assert all(p.poll() is None for p in procs)


def test_bad_routes_are_events_and_the_node_keeps_serving(nodes, ros):
    proc = nodes.start('plan_instantiator')
    plans = ros.collect(String, '/bumpers/plans', latched=True)
    ev = ros.collect(String, '/bumpers/events')
    pub = ros.publisher(String, '/bumpers/route', latched=True)
    assert ros.wait_for(lambda: pub.get_subscription_count() > 0, 20.0), nodes.output(proc)
    bad = [
        'not json',
        json.dumps({'schema': 'bumpers/route/1', 'goal_id': 'b1'}),
        json.dumps({'schema': 'bumpers/route/1', 'goal_id': 'b2', 'segments': [{'x': 1}]}),
        json.dumps({'schema': 'bumpers/route/1', 'goal_id': 'b3', 'segments': 'many'}),
        json.dumps({'schema': 'bumpers/route/1', 'goal_id': 7, 'segments': []}),
    ]
    for text in bad:
        pub.publish(String(data=text))
        ros.spin_for(0.4)
    seg = {'index': 0, 'type': '2F', 'feedback': 'teleport', 'length': 3.0,
           'entry': {'x': 0.0, 'y': 0.0, 'yaw': 0.0}, 'exit': {'x': 3.0, 'y': 0.0, 'yaw': 0.0},
           'landmark': {'kind': 'goal', 'distance': 3.0}}
    pub.publish(String(data=json.dumps({'schema': 'bumpers/route/1', 'goal_id': 'b4',
                                        'goal': [3.0, 0.0], 'segments': [seg]})))

    def no_plan_for(goal_id):
        return [e for e in events(ev, 'no_plan') if e['goal_id'] == goal_id]
    assert ros.wait_for(lambda: no_plan_for('b4'), 15.0), nodes.output(proc)
    assert ros.wait_for(lambda: len(events(ev, 'malformed_message')) >= 2, 10.0)
    no_plan = no_plan_for('b4')[0]
    assert no_plan['segment'] == 0 and 'teleport' in no_plan['reason']
    assert {e.get('goal_id') for e in events(ev, 'no_plan')} >= {'b2', 'b3', 'b4'}
    seg.update(feedback='follow_wall', wall={'id': 'w', 'side': 'right', 'distance': 1.0,
                                             'geometry': [[0, -1], [3, -1]]}, width=1.2)
    seg['landmark'] = {'kind': 'goal', 'distance': 3.0, 'point': [3.0, 0.0]}
    pub.publish(String(data=json.dumps({'schema': 'bumpers/route/1', 'goal_id': 'ok1',
                                        'goal': [3.0, 0.0], 'segments': [seg]})))
    assert ros.wait_for(lambda: any(d['goal_id'] == 'ok1'
                                    for d in docs(plans, 'bumpers/plans/1')), 15.0), \
        nodes.output(proc)
    assert not [d for d in docs(plans, 'bumpers/plans/1') if d['goal_id'].startswith('b')]
    assert proc.poll() is None


def test_a_bad_library_exits_2_with_the_parsers_message(nodes, tmp_path):
    (tmp_path / 'a.yaml').write_text('index: t\nname: x\nschema:\n  - {step: s}\n'
                                     '  - {step: s}\n')
    lib = tmp_path / 'lib.yaml'
    lib.write_text('files: [a.yaml]\nindex: {follow_wall: t, track_landmark: t, '
                   'dead_reckoning: t, goal: t}\n')
    proc = nodes.start('plan_instantiator', plan_library=str(lib))
    assert proc.wait(30) == 2
    out = nodes.output(proc)
    assert "a.yaml:5: x.schema: step key 's' is used twice" in out
