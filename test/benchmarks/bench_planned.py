"""Closed-loop success of the real planning chain over seeds (docs/interpreter.md).

For each map, goal and seed: the route planner's route, the plan instantiator's problem, the
task scheduler's ``solve``, the compiler and the executor on the pure-Python simulator (the
uncertain groups drawn from the seed), as the nodes chain them over DDS. Prints the outcome,
the distance of the true final pose from the true goal and the collisions per seed, and a
summary per route.

Usage: ``make bench BENCH=planned`` or
``.venv/bin/python test/benchmarks/bench_planned.py [--seeds 12] [--routes second_left:lab]``.
"""

import argparse
import math
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT), str(ROOT / 'test')]
ROUTES = ('second_left:lab', 'hall_132:end', 'second_left:hall_end')


def run(map_name: str, goal: str, seed: int, start: str = ''):
    """Plan and drive one goal; return (outcome, reason, m from the true goal, collisions)."""
    from bumpers_ros.instantiate import instantiate, load_library
    from bumpers_ros.interpret import compile_schedule, Executor, RobotLimits
    from bumpers_ros.interpret.robot import run_simulation, SimulationRobot
    from bumpers_ros.paths import config_path
    from bumpers_ros.payload import decode, encode
    from bumpers_ros.schedule import parse_problem, solve
    from bumpers_ros.sim.model import robot_model
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.world.robot import load_robot
    from interpret_fixtures import plan_route
    robot = load_robot(config_path('robot.yaml'))
    model = robot_model(robot)
    from bumpers_ros.world.map import load_map
    path = str(ROOT / 'maps' / f'{map_name}.yaml')
    pose = tuple(load_map(path).resolve_place(start)) if start else None
    m, route = plan_route(path, goal, start=pose)
    route = decode(encode('bumpers/route/1', **route), 'bumpers/route/1')
    plans = instantiate(route, load_library(config_path('plan_library.yaml')), robot)
    result = solve(parse_problem(plans.problem, 'bench'))
    if not result.feasible:
        return 'infeasible', result.reason, math.nan, 0
    prog = compile_schedule(dict(result.to_json(), goal_id=route['goal_id']), route)
    with Simulation(m, model, seed=seed, start=start or None) as sim:
        ex = Executor(prog, m, SimulationRobot(sim), RobotLimits.from_model(model))
        r = run_simulation(sim, ex, timeout=1200)
        g = sim.world.places[goal]
        x, y, _ = r.final_truth
        return r.outcome.outcome, r.outcome.reason, math.hypot(x - g.x, y - g.y), r.collisions


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=12)
    ap.add_argument('--routes', nargs='*', default=list(ROUTES), help='map:goal[:start]')
    args = ap.parse_args(argv)
    for spec in args.routes:
        map_name, goal, start = (spec.split(':') + [''])[:3]
        arrived = near = collided = 0
        t0 = time.time()
        for seed in range(args.seeds):
            outcome, reason, d, bumps = run(map_name, goal, seed, start)
            arrived += outcome == 'arrived'
            near += outcome == 'arrived' and d <= 0.5
            collided += bumps > 0
            print(f'{map_name} -> {goal} seed {seed:2d}: {outcome:11s} {d:5.2f} m '
                  f'collisions {bumps}  {reason}', flush=True)
        print(f'{map_name} -> {goal}: arrived {arrived}/{args.seeds}, within 0.5 m '
              f'{near}/{args.seeds}, collided {collided}/{args.seeds} '
              f'({time.time() - t0:.0f} s)\n', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
