"""Start the Bumpers node suite as child processes (what ``ros2 launch`` does on a ROS install).

``bringup [--map FILE] [--seed N] [--real-time-factor X] [--gui]`` runs every node executable
installed beside it, in pipeline order, with the shared parameters, and stops them all (by PID)
on Ctrl-C, SIGTERM or when one of them dies.
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional, Sequence

# Pipeline order (DESIGN.md section 1): the simulator first so /clock exists for the others.
NODES = ('simulator', 'route_planner', 'plan_instantiator', 'task_scheduler',
         'robot_interpreter')


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='bringup', description=__doc__.splitlines()[0])
    parser.add_argument('--map', default='second_left.yaml', help='map YAML (path or name)')
    parser.add_argument('--seed', type=int, default=0, help='seed for every random draw')
    parser.add_argument('--real-time-factor', type=float, default=1.0,
                        help='simulated seconds per wall-clock second')
    parser.add_argument('--gui', action='store_true', help='PyBullet GUI instead of DIRECT')
    parser.add_argument('--no-sim', action='store_true',
                        help='do not start the simulator (a real robot or another sim drives)')
    parser.add_argument('--exe-dir', default=str(Path(sys.argv[0]).resolve().parent),
                        help=argparse.SUPPRESS)
    return parser.parse_args(argv)


def node_commands(args: argparse.Namespace) -> Dict[str, List[str]]:
    """Build the command line of each installed node, with its ``--ros-args`` parameters."""
    exe_dir = Path(args.exe_dir)
    commands = {}
    for name in NODES:
        if name == 'simulator' and args.no_sim:
            continue
        exe = exe_dir / name
        if not exe.is_file():
            continue
        params = {'map': args.map, 'seed': str(args.seed)}
        if name == 'simulator':
            params['real_time_factor'] = repr(float(args.real_time_factor))
            params['gui'] = 'true' if args.gui else 'false'
        elif not args.no_sim:
            params['use_sim_time'] = 'true'
        cmd = [str(exe), '--ros-args']
        for key, value in params.items():
            cmd += ['-p', f'{key}:={value}']
        commands[name] = cmd
    return commands


def stop(procs: Dict[str, subprocess.Popen], timeout: float = 5.0) -> None:
    """SIGINT every child, then SIGKILL what is still running after ``timeout``."""
    for proc in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for proc in procs.values():
        try:
            proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    commands = node_commands(args)
    if not commands:
        print(f'bringup: no node executables found in {args.exe_dir}', file=sys.stderr)
        return 2
    procs: Dict[str, subprocess.Popen] = {}

    def on_term(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    code = 0
    try:
        for name, cmd in commands.items():
            procs[name] = subprocess.Popen(cmd)
            print(f'bringup: started {name} (pid {procs[name].pid})', flush=True)
        while True:
            for name, proc in procs.items():
                if proc.poll() is not None:
                    print(f'bringup: {name} exited with code {proc.returncode}; stopping all',
                          file=sys.stderr, flush=True)
                    return proc.returncode or 1
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        stop(procs)
    return code


if __name__ == '__main__':
    sys.exit(main())
