"""The task_scheduler node over DDS: problems in, itineraries out, bad input as events."""

import json
from pathlib import Path

import pytest

String = pytest.importorskip('std_msgs.msg').String

PROBLEMS = Path(__file__).resolve().parents[1] / 'config' / 'problems'


def _payloads(messages, schema=None):
    out = [json.loads(m.data) for m in messages]
    return [d for d in out if schema is None or d.get('schema') == schema]


def _ready(ros, pub, timeout=15.0):
    assert ros.wait_for(lambda: pub.get_subscription_count() > 0, timeout), \
        'task_scheduler did not subscribe'


def test_problem_in_solution_out_and_bad_problems_become_events(nodes, ros):
    proc = nodes.start('task_scheduler')
    solutions = ros.collect(String, '/task_scheduler/solution')
    events = ros.collect(String, '/bumpers/events')
    pub = ros.publisher(String, '/task_scheduler/problem')
    _ready(ros, pub)
    pub.publish(String(data='domain: [places'))                       # not YAML
    pub.publish(String(data=(PROBLEMS / 'forbin_factory.yaml').read_text()))
    assert ros.wait_for(lambda: any(d.get('name') == 'forbin-factory'
                                    for d in _payloads(solutions)), 20.0), \
        nodes.output(proc)
    doc = [d for d in _payloads(solutions) if d.get('name') == 'forbin-factory'][0]
    assert doc['schema'] == 'bumpers/solution/1'
    assert doc['feasible'] is True and doc['finish']['lower'] <= 46
    assert {'task', 'kind', 'lower', 'safe', 'upper', 'reasons'} <= set(doc['steps'][0])
    bad = [d for d in _payloads(events, 'bumpers/event/1') if d['kind'] == 'bad_problem']
    assert bad and 'not valid YAML' in bad[0]['message']
    assert bad[0]['node'] == 'task_scheduler' and bad[0]['level'] == 'error'
    refused = [d for d in _payloads(solutions) if d.get('error')]
    assert refused and refused[0]['feasible'] is False
    pub.publish(String(data=(PROBLEMS / 'cyclic.yaml').read_text()))   # still serving
    assert ros.wait_for(lambda: any(d.get('name') == 'cyclic-precedes'
                                    for d in _payloads(solutions)), 20.0)
    cyclic = [d for d in _payloads(solutions) if d.get('name') == 'cyclic-precedes'][0]
    assert cyclic['feasible'] is False and 'cash-cheque' in cyclic['reason']
    assert proc.poll() is None


def test_plans_in_schedule_out_and_unknown_domain_is_an_event(nodes, ros):
    proc = nodes.start('task_scheduler')
    schedules = ros.collect(String, '/bumpers/schedule', latched=True)
    events = ros.collect(String, '/bumpers/events')
    plans = ros.publisher(String, '/bumpers/plans', latched=True)
    _ready(ros, plans)
    robot = {'domain': 'robot', 'name': 'goal-7',
             'tasks': [{'name': 'follow-wall', 'requires': {'sonar': 1}}]}
    plans.publish(String(data=json.dumps({'schema': 'bumpers/plans/1', 'goal_id': 'g7',
                                          'problem': robot})))
    assert ros.wait_for(lambda: any(d['kind'] == 'bad_problem' for d in
                                    _payloads(events, 'bumpers/event/1')), 20.0), \
        nodes.output(proc)
    event = [d for d in _payloads(events, 'bumpers/event/1') if d['kind'] == 'bad_problem'][0]
    assert 'requires.sonar' in event['message'] and event['goal_id'] == 'g7'
    plans.publish(String(data='{"schema": "bumpers/plans/1", "goal_id": '))   # broken JSON
    assert ros.wait_for(lambda: any(d['kind'] == 'malformed_message' for d in
                                    _payloads(events, 'bumpers/event/1')), 20.0)
    places = {'domain': 'places', 'name': 'goal-8', 'start': {'place': 'a'},
              'coordinates': {'a': [0, 0], 'b': [3, 4]}, 'tasks': [{'name': 'b'}]}
    plans.publish(String(data=json.dumps({'schema': 'bumpers/plans/1', 'goal_id': 'g8',
                                          'problem': places})))
    assert ros.wait_for(lambda: any(d.get('goal_id') == 'g8'
                                    for d in _payloads(schedules)), 20.0)
    doc = [d for d in _payloads(schedules) if d.get('goal_id') == 'g8'][0]
    assert doc['schema'] == 'bumpers/schedule/1' and doc['feasible'] is True
    assert doc['finish']['lower'] == pytest.approx(5.0)
    # A robot-like plan: resources with a shared ?drive-speed scheduler variable (Figure 3.3)
    import yaml
    hero = yaml.safe_load((PROBLEMS / 'hero_drive_speed.yaml').read_text())
    plans.publish(String(data=json.dumps({'schema': 'bumpers/plans/1', 'goal_id': 'g9',
                                          'problem': hero})))
    assert ros.wait_for(lambda: any(d.get('goal_id') == 'g9'
                                    for d in _payloads(schedules)), 20.0)
    doc = [d for d in _payloads(schedules) if d.get('goal_id') == 'g9'][0]
    speeds = [s.get('?drive-speed') for s in doc['steps'] if s['kind'] == 'transition']
    assert speeds == [1.0, 0.4, 1.0, 0.2, 1.0]
    assert proc.poll() is None
