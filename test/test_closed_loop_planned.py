"""The real chain closed-loop on the pure-Python simulator: plans, not a fixture, drive the robot.

Route planner -> plan instantiator -> task scheduler (``solve``) -> compiler -> executor, all
through their Python APIs, as the nodes chain them (docs/pipeline.md); the simulator's truth
is only read here, to check where the robot ended. The itineraries are the scheduler's for
the instantiated problems (docs/instantiator.md, docs/interpreter.md).
"""

from dataclasses import replace
import math

from interpret_fixtures import (assert_arrived, assert_turned_where_the_corridor_is, planned,
                                run_itinerary)
import pytest

from bumpers_ros.world.map import load_map

pytestmark = pytest.mark.slow


def drive(map_file, goal, seed, amounts=None, world=None):
    """Run the scheduler's itinerary; return (run, the executor, the simulation's world)."""
    m, route, doc = planned(map_file, goal)
    return run_itinerary(m, route, doc, seed, amounts, world, timeout=1200)


@pytest.mark.parametrize('seed, amount', [(3, -1.5), (3, 1.5), (0, None)])
def test_second_left_reaches_the_lab_with_the_schedulers_itinerary(seed, amount):
    run, ex, world = drive('maps/second_left.yaml', 'lab', seed,
                           {'second_corridor': amount} if amount is not None else None)
    assert_arrived(run, world, 'lab')
    # the looks to the left counted both openings and the second moved the route
    assert_turned_where_the_corridor_is(ex, 'second_corridor', amount)


def test_at_the_simulator_nodes_timing_the_robot_still_reaches_the_room():
    # over DDS at RTF 10 the commands take effect once a 0.04 s tick and the counters come
    # every other tick (20 Hz, at most once a tick): the same world is another run, which
    # must arrive too. This one touched wall_h0034 on the way while the filter left out
    # every look that read nothing where the map has a wall in reach
    from bumpers_ros.interpret.robot import ControlTiming
    m, route, doc = planned('maps/office.yaml', 'room_404', 'lobby')
    run, ex, world = run_itinerary(m, route, doc, 24, timeout=1200, start='lobby',
                                   timing=ControlTiming(0.04, 20.0))
    assert_arrived(run, world, 'room_404')
    stamps = [t for t, _ in ex.belief.history[-50:]]
    gaps = {round(b - a, 2) for a, b in zip(stamps, stamps[1:]) if b > a}
    assert gaps == {0.08}, gaps


@pytest.mark.parametrize('seed', [64, 78])
def test_a_corridor_the_map_is_sure_of_places_the_belief_by_its_bracket_not_its_middle(seed):
    # at the node's timing the looks bracketing the west corridor's first opening were
    # 0.55 m apart: its middle moved the belief 0.36 m back where it was right, the robot
    # turned 0.4 m late into the corridor east and touched wall_h0015. The belief's own
    # doubt (0.1 m) cut to the bracket moves it 0.1 m; a bracket from the turn into the
    # door moves nothing
    from bumpers_ros.interpret.robot import ControlTiming
    m, route, doc = planned('maps/office.yaml', 'room_202', 'lobby')
    run, ex, world = run_itinerary(m, route, doc, seed, timeout=1200, start='lobby',
                                   timing=ControlTiming(0.04, 20.0))
    assert_arrived(run, world, 'room_202')


def test_a_heading_grown_doubtful_between_doors_stops_the_robot_to_look():
    # the turn into the corridor east lost three steering pulses; the corridor's doors on
    # both sides left every reading out at their jambs for 2.5 m while the heading went
    # 22 deg off, and the robot touched wall_h0015. The doubt stop looks and matches there
    m, route, doc = planned('maps/office.yaml', 'room_202', 'lobby')
    run, ex, world = run_itinerary(m, route, doc, 23, timeout=1200, start='lobby')
    assert_arrived(run, world, 'room_202')
    assert any(e['kind'] == 'lost' and e['why'] == 'doubtful' for e in ex.events), ex.events


@pytest.mark.parametrize('creep', [True, False])
def test_a_goal_the_far_wall_only_just_reaches_is_crept_to_until_the_wall_reads(
        monkeypatch, creep):
    # the lab lies 2.5 m before its corridor's end, inside D_max by 9 cm. The encoder read
    # 5 % long (2.6 sd): at the goal by the counters the robot was 0.5 m short and the wall
    # did not read. Crept on at SLOW, looking ahead, it stops where the wall reads 2.5 m. An
    # echo of the placed corridor's east wall at a slant, 2.43 m ahead, waits for its
    # confirming look: taken for the end wall, it ended the far wall's loop before the goal
    from bumpers_ros.interpret.executor import TUNABLES
    if not creep:
        monkeypatch.setitem(TUNABLES, 'goal_creep', (0.0, TUNABLES['goal_creep'][1]))
    run, ex, world = drive('maps/second_left.yaml', 'lab', 34)
    g = world.places['lab']
    err = math.hypot(run.final_truth[0] - g.x, run.final_truth[1] - g.y)
    crept = [e for e in ex.events if e['kind'] == 'goal_creep']
    if creep:
        assert_arrived(run, world, 'lab', within=0.25)
        assert crept and crept[0]['wall'] is not None and crept[0]['crept'] > 0.3, crept
    else:
        assert err > 0.45 and not crept, (err, crept)


@pytest.mark.parametrize('taken', [True, False])
def test_a_far_wall_look_at_the_goals_distance_stops_the_robot_at_the_goal(monkeypatch, taken):
    # at the node's timing the belief ran 0.41 m behind on the way to the lab; the look ahead
    # read the end wall 2.35 m off, nearer than the lab's 2.50 m, but a side wall met 10 deg
    # off could give it too, and waiting for its confirming look the robot drove on past the
    # lab and stopped 0.50 m from it. The side wall the less likely, the look stops it there
    from bumpers_ros.interpret.executor import Executor
    from bumpers_ros.interpret.robot import ControlTiming
    if not taken:
        monkeypatch.setattr(Executor, '_far_wall_at_goal', lambda self, *args: False)
    m, route, doc = planned('maps/second_left.yaml', 'lab')
    run, ex, world = run_itinerary(m, route, doc, 6, timeout=1200,
                                   timing=ControlTiming(0.04, 20.0))
    g = world.places['lab']
    err = math.hypot(run.final_truth[0] - g.x, run.final_truth[1] - g.y)
    stopped = [e for e in ex.events if e['kind'] == 'far_wall_at_goal']
    if taken:
        assert_arrived(run, world, 'lab', within=0.3)
        assert stopped and stopped[0]['moved'] > 0.3, stopped
    else:
        assert err > 0.45 and not stopped, (err, stopped)


@pytest.mark.parametrize('jump', [True, False])
def test_a_reading_that_turns_the_belief_far_after_a_turn_stops_the_robot_to_look(
        monkeypatch, jump):
    # the lobby's turn onto the west corridor lost a pulse and gained a knock: the robot
    # came out of it 32 deg off toward the corridor's east wall. The first wall check,
    # stopped, turned the belief 21 deg (still 12 off); at FAST the robot touched
    # wall_v0001 3 s later. A reading that turns the belief that far stops it to look
    from bumpers_ros.interpret.executor import TUNABLES
    if not jump:
        monkeypatch.setitem(TUNABLES, 'jump_stop_deg', (0.0, TUNABLES['jump_stop_deg'][1]))
    m, route, doc = planned('maps/office.yaml', 'room_202', 'lobby')
    run, ex, world = run_itinerary(m, route, doc, 98, timeout=1200, start='lobby')
    stops = [e for e in ex.events if e['kind'] == 'lost' and e['why'] == 'jump']
    if jump:
        assert_arrived(run, world, 'room_202')
        assert stops, ex.events
    else:
        assert run.outcome.outcome == 'collided' and not stops, run.outcome


def test_looks_that_fit_no_pose_near_the_belief_are_matched_over_a_wider_search():
    # through the door of room_202 the heading went 37 deg off and the place 0.6 m: the
    # stop's five looks fit no pose within the match's reach (0.3 m, 45 deg from a 30 deg
    # prior), and the robot ended 1.0 m from the goal. Searched wide, every heading's
    # places, they fit the true pose
    m, route, doc = planned('maps/office.yaml', 'room_202', 'lobby')
    run, ex, world = run_itinerary(m, route, doc, 28, timeout=1200, start='lobby')
    assert_arrived(run, world, 'room_202', within=0.3)
    moved = [e for e in ex.events if e['kind'] == 'relocated' and abs(e['turned']) > 30.0]
    assert moved and moved[0]['looks'] >= 5, [e for e in ex.events if 'relocat' in e['kind']]


def test_a_match_taken_with_a_look_still_unexplained_is_searched_wide_too():
    # the robot lost in the lobby of room_202's run: a match near the belief fitted the
    # five looks 6 better (39.8 -> 13.0, turned 15 deg) and was taken, a look still
    # unexplained. Searched wide as well, they fit a pose turned 26 deg (misfit 0.5)
    m, route, doc = planned('maps/office.yaml', 'room_202', 'lobby')
    run, ex, world = run_itinerary(m, route, doc, 39, timeout=1200, start='lobby')
    assert_arrived(run, world, 'room_202', within=0.3)
    moved = [e for e in ex.events if e['kind'] == 'relocated' and e['misfit'][0] > 30.0]
    assert moved and moved[0]['misfit'][1] < 9.0 and abs(moved[0]['turned']) > 20.0, moved
    assert not any(e.get('unexplained') for e in ex.events), ex.events


@pytest.mark.parametrize('stops', [2, 0])
def test_stops_whose_looks_fit_no_pose_end_the_run_before_a_wall(monkeypatch, stops):
    # one tick late each way: the turn into the second corridor over-steered 41 deg; a
    # jump stop's five looks fitted no pose near the belief, even searched wide (36.0 ->
    # 28.8), and the robot drove on into the hallway's north wall. A second stop whose
    # looks no pose explains ends the run plan_failed, untouched (unexplained_stops 2);
    # with the setting 0 it drives on and collides
    from bumpers_ros.interpret.executor import TUNABLES
    from bumpers_ros.interpret.robot import ControlTiming
    monkeypatch.setitem(TUNABLES, 'unexplained_stops', (stops, ''))
    m, route, doc = planned('maps/second_left.yaml', 'lab')
    run, ex, world = run_itinerary(m, route, doc, 9, timeout=1200,
                                   timing=ControlTiming(0.04, 20.0, 1))
    why = [e['why'] for e in ex.events if e['kind'] == 'lost']
    assert 'unexplained' in why, why
    if stops:
        assert run.outcome.outcome == 'plan_failed' and run.collisions == 0, run.outcome
        assert 'fit no pose' in run.outcome.reason, run.outcome
    else:
        assert run.outcome.outcome == 'collided', run.outcome


def test_hall_132_stops_before_the_far_wall_with_the_schedulers_itinerary():
    run, ex, world = drive('maps/hall_132.yaml', 'end', 4)
    far = [w for w in world.walls if w.id == 'far_wall'][0].points[0][0]
    x = run.final_truth[0]
    assert run.outcome.outcome == 'arrived' and run.collisions == 0, run.outcome
    # the goal lies 1 m before the far wall, which moves with it (maps/hall_132.yaml); the
    # looks ahead saw the wall, and the robot stopped within the stop band of the goal
    assert any(e['kind'] == 'far_wall' for e in ex.events)
    assert 1.0 - 0.5 <= far - x <= 1.0 + 0.5, (far, x)


def test_a_corridor_beyond_the_maps_bounds_ends_in_plan_failed_stopped_without_collision():
    nominal = load_map('maps/second_left.yaml')
    # the true world: the second corridor 2.5 m further than the map's upper bound allows
    g = nominal.group('second_corridor')
    moved = nominal.with_amounts({'second_corridor': g.range[1]})
    world = replace(moved, walls=tuple(
        replace(w, points=tuple((p[0] + 2.5 if 21.0 < p[0] < 28.5 and p[1] >= 3.0 else p[0],
                                 p[1]) for p in w.points)) for w in moved.walls),
        uncertain=(), amounts={})
    run, ex, _ = drive('maps/second_left.yaml', 'lab', 3, world=world)
    assert run.outcome.outcome == 'plan_failed', run.outcome
    # the plan's contingency: the looks to the left passed the window without the corridor
    assert run.outcome.reason == 'corridor not seen within its bounds'
    assert any(e['kind'] == 'contingency' for e in ex.events)
    assert run.collisions == 0
    assert ex.robot.sim.drive.speed == 0.0 and not ex.drive_on


@pytest.mark.parametrize('map_name, goal, seed', [('rooms_hall_l_turn', 'leg_end', 0),
                                                  ('three_branches_right', 'third', 3)])
def test_the_hallway_maps_are_driven_to_their_goals(map_name, goal, seed):
    # an L-turn ended by a corner and a far wall; a right turn into the third of three
    # corridors, the third at an uncertain place (docs/maps.md)
    run, ex, world = drive(f'maps/{map_name}.yaml', goal, seed)
    assert_arrived(run, world, goal)
    if map_name == 'three_branches_right':
        # the third opening on the right ended the hallway loop and placed the corridor
        assert_turned_where_the_corridor_is(ex, 'third_branch', world.amounts['third_branch'],
                                            tol=0.7)


@pytest.mark.parametrize('goal, seed', [('room_101', 0), ('room_202', 1), ('room_404', 0)])
def test_office_lobby_to_a_room_arrives_through_its_door(goal, seed):
    # the lobby's 3F crossing onto the west corridor, the corridor turns, the door (a 1 m
    # gap) on the room's side; the map has no uncertain part, so the true world is the map
    m, route, doc = planned('maps/office.yaml', goal, 'lobby')
    run, ex, world = run_itinerary(m, route, doc, seed, timeout=1200, start='lobby')
    assert_arrived(run, world, goal)
    # the last wall stretch turned into the door where the map has it: the robot was in
    # its gap (or saw it) before the window of the door look ended
    assert any(e['kind'] == 'opening' for e in ex.events), ex.events
    assert not any(e['kind'] == 'contingency' for e in ex.events), ex.events
    # before the turn into the door the robot stopped, homed, looked at the door's wall and
    # placed itself along the way by the near jamb (at most a few tenths of a metre)
    kinds = [e['kind'] for e in ex.events]
    assert kinds.count('door_check') == 1 and len(ex.events[kinds.index('door_check')]
                                                  ['looks']) == 2, ex.events
    assert 'door_jamb' in kinds and abs(ex.events[kinds.index('door_jamb')]['moved']) < 0.5
    # and once more in the turn, half a metre before the gap, with a look either side of it
    assert kinds.count('door_approach') == 1 and \
        len(ex.events[kinds.index('door_approach')]['looks']) == 2, ex.events
