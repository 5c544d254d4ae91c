"""Relocation at a stop: the looks taken at rest matched together (relocate.py)."""

import math

import numpy as np
import pytest

from bumpers_ros.interpret.geometry import WallSet
from bumpers_ros.interpret.relocate import best_pose, extra_looks, Look, misfit, \
    RelocateSettings
from bumpers_ros.world.map import parse_map

# a corridor along x (y 0..2) with a door gap x 9.5..10.5 in its north wall, a room behind
DOOR = parse_map({'name': 'door', 'robot_start': [1.0, 1.0, 0.0],
                  'walls': [{'id': 'south', 'points': [[0, 0], [20, 0]]},
                            {'id': 'north_a', 'points': [[0, 2], [9.5, 2]]},
                            {'id': 'north_b', 'points': [[10.5, 2], [20, 2]]},
                            {'id': 'room', 'points': [[6, 2], [6, 6], [14, 6], [14, 2]]}]})
S = RelocateSettings()


def _looks(walls, pose, heads, rng):
    x, y, yaw = pose
    out = []
    for h in heads:
        r = walls.fan(x, y, yaw + h, S.half_angle, S.d_max, S.rays)
        if math.isfinite(r) and r < S.d_max - 0.05:
            r += 0.01 * rng.standard_normal()
        else:
            r = math.inf
        out.append(Look(h, r))
    return out


def test_the_pose_that_fits_the_looks_together_is_found_twenty_degrees_off_the_belief():
    # stopped in the turn into the door, the belief's heading is 20 deg short of the truth
    # (lost pulses in the turn) and 0.1 m off across the way: four looks spread around the
    # robot, matched together, put the belief back within 3 deg and 5 cm
    walls, rng = WallSet(DOOR), np.random.default_rng(3)
    truth = (9.7, 1.3, math.radians(50.0))
    belief = (9.7, 1.2, math.radians(30.0))
    heads = extra_looks(walls, belief, [], S, count=4)
    assert len(heads) >= 3, heads
    looks = _looks(walls, truth, heads, rng)
    pose, score, here = best_pose(walls, belief, looks, S)
    assert here - score >= S.better, (here, score)
    assert math.degrees(abs(pose[2] - truth[2])) < 3.0, pose
    assert math.hypot(pose[0] - truth[0], pose[1] - truth[1]) < 0.05, pose


def test_looks_that_agree_with_the_belief_leave_it_where_it_is():
    walls, rng = WallSet(DOOR), np.random.default_rng(4)
    belief = (9.6, 1.3, math.radians(30.0))
    looks = _looks(walls, belief, extra_looks(walls, belief, [], S, count=4), rng)
    pose, score, here = best_pose(walls, belief, looks, S)
    assert here - score < S.better, (here, score)
    assert misfit(walls, belief, looks, S) < 3.0


def test_a_missing_echo_where_the_map_has_a_near_wall_is_a_misfit():
    # no echo from a wall the map puts 1 m away costs as much as a wrong range
    walls = WallSet(DOOR)
    pose = (3.0, 1.0, 0.0)
    assert misfit(walls, pose, [Look(math.pi / 2, 1.0)], S) == pytest.approx(0.0, abs=1e-6)
    assert misfit(walls, pose, [Look(math.pi / 2, math.inf)], S) == S.cap
    assert misfit(walls, pose, [Look(0.0, math.inf)], S) == 0.0       # nothing ahead in reach


def test_the_extra_looks_are_spread_apart_and_meet_walls_clear_of_their_ends():
    walls = WallSet(DOOR)
    pose = (3.0, 1.0, 0.0)
    taken = [math.pi / 2]
    heads = extra_looks(walls, pose, taken, S, count=4)
    assert heads and all(min(abs(h - t) for t in taken + [g for g in heads if g != h])
                         >= math.radians(15) for h in heads), heads
    for h in heads:
        r = walls.fan(pose[0], pose[1], h, S.half_angle, S.d_max, S.rays)
        assert r < S.d_max - S.no_echo_margin, (h, r)


def test_the_extra_looks_are_one_sweep_that_ends_nearest_the_head():
    # the head turns 18 deg/s: the looks are taken in one sweep, and the sweep ends where
    # the head was (the plan's next look is likely there), not across the body from it
    walls = WallSet(DOOR)
    pose = (3.0, 1.0, 0.0)
    for head in (math.radians(120), math.radians(-100)):
        heads = extra_looks(walls, pose, [head], S, count=4, head=head)
        assert len(heads) >= 3, heads
        steps = np.diff(heads)
        assert (steps > 0).all() or (steps < 0).all(), heads      # one sweep
        assert abs(heads[-1] - head) < abs(heads[0] - head), (head, heads)
        assert sorted(heads) == sorted(extra_looks(walls, pose, [head], S, count=4))
