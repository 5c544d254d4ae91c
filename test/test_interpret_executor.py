"""The executor's parts on synthetic data: sonar cone predictions, the belief, loop events."""

import json
import math

import numpy as np
import pytest

from bumpers_ros.interpret import Executor, Reading
from bumpers_ros.interpret.belief import Belief, BeliefSettings, no_echo
from bumpers_ros.interpret.executor import _bracket_mean, _FarWallCandidate, TUNABLES
from bumpers_ros.interpret.geometry import Polyline, WallSet
from bumpers_ros.interpret.program import Instruction, Loop, Program
from bumpers_ros.world.map import parse_map

HALL = parse_map({'name': 'hall', 'robot_start': [1.0, 1.0, 0.0],
                  'walls': [{'id': 'south', 'points': [[0, 0], [40, 0]]},
                            {'id': 'north', 'points': [[0, 3], [40, 3]]}]})
PHI = math.radians(10)


@pytest.fixture(autouse=True)
def no_doubt_stops(monkeypatch):
    """Leave out the stops for a doubtful heading and a jump but where a test asks for one.

    The fakes here count perfectly and give readings of one or two walls: the filter's
    heading doubt grows as on a robot that reads nothing, its first readings then turn it
    far, and those stops would cut short what each test is about. The doubt stop's own
    test sets ``doubt_stop_heading_deg``; the jump stop's is a closed-loop one.
    """
    for name in ('doubt_stop_heading_deg', 'jump_stop_deg'):
        monkeypatch.setitem(TUNABLES, name, (0.0, TUNABLES[name][1]))


def test_the_cone_reads_its_nearest_ray_not_its_axis():
    walls = WallSet(HALL)
    # 45 degrees forward of the wall, 1 m off it: the nearest ray is 35 degrees off the normal
    r = walls.fan(5.0, 1.0, -math.pi / 4, PHI, 2.591)
    assert r == pytest.approx(1.0 / math.cos(math.radians(35)), abs=1e-3)
    assert walls.fan(5.0, 1.0, -math.pi / 2, PHI, 2.591) == pytest.approx(1.0)
    assert math.isinf(walls.fan(5.0, 1.0, 0.0, PHI, 2.591))          # nothing ahead in range
    assert walls.hit_wall(5.0, 1.0, math.pi / 2, PHI, 2.591) == 'north'
    assert no_echo(math.inf, 2.591) and no_echo(2.591, 2.591) and not no_echo(2.0, 2.591)


def test_polyline_projection_and_look_ahead():
    p = Polyline(np.array([[0, 0], [10, 0], [10, 5]]))
    assert p.project(4.0, 0.5) == pytest.approx((4.0, 0.5))
    assert p.project(11.0, 3.0)[0] == pytest.approx(13.0)
    assert p.at(12.0)[:2] == pytest.approx((10.0, 2.0))
    assert p.project(10.0, 8.0)[0] == pytest.approx(18.0)     # the end extends straight
    # a belief moved back past the window's start projects to that start, not to s = 0
    assert p.project(3.0, 0.1, 3.5, 6.0)[0] == pytest.approx(3.5)
    assert p.project(12.0, 0.2, 3.5, 6.0)[0] == pytest.approx(6.0)


def _drive(belief: Belief, readings: bool, beta_true: float, metres: float = 6.0):
    """Roll straight on the counters (steering counter 0, the wheel off by beta_true)."""
    rng = np.random.default_rng(1)
    walls = WallSet(HALL)
    x, y, yaw, L, t = 1.0, 1.0, 0.0, 0.25, 0.0
    for k in range(int(metres / 0.01)):
        ds = 0.01
        yaw += ds * math.sin(beta_true) / L
        x, y = x + ds * math.cos(yaw), y + ds * math.sin(yaw)
        t += 0.033
        belief.predict(ds, 0.0, t)
        if readings and k % 10 == 0:
            r = walls.fan(x, y, yaw - math.pi / 4, PHI, 2.591) + 0.005 * rng.standard_normal()
            belief.update(walls, r, -math.pi / 4, t)
    return x, y, yaw


def test_the_belief_learns_a_wheel_out_of_step_from_the_45_degree_wall_readings():
    beta = math.radians(1.8)                  # one lost pulse: the counter reads 0
    b = Belief.at(BeliefSettings(), 1.0, 1.0, 0.0)
    x, y, yaw = _drive(b, True, beta, metres=2.0)
    assert abs(b.y - y) < 0.05 and abs(b.yaw - yaw) < math.radians(2)
    assert math.radians(0.5) < b.beta < math.radians(2.5)     # learning the offset
    dead = Belief.at(BeliefSettings(), 1.0, 1.0, 0.0)
    x, y, yaw = _drive(dead, False, beta, metres=2.0)
    assert abs(dead.y - y) > 0.2               # the counters alone do not see it


def test_a_reading_with_a_jamb_at_its_cone_edge_is_not_used():
    # a gap in the north wall at x 8..10, a back wall behind it at y = 3.8. From (7.4, 2.0)
    # a look at 48.5 deg meets the back wall, its cone's edge a degree clear of the jamb at
    # (8, 3): with the head a degree off, the true cone reads the jamb 1 m nearer. The
    # reading cannot tell the pose; a look along the plain wall, slanted, still is used
    m = parse_map({'name': 'jamb', 'robot_start': [1.0, 1.0, 0.0],
                   'walls': [{'id': 'south', 'points': [[0, 0], [20, 0]]},
                             {'id': 'north_a', 'points': [[0, 3], [8, 3]]},
                             {'id': 'north_b', 'points': [[10, 3], [20, 3]]},
                             {'id': 'back', 'points': [[7, 3.8], [11, 3.8]]}]})
    walls, head = WallSet(m), math.radians(48.5)
    b = Belief.at(BeliefSettings(), 7.4, 2.0, 0.0)
    assert 1.9 < b.predict_reading(walls, b.state, head) < 2.3
    c = b.update(walls, 1.15, head, 0.0)
    assert not c.used and c.reason == 'a wall end at the cone edge', c
    plain = Belief.at(BeliefSettings(), 2.0, 2.0, 0.0)
    r = walls.fan(2.0, 2.0, math.radians(60), PHI, 2.591)
    assert plain.update(walls, r + 0.01, math.radians(60), 0.0).used


def test_a_reading_that_two_walls_in_the_cone_may_give_is_not_used():
    # hall_132's end: the cone at -35 deg meets the far wall (1.66 m) and the followed wall
    # (1.69 m) near their corner. The reading of 1.30 m was the followed wall's, the heading
    # 5 deg off; the step taken on the far wall's return turned the belief 20 deg the other
    # way and moved it 0.45 m off the wall, and the robot steered into it. Away from the
    # corner the same reading of the followed wall alone corrects the heading
    m = parse_map({'name': 'end', 'robot_start': [2.0, 2.0, 0.0],
                   'walls': [{'id': 'south', 'points': [[1, 1], [21.5, 1]]},
                             {'id': 'north', 'points': [[1, 5], [21.5, 5]]},
                             {'id': 'far', 'points': [[21.5, 1], [21.5, 5]]}]})
    walls, head = WallSet(m), math.radians(-34.6)
    returns = walls.returns_by_wall(19.89, 1.95, math.radians(10.5) + head, PHI, 2.591)
    assert set(returns) == {'south', 'far'}, returns
    b = Belief.at(BeliefSettings(), 19.89, 1.95, math.radians(10.5), sd_yaw=math.radians(15))
    c = b.update(walls, 1.30, head, 0.0)
    assert not c.used and c.reason == 'two walls in the cone', c
    assert (b.x, b.y, b.yaw) == (19.89, 1.95, math.radians(10.5))
    alone = Belief.at(BeliefSettings(), 10.0, 1.95, math.radians(10.5), sd_yaw=math.radians(15))
    assert alone.update(walls, 1.45, head, 0.0).used
    assert math.degrees(alone.yaw) < 8.0, math.degrees(alone.yaw)


def test_no_echo_where_the_map_has_a_wall_in_reach_moves_the_belief_out_of_reach():
    # HALL's south wall 2.1 m below the belief (sd 0.2 m): a look straight at it reads
    # nothing, so the wall is beyond D_max (2.591 m): the belief moves away from it
    walls = WallSet(HALL)
    b = Belief.at(BeliefSettings(), 5.0, 2.1, 0.0, sd_xy=0.2)
    c = b.update(walls, math.inf, -math.pi / 2, 0.0)
    assert c.used and c.reason == 'no echo: beyond D_max', c
    assert b.y > 2.4 and b.sd()[1] < 0.2
    # where the cone clears a wall's end on the way, the belief moves only that far: the
    # wall below ends at x = 8; a look 60 deg right from 1 m up reads it at 1.06 m (its
    # 70 deg ray), and from 1.92 m up that ray passes the end (the full step: 2.5 m up)
    end = WallSet(parse_map({'name': 'end', 'robot_start': [1.0, 1.0, 0.0],
                             'walls': [{'id': 'south', 'points': [[0, 0], [8, 0]]}]}))
    b = Belief.at(BeliefSettings(), 7.3, 1.0, 0.0, sd_xy=0.5)
    c = b.update(end, math.inf, -math.pi / 3, 0.0)
    assert c.used and 1.85 < b.y < 2.1, (c, b.y)
    assert math.isinf(end.fan(b.x, b.y, b.yaw - math.pi / 3, PHI, 2.591))
    # the robot really heads 35 deg left of a sure belief: a look 45 deg right runs along
    # the hall, where the map has the wall at 1.2 m. Readings in a row like that: lost
    true_yaw = math.radians(35)
    assert math.isinf(walls.fan(5.0, 1.0, true_yaw - math.pi / 4, PHI, 2.591))
    sure = Belief.at(BeliefSettings(), 5.0, 1.0, 0.0)
    for _ in range(3):
        assert sure.update(walls, math.inf, -math.pi / 4, 0.0).reason == 'outside the gate'
    assert sure.lost == 1 and sure.sd()[2] > math.radians(15)
    # ... and no echo says nothing where the map's wall is near D_max anyway
    far = Belief.at(BeliefSettings(), 5.0, 0.6, -math.pi / 2)
    assert 2.591 - 0.35 < walls.fan(5.0, 0.6, math.pi / 2, PHI, 2.591) < 2.591
    c = far.update(walls, math.inf, math.pi, 0.0)
    assert not c.used and far.y == 0.6


def test_no_echo_into_a_part_of_the_map_not_placed_yet_is_not_used():
    m = parse_map({'name': 'unsure', 'robot_start': [1.0, 1.0, 0.0],
                   'walls': [{'id': 'south', 'points': [[0, 0], [40, 0]]},
                             {'id': 'north', 'points': [[0, 3], [40, 3]]}],
                   'uncertain': [{'name': 'north_side', 'shift': [0.0, 1.0],
                                  'range': [-0.5, 1.5],
                                  'area': [[0, 2.5], [40, 2.5], [40, 3.5], [0, 3.5]]}]})
    b = Belief.at(BeliefSettings(), 5.0, 1.0, 0.0)
    c = b.update(WallSet(m), math.inf, math.pi / 2, 0.0)        # north wall at 2 m, unsure
    assert not c.used and c.reason == 'no echo, walls unsure', c
    # placed, the same no echo is evidence: here so strong that it is the belief lost
    placed = b.update(WallSet(m, {'north_side': 0.0}), math.inf, math.pi / 2, 0.0)
    assert placed.reason == 'outside the gate', placed


class FakeRobot:
    def __init__(self):
        self.commands, self.pings = [], 0

    def command(self, drive=None, steering=None, head=None, head_speed=0.0):
        self.commands.append((drive, steering, head))

    def ping(self):
        self.pings += 1


ROUTE = {'segments': [{'index': 0, 'feedback': 'follow_wall', 'type': '2F', 'side': 'right',
                       'wall_distance': 1.0, 'start': 0.0, 'length': 10.0,
                       'max_length': 12.0,
                       'wall': {'id': 'south', 'geometry': [[0, 0], [40, 0]]},
                       'entry': {'x': 1.0, 'y': 1.0, 'yaw': 0.0},
                       'exit': {'x': 11.0, 'y': 1.0, 'yaw': 0.0},
                       'landmark': {'kind': 'opening', 'side': 'left', 'n': 1}}],
         'start_pose': (1.0, 1.0, 0.0), 'goal': (11.0, 5.0), 'length': 12.0}


def _program(until, window_contingency=True):
    body = [Instruction('measure_distance', {'head': math.pi / 2}),
            Instruction('steering_correction')]
    loop = Loop(body, until, (0, 200), [Instruction('stop')] if window_contingency else [],
                every=0.1)
    return Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}), loop], ROUTE)


def _run(ex: Executor, robot: FakeRobot, read, seconds: float = 60.0, heads: bool = False):
    """Advance the executor on made-up counters: 0.3 m/s straight, a reading per ping.

    ``read(x)`` gives the reading at the belief's x, or ``read(x, head)`` with ``heads``.
    """
    _drive_on(ex, robot, lambda _, head: read(ex.belief.x, head) if heads else
              read(ex.belief.x), seconds)
    return ex.tick()


def _drive_on(ex: Executor, robot: FakeRobot, read, seconds: float) -> float:
    """Drive straight at 0.3 m/s on made-up counters, ``read(metres, head)`` per ping.

    The truth is the counters' (the wheel in step, no slip): ``read`` gives the reading
    from ``metres`` driven, with the head at ``head``. Return the metres driven.
    """
    enc, t, pinged = 0.0, 0.0, 0
    ex.on_counters(t, enc, 0.0, 0.0)
    while t < seconds and ex.tick() is None:
        t += 0.05
        enc += 0.3 * 0.05 if ex.drive_on else 0.0
        ex.on_counters(t, enc, 0.0, ex.head_target)
        if robot.pings > pinged:
            pinged = robot.pings
            ex.on_reading(Reading(t, read(enc, ex.head_target), ex.head_target, 2.591))
    return enc


def _opening_then_stop():
    """Return a loop until the first opening on the left (window 4-8 m), then 'stop here'."""
    until = {'event': 'opening', 'side': 'left', 'n': 1, 'window': [4.0, 8.0],
             'wall_distance': 2.0, 'depth': 0.5}
    prog = _program(until)
    prog.body.append(Instruction('fail', {'reason': 'stop here'}))
    return prog


def test_a_loop_ends_on_its_opening_and_the_route_moves_with_it():
    robot = FakeRobot()
    ex = Executor(_opening_then_stop(), HALL, robot)
    # the readings say the left wall has a gap from x = 7 on (the map has none)
    out = _run(ex, robot, lambda x: math.inf if x > 7.0 else 2.0)
    assert out.outcome == 'plan_failed' and out.reason == 'stop here'
    ev = [e for e in ex.events if e['kind'] == 'opening']
    assert ev and 5.7 < ev[0]['position'] < 6.6, ex.events     # x = 7: 6 m from the start


def test_a_stop_whose_look_is_the_awaited_opening_still_takes_its_other_looks():
    # the check stops at x = 5 and looks left, into the opening the loop awaits, then right:
    # the loop ends on that first look, but the check's look right is still taken before
    # the program goes on (the check is not cut short by the event it found)
    robot = FakeRobot()
    ex = Executor(_opening_then_stop(), HALL, robot)
    enc, t, pinged, looks = 0.0, 0.0, 0, []
    ex.on_counters(t, enc, 0.0, 0.0)
    while t < 60.0 and ex.tick() is None:
        if ex.belief.x > 5.0 and not looks:
            ex._stop_and_look([math.pi / 2, -math.pi / 2], ('travel', 'position', 'wait'))
            looks.append('stopped')
        t += 0.05
        enc += 0.3 * 0.05 if ex.drive_on else 0.0
        ex.on_counters(t, enc, min(ex.steer_cmd, ex.lim.steer_limit), ex.head_target)
        if robot.pings > pinged:
            pinged = robot.pings
            left = ex.head_target > 0
            r = (math.inf if looks else 2.0) if left else 1.0
            ex.on_reading(Reading(t, r, ex.head_target, 2.591))
            if looks:
                looks.append(('opening' in [e['kind'] for e in ex.events], left))
    assert ex.outcome.reason == 'stop here', ex.outcome
    # a look to the right after the opening was seen
    assert (True, False) in looks, looks


def test_in_a_landmark_stretch_a_wall_not_followed_corrects_the_belief():
    # a turn's 3F stretch: its scans read the walls beyond the corner, which no segment
    # follows; here the north wall reads 1.7 m where the belief puts it 2.0 m away
    follow = ROUTE['segments'][0]
    route = dict(ROUTE, segments=[
        dict(follow, length=2.0, max_length=2.0, exit={'x': 3.0, 'y': 1.0, 'yaw': 0.0},
             landmark={'kind': 'region_change'}),
        {'index': 1, 'feedback': 'track_landmark', 'type': '3F', 'start': 2.0, 'length': 10.0,
         'max_length': 10.0, 'wall': None, 'entry': {'x': 3.0, 'y': 1.0, 'yaw': 0.0},
         'exit': {'x': 13.0, 'y': 1.0, 'yaw': 0.0}, 'landmark': {'kind': 'goal'}}])
    loop = Loop([Instruction('measure_distance', {'head': math.pi / 2})],
                {'event': 'position', 'at': 9.0}, (0, 200), [], every=0.1)
    prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}),
                         Instruction('follow', {'segment': 1}), loop,
                         Instruction('fail', {'reason': 'stop here'})], route)
    robot = FakeRobot()
    ex = Executor(prog, HALL, robot)
    out = _run(ex, robot, lambda x: 1.7)
    assert out.reason == 'stop here', out
    assert ex.segment == 1 and ex.belief.y > 1.15, (ex.segment, ex.belief.y)


def test_a_window_passed_without_the_event_ends_in_the_contingency_and_plan_failed():
    robot = FakeRobot()
    until = {'event': 'opening', 'side': 'left', 'n': 1, 'window': [4.0, 6.0]}
    ex = Executor(_program(until), HALL, robot)
    out = _run(ex, robot, lambda x: 2.0)
    assert out.outcome == 'plan_failed' and 'without opening 1 on the left' in out.reason
    assert 6.4 < ex.position < 7.5                # ended just past the window + margin
    assert robot.commands[-1][0] == 0.0           # drive off


def test_a_position_loop_whose_iterations_ran_out_drives_on_to_a_position_just_ahead():
    # the last iteration ends with the belief short of the loop's position (a stop's looks
    # moved it back): up to a metre short the robot drives on to it; further, the plan fails
    for last, ends in ((2.2, 'stop here'), (1.5, 'iterations passed without position')):
        robot = FakeRobot()
        loop = Loop([Instruction('wait', {'position': last})], {'event': 'position', 'at': 3.0},
                    (1, 1), [Instruction('fail', {'reason': 'the contingency'})], every=1.0)
        prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                             Instruction('set_drive', {'on': True}), loop,
                             Instruction('fail', {'reason': 'stop here'})], ROUTE)
        said = []
        ex = Executor(prog, HALL, robot, log=said.append)
        out = _run(ex, robot, lambda x: 1.0)
        assert out.outcome == 'plan_failed', out
        if ends == 'stop here':
            assert out.reason == 'stop here' and 3.0 <= ex.position < 3.2, (out, ex.position)
        else:
            assert any(ends in m for m in said), said
            assert ex.position < 2.0, ex.position


def test_cancel_and_collision_stop_the_robot():
    for how in ('cancel', 'collision'):
        robot = FakeRobot()
        ex = Executor(_program({'event': 'position', 'at': 100.0}), HALL, robot)
        ex.on_counters(0.0, 0.0, 0.0, 0.0)
        ex.tick()
        ex.cancel() if how == 'cancel' else ex.on_collision(1.0, 'north:0')
        assert ex.tick().outcome == ('cancelled' if how == 'cancel' else 'collided')
        assert robot.commands[-1][0] == 0.0


def test_the_belief_moves_on_while_the_robot_coasts_uncounted():
    # the encoder stops counting at drive-off (2.2.1): the belief adds the expected coast
    robot = FakeRobot()
    prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}),
                         Instruction('wait', {'distance': 2.0}),
                         Instruction('stop'),
                         Instruction('fail', {'reason': 'done'})], ROUTE)
    ex = Executor(prog, HALL, robot)
    ex.room_look_every = 0.0        # the made-up sonar reads 2 m at any head: no looks abeam
    _run(ex, robot, lambda x: 2.0)
    coast = 0.3 ** 2 / (2 * ex.lim.surfaces['tile'])         # 0.15 m on tile
    assert ex.encoder == pytest.approx(2.0, abs=0.02)
    assert ex.belief.x - 1.0 == pytest.approx(2.0 + coast, abs=0.03)


def test_a_loop_split_in_two_hands_over_and_its_event_is_not_awaited_twice():
    robot = FakeRobot()
    until = {'event': 'opening', 'side': 'left', 'n': 1, 'window': [4.0, 8.0],
             'wall_distance': 2.0, 'depth': 0.5}
    body = [Instruction('measure_distance', {'head': math.pi / 2})]
    first = Loop(list(body), dict(until), (3, 5), [], every=0.5)        # bounded run
    rest = Loop(list(body), dict(until), (0, 20), [Instruction('stop')], every=0.5)
    prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}), first, rest,
                         Instruction('fail', {'reason': 'after the loops'})], ROUTE)
    log = []
    ex = Executor(prog, HALL, robot, log=log.append)
    # the gap is at x = 7 (6 m on), after the first loop's 5 iterations (2.5 m) are spent:
    # the remainder loop takes over (no contingency, no looking on in the first)
    out = _run(ex, robot, lambda x: math.inf if x > 7.0 else 2.0)
    assert out.reason == 'after the loops', out
    assert [e['kind'] for e in ex.events] == ['opening']
    assert sum(m.startswith('enter loop') for m in log) == 2, log


def _far_wall_program(until, route=ROUTE, times=(1, 400), every=0.1) -> Program:
    """Drive on at 0.3 m/s looking ahead every ``every`` m until the far wall; then 'seen'."""
    loop = Loop([Instruction('measure_distance', {'head': 0.0})], until, times, [],
                every=every)
    return Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}), loop,
                         Instruction('fail', {'reason': 'seen'})], route)


def test_spent_iterations_look_on_to_the_end_of_the_window():
    robot = FakeRobot()
    until = {'event': 'far_wall', 'distance': 1.5, 'window': [4.0, 6.0]}
    prog = _far_wall_program(until, times=(1, 2), every=0.5)
    ex = Executor(prog, HALL, robot)
    # a wall ahead comes within 1.5 m only at x = 6.2 (5.2 m on): past the two iterations
    out = _run(ex, robot, lambda x: 1.0 if x > 6.2 else math.inf)
    assert out.reason == 'seen', out
    assert 5.0 < ex.events[0]['position'] < 5.6


LONG = parse_map({'name': 'long', 'robot_start': [2.0, 2.0, 0.0],
                  'walls': [{'id': 'south', 'points': [[1, 1], [19, 1]]},
                            {'id': 'north', 'points': [[1, 5], [19, 5]]},
                            {'id': 'far', 'points': [[19, 1], [19, 5]]}],
                  'uncertain': [{'name': 'length', 'area': [[17, 0.5], [20.5, 0.5],
                                                            [20.5, 5.5], [17, 5.5]],
                                 'shift': [1.0, 0.0], 'range': [-2.5, 2.5]}]})


def test_a_longer_reading_of_a_side_wall_that_only_slides_is_used():
    # hall_132's end: the far wall is not placed yet and the south wall's end moves with it,
    # so a look at the south wall ahead reaches into the part not placed. A reading 0.35 m
    # longer than the map says is the belief off the wall (no placement of the far wall
    # reads that far without one across the metre just driven), not an opening elsewhere
    walls = WallSet(LONG)
    b = Belief.at(BeliefSettings(), 17.0, 2.0, 0.0, sd_xy=0.1)
    assert walls.fan_uncertain(17.0, 2.0, -math.pi / 4, PHI, 2.591)
    predicted = walls.fan(17.0, 2.0, -math.pi / 4, PHI, 2.591)
    c = b.update(walls, predicted + 0.35, -math.pi / 4, 0.0)
    assert c.used and b.y > 2.05, (c, b.y)
    # a side wall whose gap (a corridor's mouth) slides with the part not placed: the same
    # longer reading may look into the gap, so it is not used
    gap = parse_map({'name': 'gap', 'robot_start': [2.0, 2.0, 0.0],
                     'walls': [{'id': 'south_a', 'points': [[1, 1], [17.5, 1]]},
                               {'id': 'south_b', 'points': [[18.5, 1], [30, 1]]},
                               {'id': 'north', 'points': [[1, 5], [30, 5]]}],
                     'uncertain': [{'name': 'mouth', 'area': [[17.5, 0.5], [18.5, 0.5],
                                                              [18.5, 1.5], [17.5, 1.5]],
                                    'shift': [1.0, 0.0], 'range': [-1.5, 1.5]}]})
    walls = WallSet(gap)
    b = Belief.at(BeliefSettings(), 16.3, 2.0, 0.0, sd_xy=0.1)
    predicted = walls.fan(16.3, 2.0, -math.pi / 4, PHI, 2.591)
    assert predicted < 2.0 and walls.fan_uncertain(16.3, 2.0, -math.pi / 4, PHI, 2.591)
    c = b.update(walls, predicted + 0.35, -math.pi / 4, 0.0)
    assert not c.used and c.reason == 'longer, uncertain walls', c


def test_a_side_wall_met_at_a_slant_is_not_taken_for_the_far_wall():
    # hall_132's case: 0.6 m off the followed wall, a heading drifted a few degrees toward
    # it gives an echo of it at 2.5 m that looks like the far wall; a wall across the way
    # comes nearer as the robot drives, the side wall does not
    until = {'event': 'far_wall', 'distance': 2.59, 'window': [8.0, 18.0]}
    prog = _far_wall_program(until, dict(ROUTE, start_pose=(2.0, 1.6, 0.0)))
    for far_at, side in ((16.0, True), (16.0, False)):
        robot = FakeRobot()
        ex = Executor(prog, LONG, robot)
        # the side wall reads 2.5 m from x = 12 on, at its cone's edge looking ahead (not 12
        # deg aside); the far wall (moved to 16) 2.5 m before it, at any head near ahead
        out = _run(ex, robot,
                   lambda x, h: min(2.5 if side and x > 12.0 and abs(h) < 0.1 else math.inf,
                                    far_at - x if far_at - x < 2.59 else math.inf),
                   seconds=200.0, heads=True)
        assert out.reason == 'seen', out
        seen_at = 1.0 + ex.events[0]['position']        # the route starts at x = 1
        # where the far wall came into range, or one confirming look (0.25 m) later
        assert far_at - 2.59 - 0.1 < seen_at < far_at - 2.59 + 0.5, (side, seen_at)


def test_a_side_wall_coming_nearer_at_a_slant_is_told_from_the_far_wall_by_a_look_aside():
    # hall_132 seeds 27 and 33: from x = 13 the robot veers 12 deg toward the south wall for
    # 0.6 m. The cone's edge meets that wall at 1.6 m, coming nearer nearly as fast as the
    # robot drives, where the far wall may be (it may be 2.5 m nearer than drawn). A look
    # turned 12 deg away from the side wall reads nothing: not the far wall. The real one,
    # at x = 19, is seen 2.59 m before it
    until = {'event': 'far_wall', 'distance': 2.59, 'window': [8.0, 18.0]}
    prog = _far_wall_program(until, dict(ROUTE, start_pose=(2.0, 1.6, 0.0)))
    robot, walls, said = FakeRobot(), WallSet(LONG), []
    ex = Executor(prog, LONG, robot, log=said.append)
    slant = math.radians(12.0)

    def read(x, head):
        veer = min(max(x - 13.0, 0.0), 0.6)
        yaw = -slant if 13.0 <= x < 13.6 else 0.0
        return walls.fan(x, 1.6 - veer * math.tan(slant), yaw + head, PHI, 2.591)

    out = _run(ex, robot, read, seconds=200.0, heads=True)
    assert out.reason == 'seen', out
    assert any('a side wall at a slant' in m for m in said), said
    seen_at = 1.0 + ex.events[0]['position']        # the route starts at x = 1
    assert 19.0 - 2.59 - 0.1 < seen_at < 19.0 - 2.59 + 0.5, seen_at


def test_a_far_wall_look_awaiting_confirmation_gets_its_second_look_when_due():
    # the plan looks ahead only every metre; a look a slanted side wall could explain is
    # confirmed by a ping 0.25 m on (turned 12 deg away from that wall), not a metre later
    until = {'event': 'far_wall', 'distance': 2.59, 'window': [8.0, 18.0]}
    prog = _far_wall_program(until, dict(ROUTE, start_pose=(2.0, 1.6, 0.0)), every=1.0)
    robot = FakeRobot()
    ex = Executor(prog, LONG, robot)
    far_at = 16.0
    out = _run(ex, robot, lambda x: far_at - x if far_at - x < 2.59 else math.inf,
               seconds=200.0)
    assert out.reason == 'seen', out
    first = min(x for x in np.arange(1.0, 16.0, 1.0) + 1.0 if far_at - x < 2.59)
    seen_at = 1.0 + ex.events[0]['position']
    assert first + 0.2 < seen_at < first + 0.5, (first, seen_at)


def test_a_far_wall_awaiting_its_confirming_look_is_taken_at_the_window_end():
    # a look that a side wall at a slant could explain waits for a second one; when the
    # window's end (+ margin) comes first, the map's bound says the wall is there
    end = parse_map({'name': 'end', 'robot_start': [2.0, 1.6, 0.0],
                     'walls': [{'id': 'south', 'points': [[1, 1], [19, 1]]},
                               {'id': 'north', 'points': [[1, 5], [19, 5]]},
                               {'id': 'far', 'points': [[19, 1], [19, 5]]}]})
    until = {'event': 'far_wall', 'distance': 2.59, 'window': [8.0, 14.0], 'margin': 0.5}
    prog = _far_wall_program(until, dict(ROUTE, start_pose=(2.0, 1.6, 0.0)))
    for read_at, seen in ((15.3, True), (14.0, False)):
        robot = FakeRobot()
        ex = Executor(prog, end, robot)
        ex.idle_ping_every = 0.0        # no ping between the plan's looks: no second look
        # one reading of 2.5 m (the far wall, or the south wall 0.6 m off at a slant)
        out = _run(ex, robot, lambda x: 2.5 if read_at <= x < read_at + 0.1 else math.inf,
                   seconds=200.0)
        if seen:
            assert out.reason == 'seen', out
            e = ex.events[0]            # the route starts at x = 1; the range as driven on
            assert 14.5 < e['position'] < 15.0, e
            assert e['range'] == pytest.approx(2.5 - (e['position'] - (read_at - 1.0)), abs=0.1)
        else:                           # read more than a metre before the window's end
            assert out.outcome == 'plan_failed' and 'without far_wall' in out.reason, out


def _sure_far_wall():
    """Return a hallway whose far wall (x = 19) is sure, and a far-wall program along it."""
    end = parse_map({'name': 'end', 'robot_start': [2.0, 2.5, 0.0],
                     'walls': [{'id': 'south', 'points': [[1, 0], [19, 0]]},
                               {'id': 'north', 'points': [[1, 5], [19, 5]]},
                               {'id': 'far', 'points': [[19, 0], [19, 5]]}]})
    seg = dict(ROUTE['segments'][0], length=15.0, max_length=16.0, wall_distance=2.5,
               wall={'id': 'south', 'geometry': [[1, 0], [19, 0]]},
               entry={'x': 2.0, 'y': 2.5, 'yaw': 0.0}, exit={'x': 17.0, 'y': 2.5, 'yaw': 0.0},
               landmark={'kind': 'far_wall', 'wall': {'id': 'far',
                                                      'geometry': [[19, 0], [19, 5]]}})
    route = dict(ROUTE, segments=[seg], start_pose=(2.0, 2.5, 0.0), goal=(17.0, 2.5))
    until = {'event': 'far_wall', 'distance': 2.59, 'window': [10.0, 18.0]}
    return end, _far_wall_program(until, route)


def test_a_far_wall_the_map_is_sure_of_moves_the_belief_to_it():
    # the belief runs 1 m ahead of the robot; the far wall (no uncertain group) is read at
    # D_max's edge, where the filter takes no echo: the event moves the belief back
    end, prog = _sure_far_wall()
    robot = FakeRobot()
    ex = Executor(prog, end, robot)
    out = _run(ex, robot, lambda x: 19.0 - (x - 1.0) if 2.545 <= 19.0 - (x - 1.0) < 2.59
               else math.inf, seconds=200.0)
    assert out.reason == 'seen', out
    truth = 19.0 - ex.events[0]['range']            # where the robot was when it read it
    assert abs(ex.belief.x - truth) < 0.3, (ex.belief.x, truth)


def _goal_before_far_wall(goal):
    """Return a hallway whose far wall (x = 19) is sure, and a far-wall program to ``goal``."""
    seg = dict(ROUTE['segments'][0], length=15.0, max_length=16.0, wall_distance=1.5,
               wall={'id': 'south', 'geometry': [[1, 1], [19, 1]]},
               entry={'x': 2.0, 'y': 2.5, 'yaw': 0.0}, exit={'x': 17.0, 'y': 2.5, 'yaw': 0.0},
               landmark={'kind': 'far_wall', 'wall': {'id': 'far',
                                                      'geometry': [[19, 1], [19, 5]]}})
    sure = parse_map({'name': 'end', 'robot_start': [2.0, 2.5, 0.0],
                      'walls': [{'id': 'south', 'points': [[1, 1], [19, 1]]},
                                {'id': 'north', 'points': [[1, 5], [19, 5]]},
                                {'id': 'far', 'points': [[19, 1], [19, 5]]}]})
    route = dict(ROUTE, segments=[seg], start_pose=(2.0, 2.5, 0.0), goal=goal)
    until = {'event': 'far_wall', 'distance': 2.59, 'window': [10.0, 18.0]}
    return sure, _far_wall_program(until, route)


def test_a_goal_reached_before_its_far_wall_ends_the_route_there():
    # second_left's lab lies 2.5 m before its corridor's end, about D_max: a far wall read
    # late (over DDS) came after the goal, and the program ended past it. Where the goal's
    # place is known and the wall lies beyond the sonar's sure reach from it, the robot
    # stops at it; where the goal moves with the wall, it drives on (and where the wall
    # reads from the goal it drives on too: the test above, the belief 1 m ahead)
    sure = _goal_before_far_wall((15.0, 2.5))[0]
    for world, goal, far_at in ((sure, (15.0, 2.5), 19.0), (LONG, (17.5, 2.5), 21.0)):
        robot = FakeRobot()
        ex = Executor(_goal_before_far_wall(goal)[1], world, robot)
        out = _run(ex, robot, lambda x: far_at - x if far_at - x < 2.59 else math.inf,
                   seconds=200.0)
        if world is sure:               # the wall (read from x = 16.4 on) comes after it
            assert out.outcome == 'arrived', out
            assert abs(ex.belief.x - 15.0) < 0.2, ex.belief.x
            assert [e['kind'] for e in ex.events] == ['goal_before_far_wall']
        else:                           # the goal moves with the wall: the loop goes on
            assert out.reason == 'seen', out
            assert ex.belief.x > 18.0, ex.belief.x


def test_a_creep_whose_looks_ahead_never_meet_the_far_wall_ends_plan_failed():
    # the lab 2.5 m before the end wall: at the goal by the counters the robot creeps on at
    # SLOW looking ahead (no looks abeam meanwhile). With the wall 0.3 m further than the
    # map has it, it reads the goal's distance some 0.5 m in and the robot stops 2.5 m
    # before the true wall; where no look meets it
    # (over DDS, second_left seed 0's belief had gone up the corridor while the robot
    # drove back down the hallway) the creep is spent with every look past where the map
    # has the wall: not at the goal
    world, prog = _goal_before_far_wall((16.5, 2.5))
    for far in (19.3, None):
        truth = WallSet(parse_map({'name': 'end', 'robot_start': [2.0, 2.5, 0.0], 'walls': [
            {'id': 'south', 'points': [[1, 1], [25, 1]]},
            {'id': 'north', 'points': [[1, 5], [25, 5]]}] + ([
                {'id': 'far', 'points': [[far, 1], [far, 5]]}] if far else [])}))
        robot = FakeRobot()
        ex = Executor(prog, world, robot)
        enc = _drive_on(ex, robot, lambda d, head: truth.fan(2.0 + d, 2.5, head, PHI, 2.591),
                        200.0)
        out = ex.tick()
        creep = [e for e in ex.events if e['kind'] == 'goal_creep']
        assert len(creep) == 1, ex.events
        if far:
            assert out.outcome == 'arrived', out
            assert creep[0]['wall'] is not None and 0.2 < creep[0]['crept'] < 0.55, creep
            assert 16.7 < 2.0 + enc < 16.85, enc       # 2.5 m before the true wall
        else:
            assert out.outcome == 'plan_failed' and 'no far wall ahead' in out.reason, out
            assert creep[0]['wall'] is None and creep[0]['unseen'] >= 3, creep
            assert not ex.drive_on


def _short_of_the_goal_wall(y: float) -> Executor:
    """Return an executor on the goal-before-its-far-wall program, its belief 0.2 m short."""
    world, prog = _goal_before_far_wall((16.5, 2.5))
    ex = Executor(prog, world, FakeRobot())
    ex.on_counters(0.0, 0.0, 0.0, 0.0)
    ex.tick()
    b = ex.belief
    b.history.clear()
    b.x, b.y, b.yaw = 16.3, y, 0.0
    b.P[:3, :3] = np.diag([0.2 ** 2, 0.2 ** 2, math.radians(4.5) ** 2])
    return ex


def test_a_far_wall_look_at_the_goal_stops_the_robot_when_a_side_wall_is_the_less_likely():
    # second_left seed 6 at the node's timing: the belief ran 0.4 m behind; the look ahead
    # read the end wall at 2.35 m (the lab 2.50 m from it), but a side wall met 10 deg off
    # could give it too, and while that waited for its second look the robot drove on
    # 0.25 m past. Taken as the wall (0.35 m behind is under 2 sds along; 10 deg off is over
    # 2 sds of heading), the belief moves and the robot stops; a side wall 2 deg off (under
    # one sd) is the likelier, and a reading further than the goal's says nothing yet
    for reading, slant_deg, stops in ((2.35, 10.0, True), (2.35, 2.0, False),
                                      (2.56, 10.0, False)):
        ex = _short_of_the_goal_wall(2.5)
        b = ex.belief
        first = _FarWallCandidate(reading, ex.odometer, None, [math.radians(slant_deg)])
        assert ex._far_wall_at_goal(first, 0.0, 0.0) is stops, (reading, slant_deg)
        if stops:
            assert b.x == pytest.approx(19.0 - reading, abs=0.02), b.x
            assert ex.stack[-1].nodes[0].op == 'goal'
            assert ex.events[-1]['kind'] == 'far_wall_at_goal'
        else:
            assert b.x == 16.3 and not any(e['kind'] == 'far_wall_at_goal' for e in ex.events)


def test_a_far_wall_look_at_the_goal_taken_standing_ends_arrived_with_the_belief_aside():
    # second_left seed 8 over DDS: the far-wall loop's look ahead, taken with the drive off
    # at SLOW, read the end wall at 2.51 m, the lab 2.50 m from it; the belief moved on to
    # 0.01 m short of the goal along the beam but stayed 0.12 m across it. The stop at the
    # goal must end the run there (the robot was 0.03 m from the true lab), not read "the
    # drive is off short of the goal" as a failure; the program's end weighs the offset
    # against goal_tolerance
    ex = _short_of_the_goal_wall(2.62)
    b = ex.belief
    ex.speed = ex.lim.speeds[0]
    ex._drive(False)
    first = _FarWallCandidate(2.51, ex.odometer, None, [math.radians(10.0)])
    assert ex._far_wall_at_goal(first, 0.0, 0.0)
    out = None
    for k in range(1, 100):
        ex.on_counters(0.05 * k, 0.0, 0.0, 0.0)
        out = ex.tick()
        if out is not None:
            break
    assert out is not None and out.outcome == 'arrived', out
    assert not ex.drive_on
    assert b.x == pytest.approx(16.49, abs=0.02) and b.y == pytest.approx(2.62, abs=0.01)


def test_a_far_wall_not_placed_yet_does_not_move_the_belief():
    # LONG's far wall lies anywhere in x 16.5..21.5: a reading of it says little about
    # the robot until it is placed; a wall the map is sure of moves the belief as before
    walls = WallSet(LONG)
    b = Belief.at(BeliefSettings(), 17.0, 3.0, 0.0)
    c = b.update(walls, 1.85, 0.0, 0.0)          # 0.15 m nearer than the nominal 2.0 m
    assert abs(b.x - 17.0) < 0.02, (c, b.x)
    placed = WallSet(LONG, {'length': 0.0})
    b = Belief.at(BeliefSettings(), 17.0, 3.0, 0.0)
    b.update(placed, 1.85, 0.0, 0.0, placement={'length': 0.02})
    assert b.x - 17.0 > 0.05, b.x
    b = Belief.at(BeliefSettings(), 10.0, 2.0, 0.0)
    b.update(walls, 0.8, -math.pi / 2, 0.0)
    assert 2.0 - b.y > 0.05, b.y


def test_a_scan_starts_from_the_end_the_head_is_at():
    # after a look abeam the next scan starts there: its first look is the side wall's
    scan = Instruction('scan', {'from': -math.radians(18), 'to': -math.pi / 2,
                                'step': math.radians(10)})
    prog = Program('g', [Instruction('set_head', {'angle': -math.pi / 2}), scan], ROUTE)
    robot = FakeRobot()
    ex = Executor(prog, HALL, robot)
    _run(ex, robot, lambda x: 1.0, seconds=30.0)
    heads = [round(math.degrees(h)) for _, _, h in robot.commands if h is not None]
    assert heads == [-90, -88, -78, -68, -58, -48, -38, -28, -18], heads   # the same 8 looks


GAP = parse_map({'name': 'gap', 'robot_start': [1.0, 1.0, 0.0],
                 'walls': [{'id': 'south', 'points': [[0, 0], [40, 0]]},
                           {'id': 'north_a', 'points': [[0, 3], [8, 3]]},
                           {'id': 'north_b', 'points': [[10, 3], [40, 3]]}]})


def test_an_opening_the_map_is_sure_of_moves_the_belief_not_the_route():
    # the map has the gap at x = 8..10 and no uncertain part: an edge seen 0.6 m earlier by
    # the counters moves the belief on 0.6 m more, and the route stays where the map has it
    until = {'event': 'opening', 'side': 'left', 'n': 1, 'window': [5.0, 9.0],
             'wall_distance': 2.0, 'depth': 0.5}
    shifts = []
    for edge in (8.0, 7.4):
        robot, said = FakeRobot(), []
        prog = _program(until)
        prog.body.append(Instruction('fail', {'reason': 'stop here'}))
        ex = Executor(prog, GAP, robot, log=said.append)
        out = _run(ex, robot, lambda x: math.inf if edge < x < edge + 2.0 else 2.0)
        assert out.reason == 'stop here', out
        ev = [e for e in ex.events if e['kind'] == 'opening'][0]
        assert ev['group'] is None and ev['moved'] == [0.0, 0.0]
        assert ex.anchored_segment == -1 and not np.any(ex.offset)
        moved = [m for m in said if 'belief moved' in m]
        assert len(moved) == 1, said
        shifts.append(float(moved[0].split('(')[1].split(',')[0]))
    assert 0.45 < shifts[1] - shifts[0] < 0.75, shifts      # the looks are 0.1 m apart


def test_an_edge_between_two_looks_moves_the_belief_by_its_doubt_cut_to_them():
    # the belief is sure within 0.1 m: a bracket that holds no error leaves it, one wholly
    # ahead moves it to just inside its nearer end, and a wide doubt takes the bracket's middle
    assert _bracket_mean(-0.3, 0.3, 0.1) == pytest.approx(0.0, abs=1e-9)
    assert 0.2 < _bracket_mean(0.2, 0.7, 0.1) < 0.3
    assert _bracket_mean(-0.7, -0.2, 0.1) == pytest.approx(-_bracket_mean(0.2, 0.7, 0.1))
    assert _bracket_mean(0.2, 0.7, 10.0) == pytest.approx(0.45, abs=0.01)
    assert _bracket_mean(3.0, 3.5, 0.1) == 3.0          # far in the tail: its nearer end


# a corridor along x, 2 m wide; a room north of it, its door a 1 m gap at x = 9.5..10.5
DOOR = parse_map({'name': 'door', 'robot_start': [1.0, 1.0, 0.0],
                  'walls': [{'id': 'south', 'points': [[0, 0], [20, 0]]},
                            {'id': 'north_a', 'points': [[0, 2], [9.5, 2]]},
                            {'id': 'north_b', 'points': [[10.5, 2], [20, 2]]},
                            {'id': 'room', 'points': [[6, 2], [6, 6], [14, 6], [14, 2]]}]})
DOOR_ROUTE = {
    'segments': [
        {'index': 0, 'feedback': 'follow_wall', 'type': '1F', 'side': 'left',
         'wall_distance': 1.0, 'start': 0.0, 'length': 9.0, 'max_length': 9.0,
         'wall': {'id': 'north_a', 'geometry': [[0, 2], [20, 2]]},
         'entry': {'x': 1.0, 'y': 1.0, 'yaw': 0.0}, 'exit': {'x': 10.0, 'y': 1.0, 'yaw': 0.0},
         'landmark': {'kind': 'door', 'side': 'left', 'n': 1,
                      'door': {'geometry': [[9.5, 2.0], [10.5, 2.0]], 'gap': 1.0}}},
        {'index': 1, 'feedback': 'none', 'type': '3F', 'start': 9.0, 'length': 3.0,
         'entry': {'x': 10.0, 'y': 1.0, 'yaw': math.pi / 2},
         'exit': {'x': 10.0, 'y': 4.0, 'yaw': math.pi / 2},
         'path': [[10.0, 1.0], [10.0, 4.0]], 'landmark': {'kind': 'goal'}}],
    'start_pose': (1.0, 1.0, 0.0), 'goal': (10.0, 4.0), 'length': 12.0}


def _door_program():
    until = {'event': 'opening', 'side': 'left', 'n': 1, 'window': [8.0, 10.0],
             'wall_distance': 1.0, 'depth': 0.5}
    return Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}),
                         Instruction('follow', {'segment': 0}),
                         Loop([Instruction('wait', {'distance': 0.3})], until, (0, 100)),
                         Instruction('follow', {'segment': 1}),
                         Instruction('goal', {})], DOOR_ROUTE)


def _drive_through_door(world, off):
    """Run the door program on made-up counters; the truth is the belief moved by off(ex).

    ``off(ex)`` is (dx, dy) or (dx, dy, dyaw).

    Returns the executor, the belief's x where the wheel reached its left stop, and the
    belief's error against that truth at the end.
    """
    robot, truth = FakeRobot(), WallSet(world)
    ex = Executor(_door_program(), world, robot)
    enc, t, pinged, homed_at = 0.0, 0.0, 0, None
    ex.on_counters(t, enc, 0.0, 0.0)
    while t < 200.0 and ex.tick() is None:
        t += 0.05
        enc += ex.speed * 0.05 if ex.drive_on else 0.0
        steer = min(ex.steer_cmd, ex.lim.steer_limit)
        if steer >= ex.lim.steer_limit - 1e-9 and homed_at is None:
            homed_at = ex.belief.x
        ex.on_counters(t, enc, steer, ex.head_target)
        if robot.pings > pinged:
            pinged = robot.pings
            b, (dx, dy, *dyaw) = ex.belief, off(ex)
            r = truth.fan(b.x + dx, b.y + dy, b.yaw + sum(dyaw) + ex.head_target,
                          ex.lim.half_angle, ex.lim.d_max, ex.lim.rays)
            ex.on_reading(Reading(t, r, ex.head_target, ex.lim.d_max))
    return ex, homed_at, off(ex)


def test_before_a_door_the_robot_stops_homes_looks_and_finds_the_jamb():
    # the encoder reads 0.2 m short: the true robot is 0.2 m further along than believed.
    # Before the turn into the door the check stops, homes the wheel, looks twice at the
    # door's wall and creeps on with a look forward of abeam until the near jamb: the belief
    # moves the 0.2 m on, and the robot goes through the gap to the goal
    ex, homed_at, _ = _drive_through_door(DOOR, lambda ex: (0.2, 0.0) if 'door_jamb' not in
                                          [e['kind'] for e in ex.events] else (0.0, 0.0))
    kinds = [e['kind'] for e in ex.events]
    assert 'door_check' in kinds and 'door_jamb' in kinds, ex.events
    check = ex.events[kinds.index('door_check')]
    assert len(check['looks']) == 2 and all(90 <= a <= 150 for a in check['looks']), check
    assert check['jamb_look'] == 70.0
    assert homed_at is not None and 8.5 < homed_at < 9.2, homed_at   # stopped before the turn
    jamb = ex.events[kinds.index('door_jamb')]
    assert 0.12 < jamb['moved'] < 0.28, jamb
    assert ex.outcome is not None and ex.outcome.outcome == 'arrived', ex.outcome


def test_in_the_room_behind_the_door_the_robot_looks_at_its_nearer_side_wall():
    # the plan has no look behind the door: in a room whose west wall is 1.2 m from the
    # door's middle the robot looks at that wall abeam every 0.2 m to the goal; in a room
    # whose walls are beyond the sonar's reach it does not look
    walls = [{'id': 'south', 'points': [[0, 0], [20, 0]]},
             {'id': 'north_a', 'points': [[0, 2], [9.5, 2]]},
             {'id': 'north_b', 'points': [[10.5, 2], [20, 2]]},
             {'id': 'room', 'points': [[8.8, 2], [8.8, 6], [14, 6], [14, 2]]}]
    narrow = parse_map({'name': 'narrow', 'robot_start': [1.0, 1.0, 0.0], 'walls': walls})
    looks = {}
    for name, world in (('narrow', narrow), ('wide', DOOR)):
        ex, _, _ = _drive_through_door(world, lambda ex: (0.0, 0.0))
        assert ex.outcome is not None and ex.outcome.outcome == 'arrived', (name, ex.outcome)
        looks[name] = ex._room_looked_at
    # the west wall is on the left of a robot heading north into the room
    assert looks['wide'] is None and looks['narrow'] is not None


def _heads_looked(prog):
    """Run ``prog`` on HALL's route, straight at 0.3 m/s; return the heads of the pings."""
    robot, walls = FakeRobot(), WallSet(HALL)
    ex = Executor(prog, HALL, robot)
    heads = []

    def read(_, head):
        b = ex.belief
        heads.append(round(math.degrees(head)))
        return walls.fan(b.x, b.y, b.yaw + head, PHI, 2.591)
    _drive_on(ex, robot, read, 60.0)
    return ex, heads


def test_on_the_goals_stretch_with_no_event_awaited_the_robot_looks_at_its_nearer_wall():
    # the plan's last look is done (a hallway's end wall seen): the head rests ahead, where
    # a wall across the way says nothing of the heading. Every 0.2 m the robot looks abeam
    # at the nearer side wall (the south wall, 1 m off); not while a loop awaits its event
    go = [Instruction('set_speed', {'speed': 0.3}), Instruction('set_drive', {'on': True})]
    ex, heads = _heads_looked(Program('g', go + [Instruction('wait', {'distance': 3.0}),
                                                 Instruction('goal', {})], ROUTE))
    assert heads.count(-90) >= 10, heads
    until = {'event': 'far_wall', 'distance': 1.0, 'window': [20.0, 30.0]}
    loop = Loop([Instruction('measure_distance', {'head': 0.0})], until, (0, 10), [],
                every=0.3)
    _, heads = _heads_looked(Program('g', go + [loop], ROUTE))
    assert heads and -90 not in heads and 90 not in heads, heads


def test_in_the_turn_into_the_door_the_robot_stops_again_and_looks_both_sides_of_the_gap():
    # the turn loses pulses and the wheel slips: half a metre before the door's line the
    # robot stops once more, homes, and looks at the door's wall left and right of the gap
    ex, _, _ = _drive_through_door(DOOR, lambda ex: (0.0, 0.0))
    assert ex.outcome is not None and ex.outcome.outcome == 'arrived', ex.outcome
    kinds = [e['kind'] for e in ex.events]
    assert kinds.count('door_approach') == 1 and \
        kinds.index('door_check') < kinds.index('door_approach'), kinds
    stop = ex.events[kinds.index('door_approach')]
    assert 0.3 < stop['before'] < 0.75, stop        # door_approach 0.55 m, plus the coast
    a, b = sorted(math.radians(h) for h in stop['looks'])
    assert len(stop['looks']) == 2 and b - a > math.radians(60), stop
    # the looks' cones meet the door's wall (y = 2) on both sides of the gap (x 9.5..10.5)
    walls, lim, xs = WallSet(DOOR), ex.lim, []
    x, y, yaw = stop['pose']
    for h in (a, b):
        _, hit = walls.fan_hit(x, y, yaw + h, lim.half_angle, 2.2, lim.rays)
        assert hit is not None and abs(hit[1] - 2.0) < 0.05, (h, hit)
        xs.append(hit[0])
    assert min(xs) < 9.5 and max(xs) > 10.5, xs


def _stop_and_look_at(truth, looks):
    """Stop at the hall's start, look at ``looks``; the sonar reads from ``truth``."""
    robot, walls = FakeRobot(), WallSet(HALL)
    ex = Executor(Program('g', [Instruction('wait', {'seconds': 120.0})], ROUTE), HALL, robot)
    ex.room_look_every = 0.0        # no looks abeam on the goal's stretch: the stop's only
    t, pinged = 0.0, 0
    ex.on_counters(t, 0.0, 0.0, 0.0)
    ex._stop_and_look(looks, ())
    while t < 100.0 and ex.stack[-1].look:
        ex.tick()
        t += 0.05
        ex.on_counters(t, 0.0, min(ex.steer_cmd, ex.lim.steer_limit), ex.head_target)
        if robot.pings > pinged:
            pinged = robot.pings
            r = walls.fan(truth[0], truth[1], truth[2] + ex.head_target, ex.lim.half_angle,
                          ex.lim.d_max, ex.lim.rays)
            ex.on_reading(Reading(t, r, ex.head_target, ex.lim.d_max))
    return ex


def test_a_look_at_a_stop_outside_the_gate_adds_looks_and_relocates_the_belief():
    # stopped, the robot heads 25 deg left of what it believes (lost steering pulses): the
    # look 45 deg right reads 2.0 m where the belief expects 1.2 m. More looks are taken
    # around, all of them matched together, and the belief turns to the truth
    ex = _stop_and_look_at((1.0, 1.0, math.radians(25.0)), [-math.pi / 2, -math.pi / 4])
    kinds = [e['kind'] for e in ex.events]
    assert 'relocated' in kinds, ex.events
    moved = ex.events[kinds.index('relocated')]
    assert moved['looks'] >= 4 and moved['misfit'][0] - moved['misfit'][1] >= 6.0, moved
    assert abs(math.degrees(ex.belief.yaw) - 25.0) < 3.0, math.degrees(ex.belief.yaw)
    assert abs(ex.head_target + math.pi / 4) < 1e-9     # the head back where the stop had it


def test_looks_at_a_stop_that_agree_with_the_map_relocate_nothing():
    ex = _stop_and_look_at((1.0, 1.0, 0.0), [-math.pi / 2, -math.pi / 4])
    kinds = [e['kind'] for e in ex.events]
    assert 'relocated' not in kinds and 'relocation_kept' not in kinds, kinds
    assert abs(ex.belief.yaw) < math.radians(1.0)


def test_a_look_at_a_stop_the_filter_takes_but_far_off_the_map_relocates_too():
    # 15 deg left of the belief: the look 45 deg right reads 1.56 m where the belief expects
    # 1.22 m. The stop's wide heading doubt lets the filter take it; it is still 0.3 m off
    # the map, so more looks are taken and matched, and the belief turns to the truth
    ex = _stop_and_look_at((1.0, 1.0, math.radians(15.0)), [-math.pi / 2, -math.pi / 4])
    kinds = [e['kind'] for e in ex.events]
    assert 'relocated' in kinds or 'relocation_kept' in kinds, ex.events
    moved = ex.events[[k in ('relocated', 'relocation_kept') for k in kinds].index(True)]
    assert moved['looks'] >= 4, moved
    assert abs(math.degrees(ex.belief.yaw) - 15.0) < 3.0, math.degrees(ex.belief.yaw)


def test_readings_in_a_row_off_the_map_on_the_move_stop_the_robot_to_relocate():
    # the robot really heads 25 deg left of its belief (the counters say straight on): its
    # looks 45 deg right run along the hall past D_max where the map has the south wall at
    # 1.2 m. Three in a row: the belief is lost. The robot stops, looks around where the map
    # has walls, matches the looks (the filter, widened, may have turned it by then), and
    # goes on with its belief at the truth
    go = [Instruction('set_speed', {'speed': 0.3}), Instruction('set_drive', {'on': True})]
    loop = Loop([Instruction('measure_distance', {'head': -math.pi / 4})], None, (0, 20), [],
                every=0.3)
    prog = Program('g', go + [loop, Instruction('fail', {'reason': 'stop here'})], ROUTE)
    robot, walls = FakeRobot(), WallSet(HALL)
    ex = Executor(prog, HALL, robot)
    ex.room_look_every = 0.0
    true_yaw = math.radians(25.0)
    enc, t, pinged, stopped_at = 0.0, 0.0, 0, None
    ex.on_counters(t, enc, 0.0, 0.0)
    while t < 200.0 and ex.tick() is None:
        t += 0.05
        if ex.drive_on:
            enc += 0.3 * 0.05
        elif stopped_at is None and any(e['kind'] == 'lost' for e in ex.events):
            stopped_at = enc
        ex.on_counters(t, enc, 0.0, ex.head_target)
        if robot.pings > pinged:
            pinged = robot.pings
            b = ex.belief
            r = walls.fan(b.x, b.y, true_yaw + ex.head_target, PHI, 2.591)
            ex.on_reading(Reading(t, r, ex.head_target, 2.591))
    kinds = [e['kind'] for e in ex.events]
    matched = [k for k in kinds if k in ('relocated', 'relocation_kept')]
    assert 'lost' in kinds and matched, kinds
    assert kinds.index('lost') < kinds.index(matched[0])
    assert stopped_at is not None and stopped_at < 1.5, stopped_at     # it stopped early
    assert abs(math.degrees(ex.belief.yaw) - 25.0) < 3.0, math.degrees(ex.belief.yaw)
    assert kinds.count('lost') == 1, kinds         # matched, the looks agree again


def test_stops_whose_looks_no_pose_explains_end_the_run_rather_than_drive_on_lost():
    # the robot is not in the hall it believes: the true walls are 1.5 m right and 2.0 m
    # left where the map has 1.0 m and 2.0 m (as a belief gone up a corridor while the
    # robot drove on down the hallway), so no place across the hall fits both. Its looks
    # at the lost stop fit no pose near the belief, even searched wide: it drives on and
    # stops again, and a second stop in a row whose looks no pose explains ends the run
    # plan_failed, the robot stopped, rather than drive on to claim an arrival. With
    # unexplained_stops 0 it drives on to the program's end
    truth = WallSet(parse_map({'name': 'wider', 'robot_start': [1.0, 1.0, 0.0],
                               'walls': [{'id': 'south', 'points': [[0, -0.5], [40, -0.5]]},
                                         {'id': 'north', 'points': [[0, 3], [40, 3]]}]}))

    def drive(stops):
        go = [Instruction('set_speed', {'speed': 0.3}), Instruction('set_drive', {'on': True})]
        loop = Loop([Instruction('measure_distance', {'head': -math.pi / 4})], None, (0, 40),
                    [], every=0.3)
        prog = Program('g', go + [loop, Instruction('fail', {'reason': 'travelled'})], ROUTE)
        robot = FakeRobot()
        ex = Executor(prog, HALL, robot)
        ex.room_look_every = 0.0
        ex.unexplained_stops = stops
        enc = _drive_on(ex, robot, lambda d, head: truth.fan(1.0 + d, 1.0, head, PHI, 2.591),
                        400.0)
        return ex, enc
    ex, enc = drive(2)
    matched = [e for e in ex.events if e['kind'] in ('relocated', 'relocation_kept')]
    assert len(matched) == 2 and all(e['unexplained'] and e['looks'] >= 5 for e in matched), \
        ex.events
    lost = [e['why'] for e in ex.events if e['kind'] == 'lost']
    assert lost == ['lost', 'unexplained'], lost
    assert ex.outcome.outcome == 'plan_failed' and 'fit no pose' in ex.outcome.reason, \
        ex.outcome
    assert not ex.drive_on and enc < 3.0, enc
    json.dumps(ex.events)             # the node publishes each one on /bumpers/events
    ex, enc = drive(0)
    assert ex.outcome.reason == 'travelled', ex.outcome


def test_a_heading_whose_doubt_grew_too_wide_stops_the_robot_to_look_and_match():
    # no reading on the way (as where they all fall at wall ends or door gaps): the
    # belief's heading doubt grows with the distance driven while the robot really heads
    # 20 deg left of it. Past doubt_stop_heading_deg, with no reading taken for
    # doubt_stop_unread (here none at all), the robot stops, looks where the map
    # has walls and matches the looks (the filter, its heading doubtful, takes the looks
    # too): the belief drives on turned to the truth. With the setting 0 it drives the
    # whole way on the doubtful heading
    true_yaw = math.radians(20.0)

    def drive(doubt):
        go = [Instruction('set_speed', {'speed': 0.3}), Instruction('set_drive', {'on': True})]
        prog = Program('g', go + [Instruction('wait', {'distance': 5.0}),
                                  Instruction('fail', {'reason': 'travelled'})],
                       dict(ROUTE, start_pose=(1.0, 0.6, 0.0)))
        robot, walls = FakeRobot(), WallSet(HALL)
        ex = Executor(prog, HALL, robot)
        ex.room_look_every = ex.idle_ping_every = 0.0
        ex.doubt_stop_heading_deg = doubt
        x, y, t, pinged, doubt_at, after = 1.0, 0.6, 0.0, 0, None, None
        ex.on_counters(t, 0.0, 0.0, 0.0)
        while t < 300.0 and ex.tick() is None:
            t += 0.05
            if ex.drive_on:             # the wheel is straight: the truth runs on its heading
                x, y = x + 0.015 * math.cos(true_yaw), y + 0.015 * math.sin(true_yaw)
            if doubt_at is None and any(e['kind'] == 'lost' for e in ex.events):
                doubt_at = math.hypot(x - 1.0, y - 0.6)
            if after is None and ex.drive_on and ex.events and \
                    ex.events[-1]['kind'].startswith('relocat'):
                # driving on after the looks: the belief as the stop left it
                after = (math.degrees(ex.belief.yaw), ex.belief.y - y)
            ex.on_counters(t, math.hypot(x - 1.0, y - 0.6), 0.0, ex.head_target)
            if robot.pings > pinged:
                pinged = robot.pings
                r = walls.fan(x, y, true_yaw + ex.head_target, PHI, 2.591)
                ex.on_reading(Reading(t, r, ex.head_target, 2.591))
        assert ex.outcome.reason == 'travelled', ex.outcome
        return ex, doubt_at, after or (math.degrees(ex.belief.yaw), ex.belief.y - y)
    ex, doubt_at, (yaw, off) = drive(15.0)
    lost = [e for e in ex.events if e['kind'] == 'lost']
    assert lost and lost[0]['why'] == 'doubtful' and lost[0]['heading_sd'] >= 15.0, ex.events
    json.dumps(ex.events)             # the node publishes each one on /bumpers/events
    assert doubt_at is not None and doubt_at < 4.0, doubt_at
    kinds = [e['kind'] for e in ex.events]
    assert kinds[:2] in (['lost', 'relocated'], ['lost', 'relocation_kept']), kinds
    assert abs(yaw - 20.0) < 5.0 and abs(off) < 0.2, (yaw, off, ex.events)
    ex, doubt_at, (yaw, off) = drive(0.0)
    assert doubt_at is None and abs(yaw) < 2.0 and abs(off) > 0.8, (ex.events, yaw, off)


def test_looks_that_agree_at_the_door_approach_do_not_relocate():
    ex, _, _ = _drive_through_door(DOOR, lambda ex: (0.0, 0.0))
    kinds = [e['kind'] for e in ex.events]
    assert 'door_approach' in kinds and 'relocated' not in kinds and \
        'relocation_kept' not in kinds, kinds


# a corridor along x whose north wall has two gaps: x 5..6.5 and x 8.5..10.5
TWO_GAPS = parse_map({'name': 'two_gaps', 'robot_start': [1.0, 1.0, 0.0],
                      'walls': [{'id': 'south', 'points': [[0, 0], [40, 0]]},
                                {'id': 'north_a', 'points': [[0, 3], [5, 3]]},
                                {'id': 'north_b', 'points': [[6.5, 3], [8.5, 3]]},
                                {'id': 'north_c', 'points': [[10.5, 3], [40, 3]]}]})


def test_an_opening_counted_on_the_way_places_the_belief_along_it():
    # the encoder reads 0.4 m short. The loop awaits the second opening on the left; the
    # first, where the map is sure of it, already moves the belief on by what its bracket
    # of looks allows, so the awaited one finds little left to correct
    until = {'event': 'opening', 'side': 'left', 'n': 2, 'window': [4.0, 10.0],
             'wall_distance': 2.0, 'depth': 0.5}
    truth, last = WallSet(TWO_GAPS), {}
    for passing in (True, False):
        robot, said = FakeRobot(), []
        prog = _program(until)
        prog.body.append(Instruction('fail', {'reason': 'stop here'}))
        ex = Executor(prog, TWO_GAPS, robot, log=said.append)
        ex.passing_openings = passing

        def read(x):
            # the truth: 0.4 m on from the belief, less what the belief was moved on by
            x += 0.4 - sum(e['moved'] for e in ex.events if e['kind'] == 'opening_passed')
            return truth.fan(x, 1.0, math.pi / 2, PHI, 2.591)
        out = _run(ex, robot, read)
        assert out.reason == 'stop here', out
        passed = [e for e in ex.events if e['kind'] == 'opening_passed']
        moved = [m for m in said if 'belief moved' in m and 'opening left seen' in m]
        assert len(moved) == 1, said
        last[passing] = float(moved[0].split('(')[1].split(',')[0])
        if passing:
            assert len(passed) == 1 and 0.25 < passed[0]['moved'] <= 0.45, passed
        else:
            assert not passed
    # the awaited opening's own correction: about 0.4 m without, a bracket's worth with
    assert 0.3 < last[False] < 0.55 and abs(last[True]) < 0.15, last


def test_a_reading_that_moves_the_belief_back_short_of_the_goal_does_not_end_the_route():
    # 0.4 m short, a wall reading moves the belief 5 cm back: the goal is still ahead (or
    # well aside), so the robot drives on; it ends once the goal is abeam or behind, or when
    # the distance grows by more than a reading moves the belief (circling it)
    goal = dict(ROUTE, goal=(11.0, 1.0))

    def ends(path):
        ex = Executor(Program('g', [], goal), HALL, FakeRobot())
        out = []
        for x, y in path:
            ex.belief = Belief.at(BeliefSettings(), x, y, 0.0)
            out.append(ex._at_goal(0.15))
        return out

    assert ends([(10.6, 1.0), (10.55, 1.0), (10.65, 1.0), (10.8, 1.0)]) == [False] * 3 + [True]
    assert ends([(10.6, 1.0), (10.55, 1.0), (11.2, 1.0)]) == [False, False, True]
    # passing 0.4 m aside: the goal abeam is the closest approach
    assert ends([(10.8, 1.4), (10.9, 1.4), (11.0, 1.4)]) == [False, False, True]
    # the goal 70 deg aside, a reading moves the belief 5 cm back: not passed (the distance
    # grows driving only once the goal is behind); 0.15 m further off, it is
    assert ends([(10.9, 1.4), (10.85, 1.4)]) == [False, False]
    assert ends([(10.7, 1.1), (10.75, 1.4)]) == [False, True]


def test_homing_pulses_on_at_the_stop_until_the_limit_switch_closes():
    # the wheel lies 3 steps right of its counter: pulsing left, the counter reaches the
    # left stop first. The wheel is in step only if the homing goes on pulsing there until
    # the limit switch closes, not if it turns back the moment the counter reads the stop
    from dataclasses import replace
    from bumpers_ros.interpret import RobotLimits
    from bumpers_ros.interpret.robot import run_simulation, SimulationRobot
    from bumpers_ros.paths import config_path
    from bumpers_ros.sim.model import robot_model
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.world.robot import load_robot
    model = replace(robot_model(load_robot(config_path('robot.yaml'))),
                    lost_step_probability=0.0)
    off = {}
    for dwell in (0.4, 0.0):
        with Simulation(HALL, model, seed=0) as sim:
            sim.steering.true += 3
            prog = Program('g', [Instruction('home_steering')], ROUTE)
            ex = Executor(prog, HALL, SimulationRobot(sim), RobotLimits.from_model(model))
            ex.home_dwell = dwell
            run_simulation(sim, ex, timeout=30.0)
            off[dwell] = (sim.steering.true - sim.steering.counter, sim.steering.homings)
    assert off[0.4] == (0, 1) and off[0.0][0] >= 2 and off[0.0][1] == 0, off


def test_a_travel_cut_short_by_a_long_stop_to_look_drives_on_after_it():
    # a check stopped the robot in the middle of a 2 m travel and looked about for over
    # 30 s: the travel goes on from where it was, its stall clock started again (it once
    # ended at once in 'the drive is on but the encoder does not count')
    robot = FakeRobot()
    prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}),
                         Instruction('wait', {'distance': 2.0}),
                         Instruction('fail', {'reason': 'travelled'})], ROUTE)
    ex = Executor(prog, HALL, robot)
    walls, enc, t, head, stopped = WallSet(HALL), 0.0, 0.0, 0.0, None
    ex.on_counters(t, enc, 0.0, 0.0)
    while t < 120.0 and ex.tick() is None:
        if stopped is None and enc > 1.0:
            # the encoder stops counting where the check stops the robot; three swings of
            # 180 deg at the head's 18 deg/s
            stopped = t
            ex._stop_and_look([math.pi, 0.0, math.pi], ('travel',), doubt=False)
        t += 0.05
        if ex.drive_on and not (stopped is not None and t - stopped < 0.1):
            enc += 0.3 * 0.05
        head += float(np.clip(ex.head_target - head, -0.05 * ex.lim.head_rate,
                              0.05 * ex.lim.head_rate))
        ex.on_counters(t, enc, 0.0, head)
        if robot.pings:
            robot.pings = 0
            b = ex.belief
            ex.on_reading(Reading(t, walls.fan(b.x, b.y, b.yaw + head, PHI, 2.591),
                                  head, 2.591))
    out = ex.tick()
    assert out is not None and out.reason == 'travelled', out
    assert out.time - stopped > 30.0 and 2.0 <= enc < 2.2, (out, stopped, enc)


def test_a_travel_is_no_stall_for_the_time_the_executor_did_not_see_the_counters():
    # over DDS at RTF 20 (--ros-goals, goal 15): a stop's wide match kept the executor busy
    # while the simulator ran on, and the first counters after it came some 20 s of sim time
    # later, the drive just on and the encoder not counting yet: that ended the travel at
    # once in 'the drive is on but the encoder does not count'. Time the travel was not
    # stepped through is not a stall; a wheel that does not count while stepped still is
    prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                         Instruction('set_drive', {'on': True}),
                         Instruction('wait', {'distance': 2.0}),
                         Instruction('fail', {'reason': 'travelled'})], ROUTE)
    for stalls in (False, True):
        ex = Executor(prog, HALL, FakeRobot())
        t, enc = 0.0, 0.0
        ex.on_counters(t, enc, 0.0, 0.0)
        out = ex.tick()
        for k in range(20):                     # 1 s driven: 0.3 m
            t, enc = t + 0.05, enc + 0.015
            ex.on_counters(t, enc, 0.0, 0.0)
            out = ex.tick()
        assert out is None and ex.block['kind'] == 'travel', out
        t += 40.0                               # the gap, the wheel not counting
        ex.on_counters(t, enc, 0.0, 0.0)
        out = ex.tick()
        assert out is None, out
        while out is None and t < 120.0:
            t += 0.05
            enc += 0.0 if stalls else 0.015
            ex.on_counters(t, enc, 0.0, 0.0)
            out = ex.tick()
        if stalls:
            assert out.outcome == 'plan_failed' and 'does not count' in out.reason, out
            assert 20.0 < out.time - 41.0 <= 31.0, out.time
        else:
            assert out.reason == 'travelled' and 2.0 <= enc < 2.1, (out, enc)


def test_the_executor_settings_a_user_tunes_are_checked_by_name():
    from bumpers_ros.interpret.executor import check_tunables
    ex = Executor(_door_program(), DOOR, FakeRobot())
    assert all(getattr(ex, name) == default for name, (default, _) in TUNABLES.items())
    tuned = check_tunables({'door_lead': 1, 'door_check': False, 'unexplained_stops': 3.0})
    assert tuned == {'door_lead': 1.0, 'door_check': False, 'unexplained_stops': 3}
    assert isinstance(tuned['unexplained_stops'], int)
    for values, words in (({'home_dwell': -0.1}, 'home_dwell: -0.1 must be a number >= 0'),
                          ({'door_lead': float('nan')}, 'door_lead: nan must be'),
                          ({'door_lead': 'far'}, "door_lead: 'far' must be a number"),
                          ({'door_creep': True}, 'door_creep: True must be a number'),
                          ({'door_check': 1}, 'door_check: 1 must be true or false'),
                          ({'unexplained_stops': 1.5}, 'unexplained_stops: 1.5 must be a whole'),
                          ({'door_leed': 0.6}, 'door_leed: not a setting')):
        with pytest.raises(ValueError, match=words.replace('(', r'\(')):
            check_tunables(values)


def test_a_replayed_lag_delays_the_commands_and_the_counters_by_its_ticks():
    # ControlTiming(lag=n): a command takes effect n ticks after the tick it was given in,
    # and the counters reach the executor n ticks after they were read
    from bumpers_ros.interpret import RobotLimits
    from bumpers_ros.interpret.robot import ControlTiming, run_simulation, SimulationRobot
    from bumpers_ros.paths import config_path
    from bumpers_ros.sim.model import robot_model
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.world.robot import load_robot
    model = robot_model(load_robot(config_path('robot.yaml')))
    seen = {}
    for lag in (0, 3):
        with Simulation(HALL, model, seed=0) as sim:
            prog = Program('g', [Instruction('set_speed', {'speed': 0.3}),
                                 Instruction('set_drive', {'on': True}),
                                 Instruction('wait', {'seconds': 2.0})], ROUTE)
            ex = Executor(prog, HALL, SimulationRobot(sim, queued=True),
                          RobotLimits.from_model(model))
            got = []
            on_counters = ex.on_counters

            def counters(stamp, encoder, steering, head, sim=sim, got=got,
                         on_counters=on_counters):
                got.append((sim.time - stamp, stamp, encoder))
                on_counters(stamp, encoder, steering, head)
            ex.on_counters = counters
            run_simulation(sim, ex, timeout=10.0, timing=ControlTiming(0.04, 25.0, lag))
            late = max(age for age, _, _ in got[1:])
            moved = next(stamp for _, stamp, enc in got if enc > 0.0)
            seen[lag] = (late, moved)
    assert seen[0][0] < 0.05 and abs(seen[3][0] - 0.12) < 0.05, seen     # 3 ticks of 0.04 s
    assert 0.1 < seen[3][1] - seen[0][1] < 0.15, seen       # the drive went on 3 ticks later


def test_a_look_pings_when_the_head_is_due_not_when_late_counters_say_so():
    # the head turns 90 deg at 18 deg/s: due 5 s after the command; counters that lag
    # (a loaded machine) still show it short of the target at 8 s
    prog = Program('g', [Instruction('measure_distance', {'head': -math.pi / 2})], ROUTE)
    robot = FakeRobot()
    ex = Executor(prog, HALL, robot)
    t, pinged_at = 0.0, None
    ex.on_counters(t, 0.0, 0.0, 0.0)
    while t < 20.0 and ex.tick() is None:
        t += 0.05
        head = -min(math.radians(18.0) * max(t - 3.0, 0.0), math.pi / 2)    # 3 s late
        ex.on_counters(t, 0.0, 0.0, head)
        if robot.pings and pinged_at is None:
            pinged_at = t
            ex.on_reading(Reading(t, 1.0, head, 2.591))
    assert pinged_at is not None and 4.9 <= pinged_at <= 5.2, pinged_at      # was 8 s


def test_a_far_wall_look_whose_cone_the_map_has_on_another_wall_moves_no_belief():
    # rooms_hall_l_turn's leg end: the look that saw the end wall was 11.5 deg aside, where
    # the believed cone met the leg's side wall first; its return moved the belief 0.24 m
    # back along the beam, and the robot stopped 0.6 m past the goal. Only a look whose
    # believed cone meets the landmark wall first places the belief by it
    end, prog = _sure_far_wall()
    for y, head, moves in ((4.2, math.radians(20.0), False), (2.5, 0.0, True)):
        ex = Executor(prog, end, FakeRobot())
        ex.belief.x, ex.belief.y = 17.2, y
        ex._anchor_wall(1.6 if moves else 1.8, head)
        assert (abs(ex.belief.x - 17.4) < 0.01) if moves else ex.belief.x == 17.2, \
            (y, ex.belief.x)
