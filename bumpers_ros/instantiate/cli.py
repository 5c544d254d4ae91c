"""``instantiate``: the plans (and the schedule) for a route, without ROS (docs/instantiator.md).

::

    instantiate ROUTE.json                       # a bumpers/route/1 payload (file or -)
    instantiate --map second_left --start start --goal lab --schedule
    instantiate --map hall_132 --start 2,2 --goal end --problem out.yaml --json

Prints each segment's instantiated specification (TSL) and, with ``--schedule``, the
scheduler's table (``--json``: the ``bumpers/plans/1`` payload, with the schedule under
``schedule``). Exit status: 0 done, 1 no plan or infeasible, 2 bad input.
"""

import argparse
import json
from pathlib import Path
import sys
import time
from typing import List, Optional

import yaml

from bumpers_ros import paths
from bumpers_ros.instantiate.emit import InstantiationError
from bumpers_ros.instantiate.instantiator import instantiate, NoPlan, PLANS_SCHEMA
from bumpers_ros.instantiate.library import LibraryError, load_library


def _point(text: str, places) -> tuple:
    if text in places:
        return tuple(places[text][:2])
    try:
        x, y = (float(v) for v in text.split(','))
    except ValueError:
        raise SystemExit(f'error: {text!r} is neither a place of the map nor x,y') from None
    return x, y


def plan_route(map_name: str, start: str, goal: str, robot_file: str) -> dict:
    """Plan a route with the route planner's Python API and return its payload."""
    from bumpers_ros.route import load_settings, RoutePlanner
    from bumpers_ros.world import load_map, load_robot
    m = load_map(paths.map_path(map_name))
    robot = load_robot(paths.config_path(robot_file))
    planner = RoutePlanner(m, robot.radius, robot.d_max,
                           load_settings(paths.config_path('route_planner.yaml')))
    route = planner.plan(_point(start, m.places), _point(goal, m.places))
    return json.loads(json.dumps(route.payload('offline'), default=float))


def main(argv: Optional[List[str]] = None) -> int:
    """Run the command; return the exit status."""
    parser = argparse.ArgumentParser(prog='instantiate', description=__doc__.split('\n')[0])
    parser.add_argument('route', nargs='?', help='bumpers/route/1 JSON file, or - for stdin')
    parser.add_argument('--map', help='plan the route on this map instead (name or path)')
    parser.add_argument('--start', default='', help='place name or x,y (default: robot_start)')
    parser.add_argument('--goal', help='place name or x,y')
    parser.add_argument('--library', default=paths.DEFAULT_PLAN_LIBRARY)
    parser.add_argument('--robot', default=paths.DEFAULT_ROBOT)
    parser.add_argument('--deadline', type=float, default=None, help='s for the whole route')
    parser.add_argument('--schedule', action='store_true', help='also solve the problem')
    parser.add_argument('--problem', help='write the robot problem to this YAML file')
    parser.add_argument('--json', action='store_true', help='print the payload as JSON')
    args = parser.parse_args(argv)
    from bumpers_ros.world import load_robot, RobotConfigError
    try:
        library = load_library(paths.config_path(args.library))
        robot = load_robot(paths.config_path(args.robot))
    except (LibraryError, RobotConfigError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    times = {}
    t0 = time.perf_counter()
    if args.map:
        if not args.goal:
            print('error: --map needs --goal', file=sys.stderr)
            return 2
        from bumpers_ros.route import RouteRefusal
        from bumpers_ros.world import load_map
        start = args.start
        if not start:
            m = load_map(paths.map_path(args.map))
            start = ','.join(str(v) for v in m.robot_start[:2])
        try:
            route = plan_route(args.map, start, args.goal, args.robot)
        except RouteRefusal as exc:
            print(f'error: route refused: {exc}', file=sys.stderr)
            return 1
        times['route'] = time.perf_counter() - t0
    elif args.route:
        try:
            text = sys.stdin.read() if args.route == '-' else Path(args.route).read_text()
            route = json.loads(text)
        except (OSError, ValueError) as exc:
            print(f'error: {args.route}: {exc}', file=sys.stderr)
            return 2
    else:
        print('error: give a route file or --map and --goal', file=sys.stderr)
        return 2
    t1 = time.perf_counter()
    try:
        plans = instantiate(route, library, robot, args.deadline)
    except NoPlan as exc:
        print(f'no plan: {exc}', file=sys.stderr)
        return 1
    except InstantiationError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    times['instantiate'] = time.perf_counter() - t1
    if args.problem:
        Path(args.problem).write_text(yaml.safe_dump(plans.problem, sort_keys=False,
                                                     default_flow_style=None, width=96))
    doc = {'schema': PLANS_SCHEMA, **plans.payload()}
    code = 0
    result = None
    if args.schedule:
        from bumpers_ros.schedule import parse_problem, ProblemError, solve
        t2 = time.perf_counter()
        try:
            result = solve(parse_problem(plans.problem, 'instantiated'))
        except ProblemError as exc:
            print(f'error: the instantiated problem is refused: {exc}', file=sys.stderr)
            return 2
        times['schedule'] = time.perf_counter() - t2
        doc['schedule'] = result.to_json()
        code = 0 if result.feasible else 1
    if args.json:
        print(json.dumps(doc, indent=1))
    else:
        for s in plans.specs:
            print(f'--- segment {s["segment"]}: {s["index"]} / {s["schema"]}')
            print(s['text'])
        if result is not None:
            print(result.table())
            if not result.feasible:
                print(f'infeasible: {result.reason}', file=sys.stderr)
        print(' '.join(f'{k} {v * 1000:.1f} ms' for k, v in times.items()), file=sys.stderr)
    return code


if __name__ == '__main__':
    sys.exit(main())
