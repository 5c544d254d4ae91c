"""TEST FIXTURE: a hand-built ``bumpers/schedule/1`` itinerary for a planned route.

This is not the scheduler: it writes, by hand, the itinerary shape docs/pipeline.md fixes
(transition steps with ``head`` and ``?drive-speed``, task steps with ``do:``, repeat blocks
with ``times`` / ``every`` / ``until`` / ``contingency``), so the interpreter's tests and the
closed loop can run on a real route (bumpers_ros.route) independently of the scheduler. The
times are rough (distance / speed); the tests only need their shape.
"""

import math
from typing import Any, Dict, List, Optional

from bumpers_ros.instantiate import instantiate, load_library
from bumpers_ros.interpret import compile_schedule, Executor, RobotLimits
from bumpers_ros.interpret.geometry import WallSet
from bumpers_ros.interpret.robot import run_simulation, SimulationRobot
from bumpers_ros.paths import config_path
from bumpers_ros.payload import decode, encode
from bumpers_ros.route import RoutePlanner
from bumpers_ros.schedule import parse_problem, solve
from bumpers_ros.sim.model import robot_model
from bumpers_ros.sim.simulation import Simulation
from bumpers_ros.world.map import load_map
from bumpers_ros.world.robot import load_robot

FAST, MEDIUM, SLOW = 0.3048, 0.12192, 0.06096
RIGHT45, LEFT90 = -math.pi / 4, math.pi / 2


def run_itinerary(m, route, doc, seed: int, amounts=None, world=None, timeout: float = 900,
                  start=None, timing=None):
    """Compile an itinerary and run it on the pure simulator: (run, executor, true world).

    ``start`` is a place name or Pose2D of the true world (default: the map's robot_start);
    ``timing``: a ControlTiming, to run at the simulator node's timing.
    """
    model = robot_model(load_robot('config/robot.yaml'))
    prog = compile_schedule(doc, route)
    with Simulation(world or m, model, seed=seed, amounts=amounts or {}, start=start) as sim:
        robot = SimulationRobot(sim, queued=timing is not None)
        ex = Executor(prog, m, robot, RobotLimits.from_model(model))
        return run_simulation(sim, ex, timeout=timeout, timing=timing), ex, sim.world


def assert_arrived(run, world, goal: str, within: float = 0.5) -> None:
    """Check a run ended ``arrived``, untouched, within ``within`` m of the true ``goal``."""
    g = world.places[goal]
    x, y, _ = run.final_truth
    assert run.outcome.outcome == 'arrived', run.outcome
    assert run.collisions == 0
    assert math.hypot(x - g.x, y - g.y) <= within, (run.final_truth, g)


def assert_turned_where_the_corridor_is(ex, group: str, amount=None, tol: float = 0.6) -> None:
    """Check the awaited opening was seen in ``group``, placed within ``tol`` of ``amount``."""
    ev = [e for e in ex.events if e['kind'] == 'opening']
    assert ev and ev[0]['group'] == group, ex.events
    if amount is not None:
        assert abs(ex.amounts[group] - amount) <= tol, (ex.amounts, amount)


def plan_route(map_file: str, goal: str, start=None, goal_id: str = 'test-goal'):
    """Plan a real route with the route planner's Python API; returns (map, payload)."""
    m = load_map(map_file)
    robot = load_robot('config/robot.yaml')
    planner = RoutePlanner(m, robot.radius, robot.d_max)
    g = m.resolve_place(goal)
    s = start or m.robot_start
    yaw = s[2] if len(s) > 2 else None
    return m, planner.plan((s[0], s[1]), (g[0], g[1]), start_yaw=yaw).payload(goal_id)


def planned(map_file: str, goal: str, start: Optional[str] = None):
    """Route, instantiate and schedule as the nodes chain them (docs/pipeline.md).

    Returns (map, route payload, bumpers/schedule/1); ``start`` is a place name (default: the
    map's robot_start). Raises AssertionError if the scheduler finds no schedule.
    """
    robot = load_robot(config_path('robot.yaml'))
    m0 = load_map(map_file)
    m, route = plan_route(map_file, goal, start=tuple(m0.resolve_place(start)) if start else None)
    route = decode(encode('bumpers/route/1', **route), 'bumpers/route/1')
    plans = instantiate(route, load_library(config_path('plan_library.yaml')), robot)
    result = solve(parse_problem(plans.problem, 'planned'))
    assert result.feasible, result.reason
    return m, route, dict(result.to_json(), goal_id=route['goal_id'])


def route_summary(route: Dict[str, Any], m) -> Dict[str, Any]:
    """Build the problem's ``route:`` entry (pipeline.md) from a bumpers/route/1 payload."""
    segs, acc = [], 0.0
    for s in route['segments']:
        segs.append({
            'index': s['index'], 'feedback': s['feedback'], 'type': s['type'],
            'side': s['wall']['side'], 'wall_distance': s['wall']['distance'],
            'width': s['width'], 'start': acc,
            'length': [s['min_length'], s['max_length']],
            'entry': s['entry'], 'exit': s['exit'], 'landmark': s['landmark'],
            'openings': s['openings']})
        acc += s['length']
    st = route['path'][0]
    return {'goal_id': route['goal_id'], 'map': route['map'],
            'start': {'x': st[0], 'y': st[1],
                      'yaw': route['segments'][0]['entry']['yaw']
                      if route.get('start_yaw') is None else route['start_yaw']},
            'goal': {'x': route['goal'][0], 'y': route['goal'][1]}, 'segments': segs}


def _stop_distance(route: Dict[str, Any], m):
    """How far the sonar reads the far wall from the goal, if it can (else None)."""
    segs = route['segments']
    last = [s for s in segs if s['feedback'] == 'follow_wall'][-1]
    if last['landmark']['kind'] != 'far_wall':
        return None
    g = route['goal']
    (ax, ay), (bx, by) = last['path'][0], last['path'][-1]
    yaw = math.atan2(by - ay, bx - ax)
    d = WallSet(m).fan(g[0], g[1], yaw, math.radians(10), 10.0, 21)
    return d if d < 2.591 - 0.2 else None


def _t(step: Dict[str, Any], t: float) -> Dict[str, Any]:
    step.update({'lower': t, 'safe': t * 1.5 + 10.0, 'upper': t * 1.3 + 5.0})
    return step


def _look(head: float, seg: int, pos: float) -> List[Dict[str, Any]]:
    return [{'kind': 'task', 'task': 'check-wall', 'segment': seg, 'position': pos,
             'head': head, 'do': {'op': 'measure_distance'}},
            {'kind': 'task', 'task': 'correct-course', 'segment': seg, 'position': pos,
             'head': None, 'do': {'op': 'make-steering-correction'}}]


def itinerary(route: Dict[str, Any], m, every: float = 0.6,
              swing: bool = False) -> Dict[str, Any]:
    """Write an itinerary for ``route``: wall following, opening or far-wall loops, goal."""
    summary = route_summary(route, m)
    steps: List[Dict[str, Any]] = []
    t = 0.0
    for seg, s in zip(summary['segments'], route['segments']):
        k, start = seg['index'], seg['start']
        lm = s['landmark']
        speed = FAST if s['feedback'] == 'follow_wall' else SLOW
        head = RIGHT45 if s['wall']['side'] == 'right' else -RIGHT45
        steps.append(_t({'kind': 'transition', 'task': f'enter segment {k}', 'segment': k,
                         'position': start, 'head': head, '?drive-speed': speed}, t))
        end = start + s['length']
        if lm['kind'] == 'opening' and s['feedback'] == 'follow_wall':
            lo, hi = lm['bounds']
            first = [o for o in lm['openings'] if o['n'] == 1][0]
            # turning the head takes 7.5 s (0.9 m at MEDIUM): start looking early enough
            look_from = start + max(first['bounds'][1] + 1.0, lo - 3.0) \
                if lm['n'] > 1 else start + max(lo - 3.0, 0.0)
            n_fast = max(int((look_from - start) / every), 1)
            steps.append(_t({'kind': 'repeat', 'segment': k, 'position': start, 'repeat': {
                'times': {'min': max(n_fast - 3, 0), 'max': n_fast + 3},
                'every': {'property': 'position', 'by': every},
                'until': {'event': 'position', 'at': look_from},
                'iteration': {'lower': every / FAST, 'safe': every / FAST,
                              'upper': every / FAST * 1.3},
                'body': _look(head, k, start)}}, t + (look_from - start) / FAST))
            t += (look_from - start) / FAST
            side = lm['side']
            e = s['entry']
            look = e['yaw'] + (LEFT90 if side == 'left' else -LEFT90)
            wall_d = min(WallSet(m).fan(e['x'], e['y'], look, 0.0, 10.0, 1), 10.0)
            look_head = LEFT90 if side == 'left' else -LEFT90
            steps.append(_t({'kind': 'transition', 'task': 'look for the corridor',
                             'segment': k, 'position': look_from, 'head': look_head,
                             '?drive-speed': MEDIUM}, t))
            span = start + hi + 0.5 - look_from
            n = int(span / 0.15) + 1
            steps.append(_t({'kind': 'repeat', 'segment': k, 'position': look_from, 'repeat': {
                'times': {'min': 0, 'max': n + 5},
                'every': None if swing else {'property': 'position', 'by': 0.15},
                'until': {'event': 'opening', 'side': side, 'n': lm['n'],
                          'window': [start + lo, start + hi], 'wall_distance': wall_d,
                          'depth': 0.5, 'distance': start + lm['distance']},
                'iteration': {'lower': 0.15 / MEDIUM, 'safe': 0.15 / MEDIUM,
                              'upper': 0.2 / MEDIUM},
                'body': [{'kind': 'task', 'task': 'look-for-corridor', 'segment': k,
                          'position': look_from, 'head': None,
                          'do': {'op': 'measure_distance'}},
                         {'kind': 'task', 'task': 'correct-course', 'segment': k,
                          'position': look_from, 'head': None,
                          'do': {'op': 'make-steering-correction'}}] if not swing else [
                    # Figure 1.14: roll a little looking to the corridor side, stop, turn
                    # the head to the wall, check it, correct, and turn the head back
                    {'kind': 'transition', 'segment': k, 'head': look_head},
                    {'kind': 'task', 'task': 'look-for-corridor', 'segment': k,
                     'do': {'op': 'measure_distance'}},
                    {'kind': 'transition', 'segment': k, '?drive-speed': MEDIUM},
                    *[{'kind': 'task', 'task': 'look-for-corridor', 'segment': k,
                       'do': [{'op': 'measure_distance'}, {'op': 'wait', 'distance': 0.06}]}
                      for _ in range(10)],
                    {'kind': 'task', 'task': 'stop', 'segment': k, 'do': {'op': 'stop'}},
                    {'kind': 'task', 'task': 'check-wall', 'segment': k,
                     'do': [{'op': 'measure_distance', 'head': head},
                            {'op': 'steering_correction'}]}],
                'contingency': [{'kind': 'task', 'task': 'give-up', 'segment': k,
                                 'do': {'op': 'stop'}}]}}, t + span / MEDIUM))
            t += span / MEDIUM
        elif lm['kind'] == 'far_wall' and s['feedback'] == 'follow_wall' and \
                _stop_distance(route, m) is not None:
            # the goal lies before the far wall: follow the wall, then stop near it (2.15)
            stop_at = _stop_distance(route, m)
            lo, hi = lm['bounds']
            steps.append(_t({'kind': 'repeat', 'segment': k, 'position': start, 'repeat': {
                'times': {'min': 0, 'max': int(s['max_length'] / every) + 5},
                'every': {'property': 'position', 'by': every},
                'until': {'event': 'position', 'at': start + max(lo - stop_at - 1.0, 0.0)},
                'body': _look(head, k, start)}}, t))
            steps.append(_t({'kind': 'transition', 'task': 'look ahead', 'segment': k,
                             'position': start + lo - stop_at - 1.0, 'head': 0.0,
                             '?drive-speed': MEDIUM}, t))
            steps.append(_t({'kind': 'task', 'task': 'stop-near-wall', 'segment': k,
                             'position': start + lo, 'head': 0.0,
                             'do': {'op': 'stop_near_wall', 'distance': stop_at, 'head': 0.0,
                                    'max': start + hi + 0.5, 'check': head,
                                    'every': 1.0}}, t))
            t += s['max_length'] / FAST
            break
        else:
            is_goal = lm['kind'] == 'goal'
            until = {'event': 'goal', 'distance': 0.05} if is_goal else \
                {'event': 'position', 'at': end}
            body = _look(head, k, start)
            steps.append(_t({'kind': 'repeat', 'segment': k, 'position': start, 'repeat': {
                'times': {'min': 0, 'max': int(s['max_length'] / 0.1) + 20},
                'every': {'property': 'position', 'by': 0.1},
                'until': until,
                'body': body}}, t + s['length'] / speed))
            t += s['length'] / speed
    steps.append(_t({'kind': 'task', 'task': 'stop-at-goal',
                     'segment': route['segments'][-1]['index'], 'do': {'op': 'stop'}}, t))
    return {'schema': 'bumpers/schedule/1', 'goal_id': route['goal_id'], 'feasible': True,
            'steps': steps, 'route': summary,
            'finish': {'lower': t, 'upper': t * 1.3 + 5.0}}
