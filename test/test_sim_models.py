"""The robot's error models in the stepped simulation (seed 2.2.1, DESIGN.md 5): seeded runs."""

import math

import numpy as np
import pytest
from test_sim_worlds import open_floor, robot

from bumpers_ros.sim.errors import coast_distance, lateral_drift_bound
from bumpers_ros.sim.simulation import Simulation

FAST = 0.3048
NO_SLIP = dict(slip__bias_sd=0.0, slip__noise_sd=0.0)


def coast_run(surface: str, seed: int):
    """Drive FAST 3 s, cut the drive: (true coast distance, encoder change after the cut)."""
    with Simulation(open_floor(surface), robot(**NO_SLIP), seed=seed) as sim:
        sim.command(drive=FAST)
        sim.run(3.0)
        assert sim.truth().speed == pytest.approx(FAST)
        travel, encoder = sim.truth().travel, sim.counters().encoder
        assert encoder == pytest.approx(travel)          # powered, no slip: encoder = travel
        sim.command(drive=0.0)
        sim.run(3.0)
        assert sim.truth().speed == 0.0
        return sim.truth().travel - travel, sim.counters().encoder - encoder, sim.model


def test_coasting_is_not_counted_and_depends_on_the_surface():
    means = {}
    for surface in ('tile', 'carpet'):
        coasts = []
        for seed in range(12):
            coast, counted, model = coast_run(surface, seed)
            assert counted == 0.0                        # the encoder is off while coasting
            coasts.append(coast)
        expected = coast_distance(FAST, model.surface(surface).coast_deceleration)
        assert np.mean(coasts) == pytest.approx(expected, rel=0.06)
        assert all(abs(c - expected) < 4 * model.coast_spread * expected for c in coasts)
        assert np.std(coasts) > 0                        # each coast draws its own spread
        means[surface] = np.mean(coasts)
    assert means['carpet'] < 0.5 * means['tile']


def test_coast_grows_with_speed():
    def coast(speed):
        with Simulation(open_floor(), robot(coasting__spread=0.0), seed=1) as sim:
            sim.command(drive=speed)
            sim.run(2.0)
            before = sim.truth().travel
            sim.command(drive=0.0)
            sim.run(3.0)
            return sim.truth().travel - before
    slow, medium, fast = (coast(v) for v in (0.06096, 0.12192, FAST))
    assert slow < medium < fast
    assert fast == pytest.approx(coast_distance(FAST, 0.3), rel=1e-6)


def test_slip_bias_per_run_as_configured():
    ratios = []
    for seed in range(40):
        with Simulation(open_floor(), robot(slip__noise_sd=0.0), seed=seed) as sim:
            sim.command(drive=FAST)
            sim.run(5.0)
            ratios.append(sim.counters().encoder / sim.truth().travel - 1.0)
            assert sim.slip.bias == pytest.approx(ratios[-1])
    sd = sim.model.slip_bias_sd
    assert abs(np.mean(ratios)) < 4 * sd / math.sqrt(len(ratios))
    assert 0.6 * sd < np.std(ratios) < 1.5 * sd


@pytest.mark.parametrize('speed', [0.06096, 0.12192, FAST])
def test_lateral_drift_bounded_and_trending(speed):
    distance = 2.0
    samples = 8
    ratios, same_sign, end_ratio = [], [], []
    for seed in range(12):
        with Simulation(open_floor(), robot(), seed=seed) as sim:
            bound = lateral_drift_bound(sim.model, speed)
            sim.command(drive=speed, steering=0.0)
            ys, done = [0.0], 1
            while done <= samples:
                sim.step()
                t = sim.truth()
                assert abs(t.pose.y) <= bound * t.travel + 1e-9     # Figure 2.16
                if t.travel >= done * distance / samples:
                    ys.append(t.pose.y)
                    done += 1
            inc = np.diff(ys)
            # variance ratio: 1 for white-noise increments, len(inc) for a steady trend
            ratios.append(ys[-1] ** 2 / (len(inc) * np.mean(inc ** 2)))
            same_sign.append(np.mean(np.sign(inc) == np.sign(ys[-1])))
            end_ratio.append(abs(ys[-1]) / (bound * distance))
    # trends, not white noise: successive errors keep their direction and magnitude
    assert np.mean(ratios) > 0.5 * samples
    assert np.mean(same_sign) > 0.75
    assert np.mean(end_ratio) > 0.2
    assert max(end_ratio) <= 1.0


def test_steering_counter_and_wheel_part_ways_with_lost_steps():
    p_lost = 0.05
    cfg = robot(steering__lost_step_probability=p_lost, steering__spurious_steps_per_m=0.0)
    with Simulation(open_floor(), cfg, seed=7) as sim:
        step = sim.model.steer_step
        for k in range(40):
            sim.command(steering=math.radians(40 if k % 2 else -40))
            sim.run(1.0)
        st = sim.steering
        assert st.counter == st.target                     # the robot believes it arrived
        n = st.pulses
        assert n > 1500
        assert abs(st.lost - p_lost * n) < 4 * math.sqrt(n * p_lost * (1 - p_lost))
        gap = abs(st.counter - st.true)
        assert gap > 0 and gap <= st.lost
        assert sim.counters().steering == pytest.approx(math.radians(40) // step * step, abs=step)
        assert sim.truth().steering != pytest.approx(sim.counters().steering)
        sim.command(steering=math.radians(90))            # home at the left stop
        sim.run(2.0)
        assert st.true == 0 and st.counter == 0
        assert sim.truth().steering == sim.counters().steering == sim.model.steer_limit


def test_steering_spurious_steps_while_rolling_as_configured():
    rate = 2.0
    cfg = robot(steering__lost_step_probability=0.0, steering__spurious_steps_per_m=0.0,
                steering__spurious_base_per_m=rate)
    with Simulation(open_floor(), cfg, seed=11) as sim:
        sim.command(drive=FAST, steering=0.0)
        sim.run(60.0)
        travel = sim.truth().travel
        expected = rate * travel
        assert abs(sim.steering.spurious - expected) < 4 * math.sqrt(expected)
        assert sim.counters().steering == 0.0                # no pulse: the counter never saw them
        assert sim.steering.pulses == 0


def test_default_steering_loses_steps_at_the_configured_rate():
    with Simulation(open_floor(), robot(), seed=3) as sim:
        for k in range(60):
            sim.command(steering=math.radians(50 if k % 2 else -50))
            sim.run(1.3)
        st = sim.steering
        p = sim.model.lost_step_probability
        assert abs(st.lost - p * st.pulses) < 4 * math.sqrt(st.pulses * p * (1 - p))


def test_head_turns_at_a_finite_rate_with_a_small_error():
    with Simulation(open_floor(), robot(), seed=2) as sim:
        sim.command(head=math.radians(90))
        sim.run(2.5)
        assert sim.counters().head == pytest.approx(math.radians(45), abs=1e-9)   # 18 deg/s
        sim.run(3.0)
        assert sim.counters().head == pytest.approx(math.radians(90))
        errors = []
        for k in range(30):
            sim.command(head=math.radians(60 if k % 2 else -60), head_speed=10.0)
            sim.run(7.0)
            errors.append(sim.truth().head - sim.counters().head)
        sd = sim.model.head_error_sd
        assert 0.5 * sd < np.std(errors) < 1.6 * sd
        sim.command(head=math.pi)                           # the left hard stop homes the head
        sim.run(12.0)
        assert sim.truth().head == sim.counters().head == sim.model.head_limit


def scripted_run(seed: int):
    """Drive a short route with turns and pings; return every pose and reading."""
    from test_sim_worlds import block
    world = open_floor(walls=[block('ahead', 3.0, -1.0, 3.5, 1.0),
                              block('left', -1.0, 1.2, 4.0, 1.5)])
    trace = []
    with Simulation(world, robot(), seed=seed, sonar_rate=5.0) as sim:
        for drive, steer, head, secs in [(FAST, 0.0, 1.2, 3.0), (0.12192, 0.3, 0.0, 2.0),
                                         (0.0, 0.0, -0.8, 2.0)]:
            sim.command(drive=drive, steering=steer, head=head)
            for ev in sim.run(secs):
                trace.append(('ev', ev.stamp, getattr(ev, 'range', None)))
            t = sim.truth()
            trace.append(('pose', t.pose.x, t.pose.y, t.pose.yaw, sim.counters().encoder))
    return trace


def test_same_seed_same_trajectory_different_seed_different():
    a, b, c = scripted_run(5), scripted_run(5), scripted_run(6)
    assert a == b
    assert a != c
    assert sum(1 for e in a if e[0] == 'ev') >= 30
