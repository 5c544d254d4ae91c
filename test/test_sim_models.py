"""The robot's error models in the stepped simulation (seed 2.2.1): seeded runs."""

import math

import numpy as np
import pytest
from test_sim_worlds import open_floor, robot

from bumpers_ros.sim.errors import coast_distance, Head, lateral_drift_bound, SteeringStepper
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


def drift_runs(speed: float, cfg, seeds=range(12), distance: float = 2.0, samples: int = 8):
    """Straight seeded runs at ``speed``: the trend statistics; asserts Figure 2.16 at every step.

    Returns (variance ratios, fraction of increments with the final sign, |y| / bound at the end).
    """
    ratios, same_sign, end_ratio = [], [], []
    for seed in seeds:
        with Simulation(open_floor(), cfg, seed=seed) as sim:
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
    return np.mean(ratios), np.mean(same_sign), np.mean(end_ratio), max(end_ratio)


def trending(ratio: float, same_sign: float, samples: int = 8) -> bool:
    """Successive errors keep their direction and size (footnote 6), not white noise."""
    return ratio > 0.5 * samples and same_sign > 0.75


@pytest.mark.parametrize('speed', [0.06096, 0.12192, FAST])
def test_lateral_drift_bounded_and_trending(speed):
    ratio, same_sign, mean_end, max_end = drift_runs(speed, robot())
    assert trending(ratio, same_sign)
    assert mean_end > 0.2                       # the drift uses a fair part of its budget
    assert max_end <= 1.0


def test_drift_trend_statistic_rejects_white_noise():
    # the same statistic on a drift with no per-run bias and a walk that forgets in 1 cm
    white = robot(drift__bias_sd=0.0, drift__walk_sd=30.0, drift__correlation_length=0.01,
                  drift__settle_length=0.01)
    ratio, same_sign, _, max_end = drift_runs(FAST, white, seeds=range(6))
    assert not trending(ratio, same_sign)
    assert ratio < 3.0 and max_end <= 1.0


def test_drift_bound_holds_under_heavy_steering_knocks():
    # a drift pressed against its bound (bias sd 3: tanh ~ 1) and knocks every few cm, each
    # held 5 cm: without taking their heading from the drift budget this breaks Figure 2.16
    knocky = robot(steering__kick_per_m=15.0, steering__kick_length=0.05, drift__bias_sd=3.0)
    ratio, same_sign, mean_end, max_end = drift_runs(0.06096, knocky, seeds=range(6))
    assert max_end <= 1.0 and mean_end > 0.5


def test_drift_bound_holds_on_every_course_not_only_from_the_start():
    # a drift that swings from side to side within a metre or two; every 1.5 m the program
    # re-commands straight ahead (a new course, as a correction would): the deviation from
    # the line the robot was on at that moment stays inside Figure 2.16's bound too
    swinging = robot(drift__bias_sd=0.0, drift__walk_sd=3.0, drift__correlation_length=1.0)
    speed, worst = 0.06096, 0.0
    for seed in range(4):
        with Simulation(open_floor(), swinging, seed=seed) as sim:
            bound = lateral_drift_bound(sim.model, speed)
            sim.command(drive=speed, steering=0.0)
            for _ in range(5):
                o, start = sim.truth().pose, sim.truth().travel
                c, s = math.cos(o.yaw), math.sin(o.yaw)
                while sim.truth().travel - start < 1.5:
                    sim.step()
                    p, d = sim.truth().pose, sim.truth().travel - start
                    side = -(p.x - o.x) * s + (p.y - o.y) * c
                    assert abs(side) <= bound * d + 1e-9
                    worst = max(worst, abs(side) / (bound * d) if d > 0.05 else 0.0)
                sim.command(steering=0.0)
    assert worst > 0.7                          # the swings do reach the bound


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


def test_steering_lasting_spurious_steps_grow_with_the_angle():
    from test_sim_worlds import model
    rate = 3.0
    m = model(steering__lost_step_probability=0.0, steering__spurious_steps_per_m=rate,
              steering__kick_per_m=0.0)
    st = SteeringStepper(m)
    rng = np.random.default_rng(11)
    st.command(math.radians(40))
    for _ in range(100):
        st.update(0.02, 0.0, rng)                           # turn the wheel, not rolling
    assert st.true == st.counter == st.target and st.pulses == 22
    exposure, toward, before = 0.0, 0, st.true
    for _ in range(20000):                                  # roll 60 m, never re-commanded
        exposure += rate * abs(st.true - m.steer_max_steps) / m.steer_max_steps * 0.003
        st.update(0.02, 0.003, rng)
        if st.true != before:
            toward += abs(st.true - m.steer_max_steps) < abs(before - m.steer_max_steps)
            before = st.true
    assert st.spurious > 20
    assert abs(st.spurious - exposure) < 4 * math.sqrt(exposure)
    p = m.spurious_toward_center
    assert abs(toward - p * st.spurious) < 4 * math.sqrt(st.spurious * p * (1 - p))
    assert st.counter_angle == pytest.approx(math.radians(39.6))   # the counter never saw them
    assert st.true_angle != st.counter_angle and st.pulses == 22
    st.command(0.0)                                         # none at straight: only knocks
    for _ in range(100):
        st.update(0.02, 0.0, rng)
    st.true = st.counter
    n = st.spurious
    for _ in range(5000):
        st.update(0.02, 0.003, rng)
    assert st.spurious == n and st.true == st.counter


def test_steering_knocks_turn_the_wheel_unseen_and_spring_back():
    rate = 2.0
    cfg = robot(steering__lost_step_probability=0.0, steering__spurious_steps_per_m=0.0,
                steering__kick_per_m=rate)
    with Simulation(open_floor(), cfg, seed=11) as sim:
        st, m = sim.steering, sim.model
        sim.command(drive=FAST, steering=0.0)
        off, offsets = 0, set()
        for _ in range(3000):                               # 60 s at FAST
            sim.step()
            assert sim.counters().steering == 0.0           # no pulse: the counter never sees it
            gap = round((sim.truth().steering - sim.counters().steering) / m.steer_step)
            offsets.add(gap)
            off += gap != 0
        travel = sim.truth().travel
        # one knock at a time: knocks come at rate per metre of unknocked roll
        expected = rate * (travel - st.kicks * m.kick_length)
        assert abs(st.kicks - expected) < 4 * math.sqrt(expected)
        assert offsets == {-1, 0, 1} and st.pulses == 0 and st.spurious == 0
        # each knock lasts kick_length of roll (FAST: 6.1 mm a step)
        steps_per_kick = m.kick_length / (FAST * sim.dt)
        assert off == pytest.approx(st.kicks * steps_per_kick, rel=0.25)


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


def test_slip_noise_grows_with_the_square_root_of_travel():
    errors = []
    for seed in range(30):
        with Simulation(open_floor(), robot(slip__bias_sd=0.0), seed=seed) as sim:
            sim.command(drive=FAST)
            sim.run(10.0)
            errors.append(sim.counters().encoder - sim.truth().travel)
    expected = sim.model.slip_noise_sd * math.sqrt(sim.truth().travel)
    assert 0.6 * expected < np.std(errors) < 1.5 * expected
    assert abs(np.mean(errors)) < 4 * expected / math.sqrt(len(errors))


def test_head_slip_adds_up_until_homing():
    from test_sim_worlds import model
    m = model(head__error_sd_deg=0.0, head__slip_sd_deg=0.2)
    finals = []
    for seed in range(200):
        rng, head = np.random.default_rng(seed), Head(m)
        for k in range(25):
            head.command(0.8 if k % 2 else -0.8, 0.0, rng)
            head.update(10.0)
        finals.append(head.true_angle - head.counter)
        head.command(math.pi, 0.0, rng)                  # home at the left stop
        head.update(20.0)
        assert head.true_angle == head.counter == m.head_limit and head.slipped == 0.0
    # a walk of 25 moves: sd 0.2 deg x 5 (fresh errors alone would give 0.2 deg)
    assert 0.8 * 5 * m.head_slip_sd < np.std(finals) < 1.2 * 5 * m.head_slip_sd
