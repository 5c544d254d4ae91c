"""Plan variables (seed 1.4, 2.6.1, 2.7.3): what a schema's parameters are set to for a segment.

Computed from one ``bumpers/route/1`` segment, its place along the route and the robot file:
observation side and direction, optimal distance, d-max, observation spacings from drift,
width and sensor range (2.6.1, Figure 2.13), length bounds, the expected openings and doors
with their bounds, the gaps of the followed wall (where a wall check is not drift) and the
deadline. Positions are metres along the route from its start.
"""

import math
from typing import Any, Dict, List, Mapping, Optional, Sequence

from bumpers_ros.sim.tricycle import wrap
from bumpers_ros.world.robot import RobotConfig

SIDE_SIGN = {'left': 1.0, 'right': -1.0}
UNBOUNDED = 1e6             # m: the drift budget before the route's is known


def robot_figures(robot: RobotConfig) -> Dict[str, Any]:
    """Return the robot numbers plans use (SI): D_max, R, speeds, drift bounds, head, ping."""
    speeds = {k: float(robot.drive.speeds.get(k)) for k in ('slow', 'medium', 'fast')}
    drift = robot.get('drift')
    bound = drift.bound if drift is not None else None
    drift_bound = {k: float(bound.get(k)) if bound is not None else 0.2
                   for k in ('slow', 'medium', 'fast')}
    head = robot.get('head')
    sonar = robot.sonar
    return {
        'd_max': robot.d_max, 'radius': robot.radius, 'speeds': speeds,
        'drift': drift_bound,
        'head_rate': math.radians(float(head.get('rate_deg', 18.0))) if head else
        math.radians(18.0),
        'ping_time': float(sonar.get('ping_time', 0.1)),
        'half_angle': math.radians(float(sonar.half_angle_deg)),
    }


def segment_starts(segments: Sequence[Mapping]) -> List[Dict[str, float]]:
    """Return each segment's start along the route: nominal, min and max (sums of lengths)."""
    out, nom, lo, hi = [], 0.0, 0.0, 0.0
    for s in segments:
        out.append({'nominal': nom, 'min': lo, 'max': hi})
        nom += float(s['length'])
        lo += float(s.get('min_length', s['length']))
        hi += float(s.get('max_length', s['length']))
    return out


def _window(o: Mapping, start: float) -> List[float]:
    """Return the route positions within which an opening's near edge may come (its bounds)."""
    centre = float(o['distance'])
    lo_c, hi_c = (float(b) for b in o.get('bounds', (centre, centre)))
    half = float(o.get('width', 0.0)) / 2.0
    return [round(start + lo_c - half, 4), round(start + hi_c + half, 4)]


def first_look(expected: Sequence[Mapping], lead: float) -> Optional[float]:
    """Return where the looks for the last expected opening start (2.6.1, 5.4).

    At the earliest opening that must be seen, and at every one from there on: the last
    one, and going back each one before it whose window ends less than ``2 lead`` before the
    next one's (the looks cannot tell the two apart). An opening well before is counted by
    position instead (the executor counts an opening passed once the route is past its
    bounds), and the robot drives up to the looks with wall checks alone. Looks that skip
    openings start ``lead`` before the window, for the belief's error along the way.
    """
    if not expected:
        return None
    k = len(expected) - 1
    while k > 0 and expected[k - 1]['window'][1] + lead > expected[k]['window'][0] - lead:
        k -= 1
    if k == 0:
        return expected[0]['window'][0]
    return expected[k]['window'][0] - lead


def _across(wall: Mapping, point: Sequence[float]) -> Optional[float]:
    """Return the distance of a point from the followed wall's line (None without geometry)."""
    g = wall.get('geometry')
    if not g or len(g) < 2:
        return None
    (x1, y1), (x2, y2) = g[0], g[1]
    n = math.hypot(x2 - x1, y2 - y1)
    if n < 1e-9:
        return None
    return abs((x2 - x1) * (float(point[1]) - y1) - (y2 - y1) * (float(point[0]) - x1)) / n


def _gaps(openings: Sequence[Mapping], start: float, margin: float) -> List[List[float]]:
    """Return [from, to] route positions of the openings in a wall, widened by their bounds."""
    gaps = []
    for o in openings:
        centre = float(o['distance'])
        lo_c, hi_c = (float(b) for b in o.get('bounds', (centre, centre)))
        half = (float(o['end']) - float(o['start'])) / 2.0
        gaps.append([round(start + lo_c - half - margin, 4),
                     round(start + hi_c + half + margin, 4)])
    return gaps


def footprint_width(opening: Mapping, wall: Mapping, wall_distance: float, look_wall: float,
                    depth: float, half_angle: float) -> float:
    """Return the stretch over which a look abeam reads an opening open (1.2.4, 2.2.2).

    A reading is the nearest return in the cone, so a look reads more than the opening
    event's ``wall_distance + depth`` only while the whole cone passes the gap out to that
    range: the opening's width less the cone's footprint there, 2 (d + depth) tan(phi), d the
    distance across to the wall the opening is in. Looks further apart than this can miss it.
    """
    across = _across(wall, opening['centre']) if 'centre' in opening else None
    d = across - wall_distance if across is not None and across > wall_distance else look_wall
    return float(opening['width']) - 2.0 * (d + depth) * math.tan(half_angle)


def scan_spacing(d_max: float, lateral: float) -> float:
    """Return S_max = D_max sin(theta2) of Figure 2.13 for a landmark ``lateral`` m off the path.

    theta2 is the angle between the perpendicular to the path and the sight line when the
    landmark comes within D_max: sin(theta2) = sqrt(1 - (lateral / D_max)^2), so a landmark
    on the path gives S_max = D_max, as the seed says.
    """
    ratio = min(1.0, abs(lateral) / d_max)
    return d_max * math.sqrt(1.0 - ratio * ratio)


def plan_variables(route: Mapping, i: int, robot: Mapping[str, Any],
                   settings: Mapping[str, Any], deadline: Optional[float] = None,
                   start_at: Optional[float] = None,
                   drift_budget: Optional[float] = None) -> Dict[str, Any]:
    """Return the plan variables of segment ``i`` of a ``bumpers/route/1`` payload.

    ``start_at`` (m) plans the segment from there instead of its nominal start: after a
    loop ended by a run-time event the scheduler's position is the latest the event may
    come (its window's end), and every position of the segment moves with it.
    ``drift_budget`` (m) is the route's shared drift budget once known (instantiate's second
    pass), so looks can be aligned with the wall checks the scheduler will place.
    """
    segs = route['segments']
    seg = segs[i]
    starts = segment_starts(segs)
    start = starts[i]['nominal'] if start_at is None else max(start_at, starts[i]['nominal'])
    d_max = robot['d_max']
    wall = seg.get('wall') or {}
    side = wall.get('side', 'right')
    sign = SIDE_SIGN.get(side, -1.0)
    wall_distance = float(wall.get('distance', seg.get('width', 1.0) / 2.0))
    width = float(seg.get('width', 2.0 * wall_distance))
    lm = dict(seg.get('landmark') or {})
    lm_kind = lm.get('kind', 'goal')
    lm_side = lm.get('side', side)
    lm_sign = SIDE_SIGN.get(lm_side, sign)
    lm_bounds = [float(b) for b in lm.get('bounds', (lm.get('distance', seg['length']),) * 2)]
    openings = seg.get('openings') or {'left': [], 'right': []}
    drift = robot['drift']
    drift_rate = drift[settings['drift_speed']]
    # Wall-check spacing (2.6.1): the drift between checks must keep the robot within half
    # the optimal distance (a quarter of the width in a hallway, 2.7.10), inside sonar range
    # and clear of the wall (R); at the bound of the fastest speed.
    allowed = min(wall_distance / 2.0, max(d_max * math.cos(math.pi / 4) - wall_distance, 0.0),
                  max(wall_distance - robot['radius'], 0.0))
    wall_drift = max(allowed, settings['min_spacing'] * drift_rate)
    # the gaps the robot counts on its way to the landmark: every opening, doors too (the
    # sonar cannot tell a door from an opening), so a door landmark is opening_n-th of them
    expected = [dict(o) for o in (lm.get('openings') or lm.get('doors') or [])]
    if lm_kind in ('opening', 'door') and not expected:
        expected = [dict(lm)]
    count_n = int(lm.get('opening_n', lm.get('n', 0)) or 0) if lm_kind == 'door' else \
        int(lm.get('n', 0) or 0)
    if lm_kind == 'door' and count_n and len(expected) > count_n:
        expected = expected[:count_n]
    for o in expected:
        o['window'] = _window(o, start)
    last = expected[-1] if expected else {}
    if lm_kind == 'opening' and (last.get('door') or last.get('kind') == 'door'):
        lm_kind = 'door'                # the n-th opening is a door (route.md `door`)
    nxt = segs[i + 1] if i + 1 < len(segs) else None
    exit_yaw = float(seg['exit']['yaw'])
    turn_yaw = float(nxt['exit']['yaw']) if nxt else exit_yaw
    if lm_kind == 'opening':
        turn_yaw = wrap(float(seg['entry']['yaw']) + lm_sign * math.pi / 2.0)
    turn_angle = wrap(turn_yaw - float(seg['entry']['yaw']))
    gaps = _gaps(openings.get(side, []), start, settings['gap_margin'])
    if lm_kind == 'opening' and lm_side == side:
        gaps += _gaps([o for o in expected if o.get('n') == lm.get('n')], start,
                      settings['gap_margin'])
    doors = [o for o in openings.get(lm_side, []) + expected
             if o.get('door') or o.get('kind') == 'door']
    lateral = float(lm.get('range', wall_distance))
    target = expected[-1] if expected else None
    # the wall on the look side: where the opening's centre lies, across from the followed one
    across = _across(wall, target['centre']) if target and 'centre' in target else None
    look_wall = across - wall_distance if across is not None and across > wall_distance \
        else width
    depth = float(settings.get('opening_depth', 0.5))
    look_spacing = max(settings['min_spacing'], min(
        [footprint_width(o, wall, wall_distance, look_wall, depth, robot['half_angle'])
         for o in expected] or [float(lm.get('width', d_max))]) - settings['look_margin'])
    # the wall checks may read the wall across, where the looks go (no head swing between
    # them), if the cone meets none of its gaps for long: gap width + the cone's footprint
    across_gap = max([float(o.get('width', 0.0)) for o in expected] or [0.0]) + \
        2.0 * look_wall * math.tan(robot['half_angle'])
    check_across = lm_kind in ('opening', 'door') and lm_side != side and \
        across_gap <= settings['across_gap_max']
    # looks abeam of the checks' wall ride along with them at no cost: they count every
    # opening; looks across from the checks cost two head swings each: only where needed
    looks_from = expected[0]['window'][0] if expected and check_across else \
        first_look(expected, settings['look_lead'])
    bearing = math.asin(min(1.0, lateral / d_max))      # Figure 2.13: first sight at D_max
    scan_sign = lm_sign if lm_kind in ('opening', 'door', 'corner') else sign
    a, b = seg['entry'], seg['exit']
    course_distance = math.hypot(b['x'] - a['x'], b['y'] - a['y'])
    course_yaw = (math.atan2(b['y'] - a['y'], b['x'] - a['x']) if course_distance > 1e-6
                  else float(a['yaw']))
    lo_total = sum(float(x.get('min_length', x['length'])) for x in segs)
    hi_total = sum(float(x.get('max_length', x['length'])) for x in segs)
    total = float(route.get('length', starts[-1]['nominal'] + float(segs[-1]['length'])))
    if deadline is None:
        deadline = settings['deadline_factor'] * total / robot['speeds']['slow']
    ahead = lm_bounds
    hi_len = float(seg.get('max_length', seg['length']))
    return {
        'segment': int(seg['index']),
        'region': {
            'type': seg['type'], 'feedback': seg['feedback'], 'width': width,
            'min_width': float(seg.get('min_width', width)), 'length': float(seg['length']),
            'min_length': float(seg.get('min_length', seg['length'])),
            'max_length': float(seg.get('max_length', seg['length'])),
            'wall_distance': wall_distance, 'start': start,
        },
        'feedback': seg['feedback'], 'region_type': seg['type'],
        'side': side, 'side_sign': sign, 'wall': wall.get('id', ''),
        'obs_dir': 0.0 if lm_kind in ('far_wall', 'corner') else lm_sign * math.pi / 2.0,
        'wall_angle': sign * math.pi / 4.0,        # 45 deg forward of the wall (Figure 2.12)
        'wall_abeam': sign * math.pi / 2.0,        # straight at the wall (Figure 1.14)
        'look_angle': lm_sign * math.pi / 2.0,
        'optimal_dist': wall_distance, 'd_max': d_max, 'radius': robot['radius'],
        'start': start, 'nominal_start': starts[i]['nominal'],
        'start_min': starts[i]['min'], 'start_max': starts[i]['max'],
        'length': float(seg['length']),
        'min_length': float(seg.get('min_length', seg['length'])),
        'max_length': float(seg.get('max_length', seg['length'])),
        'end': start + float(seg['length']),
        'drift': dict(drift), 'wall_drift': wall_drift,
        'wall_spacing': max(settings['min_spacing'], wall_drift / drift_rate),
        'look_spacing': look_spacing,
        'scan_spacing': max(settings['min_spacing'], scan_spacing(d_max, lateral)),
        'scan_step': math.radians(settings['scan_step_deg']),
        'landmark': lm, 'landmark_kind': lm_kind, 'landmark_side': lm_side,
        'landmark_n': count_n,
        'door_n': int(lm.get('n', 0) or 0) if lm_kind == 'door' else 0,
        'landmark_at': start + float(lm.get('distance', seg['length'])),
        'landmark_window': [start + ahead[0], start + ahead[1]],
        'expected': expected, 'doors': doors, 'gaps': gaps,
        'opening_depth': depth,
        'openings_left': list(openings.get('left', [])),
        'openings_right': list(openings.get('right', [])),
        'turn_angle': turn_angle, 'turn_yaw': turn_yaw,
        'entry_yaw': float(seg['entry']['yaw']), 'exit_yaw': exit_yaw,
        'is_last': nxt is None,
        'next_feedback': nxt['feedback'] if nxt else '',
        'next_segment': int(nxt['index']) if nxt else int(seg['index']),
        # the goal along the route, from this segment's (planned) start: nominal and bounds
        'goal': {'x': float(route['goal'][0]), 'y': float(route['goal'][1]),
                 'at': start + total - starts[i]['nominal'],
                 'window': [start + lo_total - starts[i]['min'],
                            start + hi_total - starts[i]['max']]},
        'robot': {'d_max': d_max, 'radius': robot['radius'], 'speeds': dict(robot['speeds']),
                  'drift': dict(drift)},
        'opening_window': target['window'] if target else [start, start + hi_len],
        'first_look': looks_from if looks_from is not None else start,
        'look_wall_distance': look_wall,
        'across_gap': across_gap, 'check_across': check_across,
        'course_yaw': course_yaw, 'course_distance': course_distance,
        'scan_from': scan_sign * bearing,
        'scan_to': scan_sign * math.pi / 2.0,
        'route_length': total,
        'stop_band': settings['stop_band'], 'goal_tolerance': settings['goal_tolerance'],
        'ping_time': robot['ping_time'], 'head_rate': robot['head_rate'],
        'dl': float(deadline),
        'drift_budget': UNBOUNDED if drift_budget is None else float(drift_budget),
    }
