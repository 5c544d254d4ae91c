"""Closed loop on the pure-Python simulator: the interpreter drives the robot to its goal.

Real routes (the route planner's Python API), the test fixture's itinerary, the compiler and
the executor; the simulator's truth is only read here, to check where the robot ended.
"""

from dataclasses import replace

from interpret_fixtures import (assert_arrived, assert_turned_where_the_corridor_is, itinerary,
                                plan_route, run_itinerary)
import pytest


pytestmark = pytest.mark.slow


def drive(map_file, goal, seed, amounts=None, world=None):
    """Plan, compile, run; return (run, the executor, the simulation's true world)."""
    m, route = plan_route(map_file, goal)
    return run_itinerary(m, route, itinerary(route, m), seed, amounts, world)


@pytest.mark.parametrize('seed, amount', [(2, -1.5), (2, 1.5), (5, None)])
def test_second_left_turns_into_the_second_corridor_and_stops_at_the_lab(seed, amount):
    run, ex, world = drive('maps/second_left.yaml', 'lab', seed,
                           {'second_corridor': amount} if amount is not None else None)
    assert_arrived(run, world, 'lab')
    # it turned where the corridor really is: the opening was seen and the route moved
    assert_turned_where_the_corridor_is(ex, 'second_corridor', amount)


def test_hall_132_stops_before_the_far_wall_at_the_stopping_distance():
    run, ex, world = drive('maps/hall_132.yaml', 'end', 3)
    far = [w for w in world.walls if w.id == 'far_wall'][0].points[0][0]
    x = run.final_truth[0]
    assert run.outcome.outcome == 'arrived' and run.collisions == 0, run.outcome
    assert 0.6 <= far - x <= 1.4, (far, x)         # the stop-near-wall distance is 1.0 m
    assert any(e['kind'] == 'wall_near' for e in ex.events)


def test_a_corridor_beyond_the_maps_bounds_ends_in_plan_failed_stopped_without_collision():
    from bumpers_ros.world.map import load_map
    nominal = load_map('maps/second_left.yaml')
    # the true world: the second corridor 4 m further than the map's upper bound allows
    g = nominal.group('second_corridor')
    moved = nominal.with_amounts({'second_corridor': g.range[1]})
    world = replace(moved, walls=tuple(
        replace(w, points=tuple((p[0] + 2.5 if 21.0 < p[0] < 28.5 and p[1] >= 3.0 else p[0],
                                 p[1]) for p in w.points)) for w in moved.walls),
        uncertain=(), amounts={})
    run, ex, _ = drive('maps/second_left.yaml', 'lab', 3, world=world)
    assert run.outcome.outcome == 'plan_failed', run.outcome
    assert 'without opening 2 on the left' in run.outcome.reason
    assert run.collisions == 0
    assert ex.robot.sim.drive.speed == 0.0 and not ex.drive_on
