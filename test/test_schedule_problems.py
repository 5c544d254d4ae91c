"""The seed's reference problems, solved from the shipped problem files (chapters 6, 7)."""

from pathlib import Path

import pytest

from bumpers_ros.schedule import load_problem, simulate, solve

PROBLEMS = Path(__file__).resolve().parents[1] / 'config' / 'problems'
SEED_ORDER = ['drop-off-laundry', 'drop-off-car', 'food-shopping', 'transfer-laundry',
              'pick-up-car', 'pick-up-laundry', 'mail-letters', 'go-home']


def _problem(name):
    return load_problem(PROBLEMS / f'{name}.yaml')


def _times(result, key='lower'):
    return [s[key] for s in result.task_steps()]


def test_reconstructed_figure_6_4_reproduces_table_6_3():
    """The seed's order over the reconstructed distances gives Table 6.3 exactly."""
    result = simulate(_problem('vehicle_errands'), SEED_ORDER)
    assert result.feasible
    assert _times(result) == [61, 66, 98, 123, 187, 192, 198, 254]
    assert _times(result, 'upper') == [61, 66, 108, 138, 202, 207, 216, 272]
    assert _times(result, 'safe') == [69, 74, 106, 131, 208, 213, 234, 290]
    risky = [s['task'] for s in result.task_steps() if s['at_risk']]
    assert risky == ['food-shopping', 'transfer-laundry']          # Table 6.3's asterisks
    speeds = [s['speed'] for s in result.steps if s['kind'] == 'transition']
    assert speeds == [30, 30, 5, 3, 3, 30, 30, 30]


def test_vehicle_errands_meets_or_beats_the_seed():
    """The search's first schedule finishes at 254; optimizing finds a shorter one."""
    first = solve(_problem('vehicle_errands'), optimize=False)
    assert first.feasible and first.finish['lower'] == 254
    best = solve(_problem('vehicle_errands'))
    assert best.feasible and best.finish['lower'] <= 254 <= 290
    steps = best.task_steps()
    assert [s['task'] for s in steps][:2] == ['drop-off-laundry', 'drop-off-car']
    assert _times(best)[:2] == [61, 66]
    assert steps[-1]['task'] == 'go-home' and steps[-1]['safe'] == 290
    by = {s['task']: s for s in steps}
    assert by['pick-up-car']['start'] >= by['drop-off-car']['lower'] + 120   # the garage
    assert 40 <= by['transfer-laundry']['start'] - by['drop-off-laundry']['lower']
    assert by['transfer-laundry']['lower'] - by['drop-off-laundry']['lower'] <= 70
    walked = [s for s in best.steps if s['kind'] == 'transition' and s['mode'] == 'walk']
    assert walked, 'the car is in the shop for part of the day'
    times = [s['start'] for s in steps]
    car_in_shop = (by['drop-off-car']['lower'], by['pick-up-car']['start'])
    for s in best.steps:
        if s['kind'] == 'transition' and car_in_shop[0] < s['lower'] <= car_in_shop[1]:
            assert s['mode'] == 'walk'
    assert times == sorted(times)


def test_forbin_factory_picks_bit_plans_by_evaporation():
    """Table 6.5: widget by 35, makespan 46 or better, plan 2 then plan 3 (swap)."""
    result = solve(_problem('forbin_factory'))
    assert result.feasible
    by = {s['task']: s for s in result.task_steps()}
    assert by['widget-put']['lower'] <= 35
    assert result.finish['lower'] <= 46
    assert 'widget-get-bit' in by and 'widget-put-bit' in by          # empty chuck: plan 2
    assert {'gizmo-swap-get-bit', 'gizmo-swap-remove-bit', 'gizmo-swap-put-bit',
            'gizmo-swap-return-bit'} <= set(by)                      # wrong bit: plan 3
    assert not {'widget-bit-there', 'widget-swap-get-bit', 'gizmo-bit-there',
                'gizmo-get-bit'} & set(by)
    notes = [n for s in result.task_steps() for n in s.get('notes', [])]
    assert 'gizmo-get-bit evaporated' in notes and 'widget-swap-put-bit evaporated' in notes
    lathe_free = by['widget-push-button']['lower'] + 11
    assert by['gizmo-swap-remove-bit']['start'] >= lathe_free      # the chuck restriction
    assert by['widget-get']['start'] >= lathe_free
    assert by['gizmo-get']['start'] >= by['gizmo-push-button']['lower'] + 14


def test_forbin_factory_first_schedule_is_table_6_5():
    """The seed's stopping rule (first complete schedule) reaches 46 within ~100 prefixes."""
    result = solve(_problem('forbin_factory'), optimize=False)
    assert result.feasible and result.stats['strategy'] == 'best'
    assert result.finish['lower'] == 46
    assert result.stats['prefixes_expanded'] <= 100
    order = [s['task'] for s in result.task_steps()]
    assert order[:4] == ['widget-get-bit', 'widget-put-bit', 'widget-push-button',
                         'gizmo-swap-get-bit']       # the gizmo bit fetched while the lathe runs


@pytest.mark.parametrize('name, fielder, first_cover', [
    ('baseball_double_play', 'first-baseman', 'pitcher'),
    ('baseball_bunt', 'third-baseman', 'first-baseman'),
])
def test_double_play_design(name, fielder, first_cover):
    """Section 6.3.2: who fields, the order of the outs and who covers each base."""
    result = solve(_problem(name))
    assert result.feasible
    steps = result.task_steps()
    assert [s['task'] for s in steps] == ['field-ball', 'force-at-second', 'force-at-first']
    by = {s['task']: s for s in steps}
    assert by['field-ball']['player'] == fielder
    assert by['force-at-second']['player'] == 'shortstop'
    assert by['force-at-first']['player'] == first_cover
    assert 'tag-at-second evaporated' in by['force-at-second']['notes']
    assert result.stats['first_solution_expansions'] == 3        # the seed's three nodes


def test_first_baseman_drawn_off_the_bag_is_replaced_by_the_pitcher():
    """Time-stamps: the pitcher runs to first while the first-baseman chases the ball."""
    doc = _problem('baseball_double_play')
    result = solve(doc)
    cover = [s for s in result.steps if s['kind'] == 'transition'
             and s.get('for') == 'force-at-first'][0]
    assert cover['player'] == 'pitcher' and 'throws to pitcher' in cover['task']


def test_dinner_needs_constraint_propagation():
    """Figure 7.1: the seed fails; with propagation roast and rice end within a minute."""
    assert not solve(_problem('dinner'), propagate=False).feasible
    result = solve(_problem('dinner'))
    assert result.feasible
    by = {s['task']: s for s in result.task_steps()}
    assert 0 <= by['turn-off-rice-heat']['lower'] - by['take-roast-out']['lower'] <= 1
    assert by['take-roast-out']['lower'] - by['put-roast-in-oven']['lower'] == 120
    assert by['turn-off-rice-heat']['lower'] - by['start-rice-simmering']['lower'] == 30
    assert ('MAY-START start-rice-simmering 90 put-roast-in-oven'
            in result.stats['implied_constraints'])


def test_cyclic_precedes_is_refused_naming_the_cycle():
    """Section 4.2.3: reduction leaves the cycle."""
    result = solve(_problem('cyclic'))
    assert not result.feasible
    assert 'cash-cheque -> buy-bread -> go-home -> cash-cheque' in result.reason


def test_impossible_deadline_is_refused_naming_the_task():
    """The bank is 50 away and closes at 30."""
    result = solve(_problem('impossible_deadline'))
    assert not result.feasible
    assert 'cash-cheque' in result.reason and '30' in result.reason
    assert result.to_json()['finish'] == {'lower': None, 'upper': None}
