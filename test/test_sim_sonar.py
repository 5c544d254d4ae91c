"""Sonar cone ray casts and wall contact in the PyBullet world (seed 2.2.2, docs/simulator.md)."""

import math

import pytest
from test_sim_worlds import block, open_floor, robot

from bumpers_ros.sim.model import robot_model
from bumpers_ros.sim.simulation import Collision, Simulation, SonarReading


def pings(sim: Simulation, n: int):
    """Ping ``n`` times from where the robot stands; the readings."""
    out = []
    for _ in range(n):
        sim.ping()
        out += [e for e in sim.run(sim.model.ping_time + sim.dt) if isinstance(e, SonarReading)]
    assert len(out) == n
    return out


def expected_range(perpendicular: float, incidence: float, phi: float) -> float:
    """Nearest return of a cone of half-angle phi on a plane wall (the cone's nearest ray)."""
    off = max(abs(incidence) - phi, 0.0)
    return perpendicular / math.cos(off)


@pytest.mark.parametrize('distance', [0.5, 1.0, 1.6, 2.2])
@pytest.mark.parametrize('incidence_deg', [0.0, 6.0, 20.0, 32.0])
def test_reading_matches_the_analytic_distance(distance, incidence_deg):
    world = open_floor(walls=[block('wall', -20.0, distance, 20.0, distance + 0.5)])
    with Simulation(world, robot(), seed=int(distance * 10 + incidence_deg)) as sim:
        m = sim.model
        sim.command(head=math.pi / 2 - math.radians(incidence_deg))   # robot faces +x
        sim.run(6.0)
        expected = expected_range(distance, math.radians(incidence_deg), m.sonar_half_angle)
        for r in pings(sim, 5):
            sd = max(m.accuracy_absolute, m.accuracy_relative * expected)
            assert r.kind == 'wall' and r.wall.startswith('wall:')
            # the head counter is right to head.error_sd; allow its effect on the slant range
            head_err = expected * math.tan(3 * m.head_error_sd) * math.sin(
                max(math.radians(incidence_deg) - m.sonar_half_angle, 0))
            assert r.true_distance == pytest.approx(expected, abs=1e-3 + head_err)
            assert abs(r.range - expected) < 4 * sd + 1e-3 + head_err
            assert r.max_range == pytest.approx(m.d_max)
            assert r.field_of_view == pytest.approx(2 * m.sonar_half_angle)


def test_d_max_from_height_and_dispersion():
    with Simulation(open_floor(), robot(), seed=0) as sim:
        assert sim.model.d_max == pytest.approx(0.45 / math.sin(math.radians(10)))
        assert sim.model.d_max == pytest.approx(robot().d_max)


def test_wall_beyond_d_max_smooth_floor_gives_max_range():
    world = open_floor('tile', walls=[block('wall', 2.8, -5.0, 3.5, 5.0)])
    with Simulation(world, robot(), seed=1) as sim:
        for r in pings(sim, 20):
            assert r.kind == 'none'
            assert r.range == r.max_range == pytest.approx(sim.model.d_max)


def test_wall_beyond_d_max_rough_floor_echoes():
    world = open_floor('carpet', walls=[block('wall', 2.8, -5.0, 3.5, 5.0)])
    with Simulation(world, robot(), seed=1) as sim:
        m = sim.model
        readings = pings(sim, 60)
        floor = [r for r in readings if r.kind == 'floor']
        p = m.surface('carpet').floor_echo_probability
        assert abs(len(floor) - p * 60) < 4 * math.sqrt(60 * p * (1 - p))
        sd = m.accuracy_relative * m.d_max
        for r in floor:
            assert m.d_max - 4 * sd < r.range < m.d_max
        assert all(r.range == m.d_max for r in readings if r.kind == 'none')


def post_readings(bearing_deg: float, cfg, n: int = 3, near: float = None):
    """Ping a 10 cm square post whose near face is ``near`` (default D_max - 5 cm) away."""
    m = robot_model(cfg)
    near = m.d_max - 0.05 if near is None else near
    b = math.radians(bearing_deg)
    cx, cy = (near + 0.05) * math.cos(b), (near + 0.05) * math.sin(b)
    post = block('post', cx - 0.05, cy - 0.05, cx + 0.05, cy + 0.05)
    with Simulation(open_floor(walls=[post]), cfg, seed=3) as sim:
        return pings(sim, n)


def test_fan_is_dense_enough_for_a_10cm_post_at_d_max():
    m = robot_model(robot())
    spacing = m.d_max * 2 * m.sonar_half_angle / (m.sonar_rays - 1)     # arc between rays
    assert spacing <= 0.05              # 4.5 cm at 2.59 m: at least two rays on a 10 cm post


# between the rays of the default fan (1 deg apart), at the centre and at the cone's edge
@pytest.mark.parametrize('bearing_deg', [-9.5, -5.5, 0.0, 0.5, 3.5, 9.5])
def test_thin_post_inside_the_cone_is_seen(bearing_deg):
    cfg = robot()
    near = robot_model(cfg).d_max - 0.05
    readings = post_readings(bearing_deg, cfg)
    assert all(r.kind == 'wall' and r.wall.startswith('post:') for r in readings)
    assert all(near - 0.01 < r.true_distance < near + 0.08 for r in readings)


def test_a_sparse_fan_misses_the_post():
    # the same post between the rays of a 5-ray fan (5 deg, 23 cm apart at D_max) goes unseen
    assert all(r.kind == 'none' for r in post_readings(2.5, robot(sonar__rays=5)))


def test_post_outside_the_cone_is_not_seen():
    post = block('post', 1.5, 0.55, 1.6, 0.65)        # 21 deg off the beam axis
    with Simulation(open_floor(walls=[post]), robot(), seed=3) as sim:
        assert all(r.kind == 'none' for r in pings(sim, 3))


def test_specular_wall_loses_glancing_returns():
    wall = block('glass', -20.0, 1.0, 20.0, 1.5, specular=True)
    with Simulation(open_floor(walls=[wall]), robot(), seed=4) as sim:
        sim.command(head=math.pi / 2)                  # straight at it: returns
        sim.run(6.0)
        assert all(r.kind == 'wall' for r in pings(sim, 3))
        sim.command(head=math.pi / 4)                  # 45 deg incidence > 30 deg: lost
        sim.run(3.0)
        assert all(r.kind == 'none' for r in pings(sim, 3))


def test_a_ping_takes_time_and_is_stamped_at_emission():
    world = open_floor(walls=[block('wall', 1.0, -2.0, 1.5, 2.0)])
    with Simulation(world, robot(), seed=0) as sim:
        sim.run(1.0)
        sim.ping()
        sim.ping()
        got = []
        while len(got) < 2 and sim.time < 2.0:
            got += [(sim.time, e) for e in sim.step() if isinstance(e, SonarReading)]
        (t1, r1), (t2, r2) = got
        assert r1.stamp == pytest.approx(1.0)
        assert t1 == pytest.approx(1.0 + sim.model.ping_time + sim.dt, abs=1e-9) or \
            t1 == pytest.approx(1.0 + sim.model.ping_time, abs=1e-9)
        assert r2.stamp >= r1.stamp + sim.model.ping_time - 1e-9


def test_contact_stops_the_robot_and_is_reported():
    world = open_floor(walls=[block('wall', 1.5, -2.0, 2.0, 2.0)])
    with Simulation(world, robot(), seed=0) as sim:
        sim.command(drive=0.3048, steering=0.0)
        events = sim.run(8.0)
        bumps = [e for e in events if isinstance(e, Collision)]
        assert len(bumps) == 1 and bumps[0].wall.startswith('wall:')
        t = sim.truth()
        assert t.speed == 0.0 and sim.counters().drive_command == 0.0
        gap = 1.5 - t.pose.x                           # body centre to the wall face
        assert sim.model.radius - 0.01 < gap < sim.model.radius + 0.02
        from bumpers_ros.world.map import Pose2D
        assert not sim.place(Pose2D(1.4, 0.0, 0.0))    # inside the wall: refused
        assert sim.truth().pose.x == t.pose.x
        sim.reset()
        assert sim.truth().pose == sim.start and sim.counters().encoder == 0.0
