"""The route_planner node over DDS: routes, latched topics, and every refusal (docs/route.md)."""

import json
import math

from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetPlan
import pytest
from ros_harness import NodeProcesses
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from bumpers_ros.payload import decode

pytestmark = pytest.mark.timeout(90)


def request(start, goal, start_frame='map', goal_frame='map'):
    req = GetPlan.Request()
    req.start.header.frame_id = start_frame
    req.goal.header.frame_id = goal_frame
    req.start.pose.position.x, req.start.pose.position.y = start
    req.goal.pose.position.x, req.goal.pose.position.y = goal
    return req


def events_of(msgs, kind):
    out = []
    for m in msgs:
        doc = json.loads(m.data)
        if doc.get('kind') == kind:
            out.append(doc)
    return out


@pytest.fixture(scope='module')
def planner_proc():
    """One route_planner on second_left for the module (stopped by PID afterwards)."""
    procs = NodeProcesses()
    try:
        yield procs.start('route_planner', map='second_left.yaml')
    finally:
        procs.stop_all()


@pytest.fixture
def planner(planner_proc, ros):
    events = ros.collect(String, '/bumpers/events')
    routes = ros.collect(String, '/bumpers/route', latched=True)
    # the service answering means preprocessing is done
    ros.call(GetPlan, '/route_planner/plan_route', request((1.0, 1.0), (2.0, 1.0)), timeout=30)
    ros.wait_for(lambda: ros.node.count_publishers('/bumpers/events') > 0, 5)
    ros.spin_for(0.3)
    return planner_proc, events, routes


def test_navigate_publishes_a_route_with_a_new_goal_id_each_time(ros, planner):
    proc, events, routes = planner
    grid = ros.collect(OccupancyGrid, '/map', latched=True)
    markers = ros.collect(MarkerArray, '/route_planner/regions', latched=True)
    first = ros.call(GetPlan, '/bumpers/navigate', request((1.0, 1.0), (24.75, 9.0)))
    assert len(first.plan.poses) >= 2 and first.plan.header.frame_id == 'map'
    last = first.plan.poses[-1].pose.position
    assert math.hypot(last.x - 24.75, last.y - 9.0) < 1e-6
    assert ros.wait_for(lambda: len(routes) >= 1, 10)
    doc = decode(routes[-1].data, 'bumpers/route/1', ['goal_id', 'segments'])
    assert doc['segments'][-1]['landmark']['kind'] == 'goal'
    second = ros.call(GetPlan, '/bumpers/navigate', request((1.0, 1.0), (9.0, 7.0)))
    assert second.plan.poses
    assert ros.wait_for(lambda: len(routes) >= 2, 10)
    doc2 = decode(routes[-1].data, 'bumpers/route/1', ['goal_id'])
    assert doc2['goal_id'] != doc['goal_id']
    answered = [v for ps in second.plan.poses
                for v in (ps.pose.position.x, ps.pose.position.y)]

    def by_ns(msgs):
        """Markers keyed by namespace, later messages replacing earlier ones (as RViz does)."""
        return {m.ns: m for msg in msgs for m in msg.markers}

    def drawn(msgs):
        route = by_ns(msgs).get('route')
        return [v for p in route.points for v in (p.x, p.y)] if route else []
    assert ros.wait_for(lambda: grid and drawn(markers) == pytest.approx(answered), 10)
    # a late subscriber (RViz started afterwards) gets the regions and the last route
    late = ros.collect(MarkerArray, '/route_planner/regions', latched=True)
    assert ros.wait_for(lambda: 'regions_3F' in by_ns(late)
                        and drawn(late) == pytest.approx(answered), 10)
    g = grid[-1]
    assert g.info.width * g.info.height == len(g.data) and 100 in g.data
    shown = by_ns(late)
    for t in ('1F', '2F', '3F'):                  # region fills: whole triangles, by type
        fill = shown[f'regions_{t}']
        assert fill.type == Marker.TRIANGLE_LIST and fill.points and len(fill.points) % 3 == 0
    for ns in ('region_outlines', 'v_area_borders'):
        lines = shown[ns]
        assert lines.type == Marker.LINE_LIST and lines.points and len(lines.points) % 2 == 0
    # the fills cover exactly the free space: their area is that of the /map's free cells
    area = 0.0
    for t in ('0F', '1F', '2F', '3F'):
        p = shown[f'regions_{t}'].points
        for a, b, c in zip(p[0::3], p[1::3], p[2::3]):
            area += abs((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y)) / 2
    free = sum(1 for v in g.data if v == 0) * g.info.resolution ** 2
    assert area == pytest.approx(free, rel=1e-6)
    assert shown['route'].type == Marker.LINE_STRIP       # the route last answered (above)


def test_plan_route_answers_without_publishing(ros, planner):
    proc, events, routes = planner
    ros.spin_for(0.5)
    before = len(routes)
    resp = ros.call(GetPlan, '/route_planner/plan_route', request((1.0, 1.0), (28.5, 1.5)))
    assert resp.plan.poses
    ros.spin_for(0.5)
    assert len(routes) == before


@pytest.mark.parametrize('start,goal,frames,reason', [
    ((1.0, 1.0), (24.75, 9.0), ('map', 'odom'), 'bad_frame'),
    ((1.0, 1.0), (24.75, 9.0), ('base_link', 'map'), 'bad_frame'),
    ((1.0, 1.0), (float('nan'), 9.0), ('map', 'map'), 'not_finite'),
    ((float('inf'), 1.0), (24.75, 9.0), ('map', 'map'), 'not_finite'),
    ((1.0, 1.0), (50.0, 9.0), ('map', 'map'), 'outside_map'),
    ((-3.0, 1.0), (24.75, 9.0), ('map', 'map'), 'outside_map'),
    ((1.0, 1.0), (5.0, 3.05), ('map', 'map'), 'in_wall'),
    ((1.0, 0.1), (24.75, 9.0), ('map', 'map'), 'in_wall'),
    ((1.0, 1.0), (15.0, 8.0), ('map', 'map'), 'outside_building'),
    ((15.0, 8.0), (16.0, 9.0), ('map', 'map'), 'outside_building'),
    ((1.0, 1.0), (1.0, 1.0), ('map', 'map'), 'already_there'),
])
def test_refusals_answer_an_empty_path_and_say_why(ros, planner, start, goal, frames, reason):
    proc, events, routes = planner
    for service in ('/bumpers/navigate', '/route_planner/plan_route'):
        resp = ros.call(GetPlan, service, request(start, goal, *frames))
        assert resp.plan.poses == []
        assert ros.wait_for(lambda: any(e['reason'] == reason and e['service'] == service
                                        for e in events_of(events, 'route_refused')), 10), \
            f'no {reason} event for {service}: {[m.data for m in events]}'
    ok = ros.call(GetPlan, '/bumpers/navigate', request((1.0, 1.0), (24.75, 9.0)))
    assert ok.plan.poses, 'the node stopped serving after a refusal'
    assert proc.poll() is None


def test_empty_start_frame_means_the_robot_start(ros, planner):
    resp = ros.call(GetPlan, '/route_planner/plan_route', request((0.0, 0.0), (28.5, 1.5), ''))
    first = resp.plan.poses[0].pose.position
    assert (first.x, first.y) == (3.0, 1.0)        # second_left's robot_start


def test_bad_map_exits_non_zero_with_the_loaders_message(nodes, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('walls:\n  - {id: a, points: [[0, 0], [1, 0]]}\n  - {id: a, points: [[0, 1],'
                   ' [1, 1]]}\nrobot_start: [0.5, 0.5]\n')
    proc = nodes.start('route_planner', map=str(bad))
    assert proc.wait(30) == 2
    out = nodes.output(proc)
    assert 'bad.yaml' in out and 'duplicate wall id' in out


def test_a_map_without_free_space_exits_2_with_the_reason(nodes, tmp_path):
    # valid as a file, but no point lies R from every wall: the planner refuses it at start-up
    cramped = tmp_path / 'cramped.yaml'
    cramped.write_text('walls:\n  - {id: block, polygon: [[0, 0], [3, 0], [3, 3], [0, 3]]}\n'
                       'robot_start: [-1.0, -1.0]\n')
    proc = nodes.start('route_planner', map=str(cramped))
    assert proc.wait(30) == 2
    out = nodes.output(proc)
    assert 'cramped.yaml' in out and 'no free space' in out and 'Traceback' not in out


def test_tolerance_follows_getplan_nan_refused_inf_accepted(ros, planner):
    proc, events, routes = planner
    req = request((1.0, 1.0), (12.0, 0.1))           # 0.1 m from the south wall: obstructed
    req.tolerance = float('nan')
    assert ros.call(GetPlan, '/route_planner/plan_route', req).plan.poses == []
    assert ros.wait_for(lambda: any(e['reason'] == 'bad_tolerance'
                                    for e in events_of(events, 'route_refused')), 10)
    req.tolerance = float('inf')
    poses = ros.call(GetPlan, '/route_planner/plan_route', req).plan.poses
    assert poses
    end = poses[-1].pose.position
    assert abs(end.x - 12.0) < 0.01 and abs(end.y - 0.1) < 0.2     # moved 0.13 m, no farther
