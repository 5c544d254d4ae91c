"""``navigate``: send the robot to a place and watch it get there (the product, issue 11).

``navigate --to PLACE|x,y [--from PLACE|x,y] [--map FILE] [--seed N] [--timeout S]
[--launch] [--real-time-factor X] [--out DIR]`` calls ``/bumpers/navigate`` (the whole
pipeline: route, plans, schedule, program, execution), shows a progress bar from
``/bumpers/status``, prints the result from ``/bumpers/result`` and exits **0 only on
arrived** (1 another outcome, 2 bad arguments, 3 the goal refused, 4 timeout). ``--launch``
starts ``bringup`` (all five nodes) with the map and seed first and stops it at the end.
``--from`` also places a simulated robot there (``/initialpose``) before the goal is sent.
``--out DIR`` writes ``result.json``, ``summary.txt`` and ``run.png`` (the map, the planned
route, the believed path, the true path and the sonar hits) into DIR; the true path comes
from ``/sim/ground_truth``, which only this plotting client reads.
"""

import argparse
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import List, Tuple

MAP_DEFAULT = 'second_left.yaml'


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog='navigate', description=__doc__.splitlines()[0])
    p.add_argument('--to', required=True, help='goal: a place of the map or x,y')
    p.add_argument('--from', dest='start', default='',
                   help="start: a place or x,y (default: the map's robot_start)")
    p.add_argument('--map', default=MAP_DEFAULT, help='map YAML (path or name in maps/)')
    p.add_argument('--seed', type=int, default=0, help='seed of the simulated world (--launch)')
    p.add_argument('--timeout', type=float, default=900.0, help='wall seconds to wait')
    p.add_argument('--launch', action='store_true', help='start bringup first, stop it after')
    p.add_argument('--real-time-factor', type=float, default=20.0,
                   help='simulator speed with --launch')
    p.add_argument('--out', default='', help='folder for result.json, summary.txt, run.png')
    return p.parse_args(argv)


def bar(progress: float, width: int = 30) -> str:
    """Draw a plain terminal progress bar: [#########.........]  45%."""
    p = min(max(progress, 0.0), 1.0)
    n = int(round(p * width))
    return f'[{"#" * n}{"." * (width - n)}] {100 * p:5.1f}%'


def main(argv=None) -> int:
    args = parse_args(argv)
    from bumpers_ros import paths
    from bumpers_ros.nodes.children import die_with_parent, ignore_stop_signals
    from bumpers_ros.world import load_map, MapError
    try:
        m = load_map(paths.map_path(args.map))
        goal = m.resolve_place(args.to)
        start = m.resolve_place(args.start) if args.start else None
    except MapError as exc:
        print(f'navigate: {exc}', file=sys.stderr)
        return 2
    bringup = None
    if args.launch:
        exe = Path(sys.argv[0]).resolve().parent / 'bringup'
        if not exe.exists():
            print(f'navigate: {exe} is missing (build the package first)', file=sys.stderr)
            return 2
        env = dict(os.environ)
        env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        if args.out:
            Path(args.out).expanduser().mkdir(parents=True, exist_ok=True)
            log = open(Path(args.out).expanduser() / 'bringup.log', 'w')
        else:
            log = open(os.devnull, 'w')
        bringup = subprocess.Popen([str(exe), '--map', str(args.map), '--seed', str(args.seed),
                                    '--real-time-factor', repr(args.real_time_factor)],
                                   stdout=log, stderr=subprocess.STDOUT, env=env,
                                   start_new_session=True, preexec_fn=die_with_parent)
    try:
        return _navigate(args, m, goal, start)
    finally:
        if bringup is not None and bringup.poll() is None:
            # a second Ctrl-C must not leave bringup and its nodes running: it is in its own
            # session, so the terminal's Ctrl-C reaches only us
            ignore_stop_signals()
            bringup.send_signal(signal.SIGINT)
            try:
                bringup.wait(15)
            except subprocess.TimeoutExpired:
                bringup.kill()
                bringup.wait()


def _navigate(args, m, goal, start) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import Odometry
    from nav_msgs.srv import GetPlan
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray
    from bumpers_ros.nodes.common import LATCHED, SENSOR_QOS, set_yaw
    from bumpers_ros.payload import decode, PayloadError

    rclpy.init()
    node = Node('navigate')
    state = {'route': None, 'known_routes': set(), 'status': None, 'result': None,
             'events': []}
    truth: List[Tuple[float, float]] = []
    belief: List[Tuple[float, float]] = []
    hits: List[Tuple[float, float]] = []
    traced: List[Tuple[float, float]] = []     # the interpreter's believed path (markers)

    def on_markers(msg):
        for mk in msg.markers:
            if mk.ns == 'sonar_hits':
                hits[:] = [(p.x, p.y) for p in mk.points]
            elif mk.ns == 'believed_path' and state['route']:
                traced[:] = [(p.x, p.y) for p in mk.points]

    def on_route(msg):
        try:
            doc = decode(msg.data, 'bumpers/route/1', ('goal_id',))
        except PayloadError:
            return
        if state['route'] is None and doc['goal_id'] not in state['known_routes'] and \
                state.get('asked'):
            state['route'] = doc
        elif not state.get('asked'):
            state['known_routes'].add(doc['goal_id'])

    def on_status(msg):
        try:
            doc = decode(msg.data, 'bumpers/status/1', ('goal_id',))
        except PayloadError:
            return
        if state['route'] and doc['goal_id'] == state['route']['goal_id']:
            state['status'] = doc
            if 'clock0' not in state and isinstance(doc.get('stamp'), (int, float)):
                state['clock0'] = (time.monotonic(), float(doc['stamp']))
            b = doc.get('belief') or {}
            if 'x' in b:
                belief.append((float(b['x']), float(b['y'])))

    def on_result(msg):
        try:
            doc = decode(msg.data, 'bumpers/result/1', ('goal_id', 'outcome'))
        except PayloadError:
            return
        if state['route'] and doc['goal_id'] == state['route']['goal_id']:
            state['result'] = doc
            state['clock1'] = (time.monotonic(), doc.get('stamp'))

    def on_event(msg):
        try:
            doc = decode(msg.data, 'bumpers/event/1')
        except PayloadError:
            return
        if doc.get('level') in ('warn', 'error'):
            state['events'].append(doc)

    def on_truth(msg):
        p = msg.pose.pose.position
        if not truth or math.hypot(truth[-1][0] - p.x, truth[-1][1] - p.y) > 0.05:
            truth.append((p.x, p.y))

    node.create_subscription(String, '/bumpers/route', on_route, LATCHED)
    node.create_subscription(String, '/bumpers/status', on_status, 10)
    node.create_subscription(String, '/bumpers/result', on_result, LATCHED)
    node.create_subscription(String, '/bumpers/events', on_event, 50)
    if args.out:
        node.create_subscription(Odometry, '/sim/ground_truth', on_truth, SENSOR_QOS)
        node.create_subscription(MarkerArray, '/robot_interpreter/sonar', on_markers, 10)
    client = node.create_client(GetPlan, '/bumpers/navigate')
    deadline = time.monotonic() + args.timeout
    code = 4
    try:
        service_deadline = min(deadline, time.monotonic() + 120.0)
        while not client.wait_for_service(timeout_sec=1.0):
            if time.monotonic() > service_deadline:
                print('navigate: /bumpers/navigate is not available (is bringup running? '
                      'try --launch)', file=sys.stderr)
                return 4
        t_spin = time.monotonic() + 1.0
        while time.monotonic() < t_spin:         # take the latched route in first
            rclpy.spin_once(node, timeout_sec=0.1)
        if start is not None:
            # a simulated robot is placed at --from first (the simulator's /initialpose)
            place = node.create_publisher(PoseWithCovarianceStamped, '/initialpose', 10)
            msg = PoseWithCovarianceStamped()
            msg.header.frame_id = 'map'
            msg.pose.pose.position.x, msg.pose.pose.position.y = start.x, start.y
            set_yaw(msg.pose.pose.orientation, start.yaw)
            t_place = time.monotonic() + 2.0
            while place.get_subscription_count() == 0 and time.monotonic() < t_place:
                rclpy.spin_once(node, timeout_sec=0.1)
            place.publish(msg)
            rclpy.spin_once(node, timeout_sec=0.3)
        req = GetPlan.Request()
        if start is not None:
            req.start.header.frame_id = 'map'
            req.start.pose.position.x, req.start.pose.position.y = start.x, start.y
            set_yaw(req.start.pose.orientation, start.yaw)
        req.goal.header.frame_id = 'map'
        req.goal.pose.position.x, req.goal.pose.position.y = goal.x, goal.y
        set_yaw(req.goal.pose.orientation, goal.yaw)
        state['asked'] = True
        future = client.call_async(req)
        rclpy.spin_until_future_complete(node, future, timeout_sec=60.0)
        if not future.done() or not future.result().plan.poses:
            why = '; '.join(e.get('message', '') for e in state['events'][-3:])
            print(f'navigate: the goal was refused{": " + why if why else ""}',
                  file=sys.stderr)
            return 3
        t0 = time.monotonic()
        tty = sys.stderr.isatty()
        last_line = 0.0
        while time.monotonic() < deadline and state['result'] is None:
            rclpy.spin_once(node, timeout_sec=0.1)
            st = state['status']
            if st and (tty or time.monotonic() - last_line > 5.0):
                last_line = time.monotonic()
                eta = (st.get('eta') or {}).get('safe')
                line = (f'{bar(float(st.get("progress", 0.0)))} segment {st.get("segment")} '
                        f'{float(st.get("position", 0.0)):6.2f} m  '
                        f'sim {float(st.get("time", 0)):6.1f} s'
                        + (f'  eta {eta:5.0f} s' if isinstance(eta, (int, float)) else '')
                        + f'  {(st.get("instruction") or {}).get("text", "")[:32]}')
                print(('\r' + line) if tty else line, end='' if tty else '\n',
                      file=sys.stderr, flush=True)
        if tty:
            print(file=sys.stderr)
        res = state['result']
        if res is None:
            print(f'navigate: no result within {args.timeout:g} s', file=sys.stderr)
            return 4
        b = res.get('belief') or {}
        print(f'{res["outcome"]}: {res.get("reason", "")}')
        print(f'time {float(res.get("time") or 0):.1f} s (sim), distance '
              f'{float(res.get("distance") or 0):.2f} m (encoder), wall '
              f'{time.monotonic() - t0:.1f} s'
              + (f', belief ({b["x"]:.2f}, {b["y"]:.2f})' if 'x' in b else ''))
        code = 0 if res['outcome'] == 'arrived' else 1
        if args.out:
            wall = time.monotonic() - t0
            t_end = time.monotonic() + 1.0     # the last markers; the truth after the coast
            while time.monotonic() < t_end:
                rclpy.spin_once(node, timeout_sec=0.1)
            # the markers' path has a point every 5 cm; the statuses come at 4 Hz of wall time
            _write_out(args, m, goal, start, res, truth, traced or belief, hits,
                       {'goal_id': res['goal_id'], 'wall_s': round(wall, 2),
                        'route_length_m': state['route'].get('length'),
                        'sim_rtf': _achieved_rtf(state.get('clock0'), state.get('clock1'))})
        return code
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _achieved_rtf(first, last):
    """Sim seconds per wall second between two (monotonic, sim stamp) pairs; None if unknown."""
    if not first or not last or not isinstance(last[1], (int, float)):
        return None
    wall, sim = last[0] - first[0], float(last[1]) - first[1]
    return round(sim / wall, 2) if wall > 0.5 and sim > 0 else None


def _write_out(args, m, goal, start, res, truth, belief, hits, run=None) -> None:
    """result.json, summary.txt and run.png (the route renderer) into --out."""
    out = Path(args.out).expanduser()
    out.mkdir(parents=True, exist_ok=True)
    err = math.hypot(truth[-1][0] - goal.x, truth[-1][1] - goal.y) if truth else None
    summary = {'map': m.name, 'goal': args.to, 'seed': args.seed, 'outcome': res['outcome'],
               'reason': res.get('reason'), 'time_s': res.get('time'),
               'distance_m': res.get('distance'), 'final_error_m': err,
               'final_pose': [round(v, 4) for v in truth[-1]] if truth else None,
               **(run or {}),
               'note': ('final error: the true pose against the nominal goal (the '
                        "map's uncertain groups move the real one); sim_rtf: sim seconds "
                        'per wall second from the first status to the result')}
    (out / 'result.json').write_text(json.dumps({'result': res, 'summary': summary}, indent=1))
    (out / 'summary.txt').write_text('\n'.join(f'{k}: {v}' for k, v in summary.items()) + '\n')
    try:
        from bumpers_ros.route.render import planner_for, render_map
        planner = planner_for(m)
        s = start or m.robot_start
        route = planner.plan((s.x, s.y), (goal.x, goal.y))
        render_map(planner, out / 'run.png', route=route,
                   paths={'believed': belief, 'true': truth}, hits=hits,
                   title=f'{m.name}: {res["outcome"]} ({args.to}, seed {args.seed})')
    except Exception as exc:        # the picture is a bonus: the run's result stands
        (out / 'summary.txt').open('a').write(f'png: not drawn ({exc!r})\n')


if __name__ == '__main__':
    sys.exit(main())
