"""Scheduler building blocks: windows, POs, physics, variables, restrictions, SDA (ch. 3, 4)."""

import math

import pytest

from bumpers_ros.schedule.prerequisites import PrerequisiteObject
from bumpers_ros.schedule.resources import (ActiveRestriction, Domain, interacting_delays,
                                            ResourcePhysics, Restriction, SchedulerVariable,
                                            StateObject, World)
from bumpers_ros.schedule.sda import Conditional, CycleError, SDA
from bumpers_ros.schedule.tasks import ExecutionWindow, Interval, Status, Task


def test_execution_window_reports_the_delay_to_the_next_window():
    """Section 4.4: 9-12 or 14-17; at 13 the task waits for 14; past 17 it cannot be done."""
    w = ExecutionWindow.make(windows=[[14, 17], [9, 12]])
    assert w.windows == ((9.0, 12.0), (14.0, 17.0))
    assert w.earliest_start(10.0, 1.0) == 10.0
    assert w.earliest_start(11.5, 1.0) == 14.0      # does not fit before noon
    assert w.earliest_start(13.0, 1.0) == 14.0
    assert w.earliest_start(16.5, 1.0) is None
    assert w.deadline_for(14.5) == 17.0 and w.deadline == 17.0
    with pytest.raises(ValueError, match='overlaps'):
        ExecutionWindow(((0.0, 5.0), (4.0, 8.0)))


def test_prerequisite_object_counts_down_delay_and_deadline():
    """Section 4.3: transfer the laundry 40 to 70 after dropping it off."""
    po = PrerequisiteObject('drop-off-laundry', 'transfer-laundry', delay=40, deadline=70)
    assert po.countdown(61.0, 61.0) == (40.0, 70.0)
    assert po.countdown(61.0, 91.0) == (10.0, 40.0)
    assert po.countdown(61.0, 140.0)[1] < 0          # the deadline counter went negative
    with pytest.raises(ValueError):
        PrerequisiteObject('a', 'b', delay=10, deadline=5)


def test_interacting_motors_take_fifteen_seconds():
    """Table 3.1: drive 10 ft and head 40 degrees sharing power: 5 s and 15 s."""
    drive, head = interacting_delays([(10.0, 2.5, 2.0), (40.0, 3.0, 2.0)])
    assert drive == pytest.approx(5.0)
    assert head == pytest.approx(15.0)


def test_time_stamps_overlap_state_changes():
    """Table 3.2: the head moves while the body does; state 2 -> 3 costs no delay."""
    motor = ResourcePhysics('motor', delay=lambda s2, s1, time, **v: abs(s2 - s1))
    domain = Domain(World({'head': 0, 'body': 0}, {'head': 0.0, 'body': 0.0}),
                    {'head': motor, 'body': motor})
    state2, state3 = StateObject({'body': 5}), StateObject({'head': 5, 'body': 5})
    world = domain.initial_world
    t12 = state2.delay(world, 0.0, domain)
    assert t12.lower == pytest.approx(5.0)
    world = state2.update(world, 0.0, 5.0, t12, domain)
    assert state3.delay(world, 5.0, domain).lower == pytest.approx(0.0)


def test_scheduler_variable_strategies():
    """Section 3.1.2 / Figure 3.3: ?drive-speed 0.2 / 0.4 / 1.0 against a 20 s head turn."""
    def delay_of(speed):
        return math.inf if speed <= 0 else 4.0 / speed      # drive 4 ft
    values = (0.0, 0.2, 0.4, 1.0)

    def pick(*strategy, target=10.0):
        var = SchedulerVariable('?drive-speed', values, default=1.0, strategy=strategy)
        return var.choose(delay_of, target)[0]
    assert pick('highest+wait') == 1.0
    assert pick('lowest+wait') == 0.2             # 0 cannot move: the lowest usable value
    assert pick('lowest+wait', 'highest+wait') == 0.2
    assert pick('default') == 1.0
    assert pick('match-first') == 0.4              # 10 s: not later than the others
    assert pick('match-last') == 0.4               # 10 s: as close to, not before, 10
    assert pick('match-last', target=12.0) == 0.2  # 20 s is the first not before 12
    assert pick('match-best', target=15.0) == 0.2  # |20 - 15| < |10 - 15|
    assert pick('match-first', 'highest+wait', target=1.0) == 1.0   # nothing fits: fall back
    cont = SchedulerVariable('?v', continuous=(0.1, 2.0), strategy=('match-best',))
    value, d = cont.choose(delay_of, 8.0)
    assert d == pytest.approx(8.0, abs=1e-6) and value == pytest.approx(0.5, abs=1e-6)
    with pytest.raises(ValueError, match='strategy'):
        SchedulerVariable('?x', (1, 2), strategy=('fastest',))


def test_resource_physics_move_and_plan():
    """Figure 3.3: position always movable; the plan names direction and speed."""
    speed = SchedulerVariable('drive_speed', (0.2, 0.4, 1.0), default=1.0,
                              strategy=('match-first', 'highest+wait'))
    position = ResourcePhysics(
        'position', move=lambda s2, s1, time, **v: s2 >= 0,
        delay=lambda s2, s1, time, drive_speed=1.0, **v: abs(s2 - s1) / drive_speed,
        plan=lambda s2, s1, time, drive_speed=1.0, **v:
            f'drive {"forward" if s2 > s1 else "reverse"} at {drive_speed}',
        variables=(speed,))
    d, plan, chosen = position.transition(4.0, 0.0, 0.0, target=10.0)
    assert chosen == {'drive_speed': 0.4} and d == pytest.approx(10.0)
    assert plan == 'drive forward at 0.4'
    assert position.transition(-1.0, 0.0, 0.0) is None


def test_filter_restriction_waits_for_a_time_release_and_blocks_until_a_task():
    """Section 3.2.2: a lathe locked until noon delays the task; a task release forbids."""
    lock = Restriction('lathe-run', 'chuck', 'filter', 'unchanged', release=('rel-time', 4))
    world = World({'chuck': 'widget'}, restrictions=(ActiveRestriction(lock, 6.0, 10.0),))
    assert world.filter_wait('chuck', None, 7.0) == pytest.approx(3.0)
    assert world.filter_wait('chuck', 'widget', 7.0) == 0.0
    assert world.filter_wait('chuck', None, 10.0) == 0.0     # released
    toxic = Restriction('toxic', 'room', 'filter', {'not_in': ['B']}, release=('task', 'x'))
    world = World({'room': 'A'}, restrictions=(ActiveRestriction(toxic, 0.0),))
    assert world.filter_wait('room', 'B', 5.0) is None
    assert world.filter_wait('room', 'C', 5.0) == 0.0
    walk = Restriction('car', 'car', 'behaviour', 'walk')
    world = World({}, restrictions=(ActiveRestriction(walk, 0.0),))
    assert world.behaviours('car', 1.0) == ['walk']


def _tasks(*names):
    return [Task(n, StateObject()) for n in names]


def test_sda_reduction_names_the_cycle():
    """Section 4.2.3: reduce clear columns; what is left is a cycle, named in order."""
    pos = [PrerequisiteObject('a', 'b'), PrerequisiteObject('b', 'c'),
           PrerequisiteObject('c', 'a'), PrerequisiteObject('d', 'a')]
    with pytest.raises(CycleError) as err:
        SDA(_tasks('a', 'b', 'c', 'd'), pos).reduce()
    assert err.value.cycle[0] == err.value.cycle[-1]
    assert set(err.value.cycle) == {'a', 'b', 'c'}
    SDA(_tasks('a', 'b', 'c'), pos[:2]).reduce()          # a chain reduces completely


def test_cso_states_evaporation_and_disjunctive_pos():
    """Section 4.5: waiting -> schedulable -> finished; evaporated tasks release dependents."""
    pos = [PrerequisiteObject('a', 'b', delay=5, deadline=8),
           PrerequisiteObject('x', 'b'),
           PrerequisiteObject('lunch', 'gym', delay=60, active=False, origin='disjunctive')]
    conds = [Conditional('a', make_evaporate=('x',)),
             Conditional('lunch', activate=(2,))]
    sda = SDA(_tasks('a', 'b', 'x', 'lunch', 'gym'), pos, conds)
    s0 = sda.initial()
    assert sda.status(s0, 1) == Status.WAITING
    assert sda.status(s0, 4) == Status.SCHEDULABLE        # inactive PO does not block
    s1, _, notes = sda.schedule(s0, 0, 10.0)
    assert notes == ['x evaporated']
    assert sda.status(s1, 2) == Status.EVAPORATED
    assert sda.status(s1, 1) == Status.SCHEDULABLE
    assert sda.countdown(s1, 1)[:2] == (15.0, 18.0)
    s2, _, _ = sda.schedule(s1, 3, 20.0)                  # lunch switches the gym PO on
    assert sda.countdown(s2, 4)[0] == 80.0
    assert sda.status(s2, 0) == Status.FINISHED
    assert sda.status(sda.fail(s2, 1), 1) == Status.FAILED
    assert Status.LOOPING.value == 'looping'              # loops: the next issue
    assert Interval(1, 2) + Interval(3, 4) == Interval(4, 6)
