"""The simulator node's tick: at most ``max_tick`` of sim time per tick at any real-time factor.

A tick is the robot's control period over DDS (commands apply and counters go out once a
tick). At RTF 50 the old fixed 0.004 s tick ran 0.2 s of sim per tick, and a late tick on a
loaded machine up to 0.1 wall s x RTF (2 s of sim at RTF 20) with no command in between.
"""

import time

from bumpers_ros.nodes.simulator import node_defaults, tick_period, tick_steps

DT = 0.02


def test_the_period_shrinks_so_a_tick_stays_within_max_tick():
    assert tick_period(0.004, 0.1, 20.0) == 0.004        # 0.08 s of sim per tick
    assert abs(tick_period(0.004, 0.1, 50.0) - 0.002) < 1e-12
    assert abs(tick_period(0.004, 0.1, 100.0) - 0.001) < 1e-12
    assert tick_period(0.004, 0.1, 1.0) == 0.004
    d = node_defaults()
    assert d['max_tick'] >= d['step'] and d['wall_period'] > 0


def test_on_time_ticks_run_the_asked_real_time_factor():
    budget, steps = 0.0, 0
    for _ in range(1000):                               # 4 s of wall time at RTF 20
        n, budget = tick_steps(budget, 0.004, 20.0, DT, 0.1)
        assert n <= 5
        steps += n
    assert abs(steps * DT - 80.0) <= DT + 1e-9


def test_a_late_tick_runs_at_most_max_tick_and_the_sim_slows_instead_of_jumping():
    n, budget = tick_steps(0.0, 0.5, 20.0, DT, 0.1)     # the process slept 0.5 s
    assert n == 5 and abs(budget - 0.1) < 1e-9          # 0.1 s of sim run, one tick carried
    n, budget = tick_steps(budget, 0.004, 20.0, DT, 0.1)
    assert n == 5 and abs(budget - 0.08) < 1e-9         # caught up within the cap
    n, budget = tick_steps(budget, 0.0, 20.0, DT, 0.1)
    assert n == 4 and abs(budget) < 1e-9


def test_jitter_is_carried_and_a_clock_that_goes_back_adds_nothing():
    budget, steps = 0.0, 0
    for k in range(1000):                               # RTF 50 at 0.002 s, +-50 % jitter
        n, budget = tick_steps(budget, 0.001 if k % 2 else 0.003, 50.0, DT, 0.1)
        steps += n
    assert abs(steps * DT - 100.0) <= 0.1 + 1e-9
    assert tick_steps(0.0, -1.0, 20.0, DT, 0.1) == (0, 0.0)


def test_the_node_sends_clock_at_most_clock_rate_and_runs_at_most_max_tick_a_tick(nodes, ros):
    """Over DDS at RTF 50: /clock at most 50 times a wall second, joint states every tick."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    proc = nodes.start('simulator', map='second_left.yaml', seed=1, real_time_factor=50)
    clock = ros.collect(Clock, '/clock')
    joints = ros.collect(JointState, '/robot/joint_states')
    assert ros.wait_for(lambda: len(clock) > 5 and joints, 20), nodes.output(proc)
    n0, j0 = len(clock), len(joints)
    t0 = time.monotonic()
    ros.spin_for(3.0)
    wall = time.monotonic() - t0
    sim = [m.clock.sec + 1e-9 * m.clock.nanosec for m in clock[n0:]]
    assert 0 < len(sim) <= 50 * wall * 1.1 + 2, len(sim)         # was one per 4 ms tick
    assert sim[-1] - sim[0] <= 50 * wall + 0.5                    # never faster than asked
    # state_rate 20 Hz of sim: at most one state a tick, and a tick is 0.1 s of sim at most,
    # so at RTF 50 the states come every 0.1 s of sim (0.2 s with the old 0.004 s tick)
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in joints[j0:]]
    gaps = sorted(b - a for a, b in zip(stamps, stamps[1:]))
    assert gaps and gaps[len(gaps) // 2] <= 0.1 + 1e-6, gaps[len(gaps) // 2]
    assert proc.poll() is None
