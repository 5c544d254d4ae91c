"""Start the Bumpers node suite as child processes (what ``ros2 launch`` does on a ROS install).

``bringup [--map FILE] [--seed N] [--real-time-factor X] [--gui]`` runs every node executable
installed beside it, in pipeline order, with the shared parameters, and stops them all (by PID)
on Ctrl-C, SIGTERM or when one of them dies. The children die with bringup even when it is
killed with SIGKILL (``children.die_with_parent``). Exit status: 0 after Ctrl-C or SIGTERM, a
child's exit code when it ended on its own, 128 + N when signal N ended it (as a shell says).
An unset or empty ROS_AUTOMATIC_DISCOVERY_RANGE is set to LOCALHOST for the children.
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional, Sequence

from bumpers_ros.nodes.children import (describe_exit, die_with_parent, ignore_stop_signals,
                                        stop_signals_held)

# Pipeline order (docs/design.md): the simulator first so /clock exists for the others.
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


def installed_nodes(exe_dir, sim: bool = True) -> List[str]:
    """List the node executables installed in ``exe_dir``, in pipeline order (bringup, launch).

    A node not written yet is not installed and is left out; once every node exists, all of
    them start. ``sim=False`` leaves the simulator out.
    """
    exe_dir = Path(exe_dir)
    return [name for name in NODES if (sim or name != 'simulator')
            and (exe_dir / name).is_file() and os.access(exe_dir / name, os.X_OK)]


def node_commands(args: argparse.Namespace) -> Dict[str, List[str]]:
    """Build the command line of each installed node, with its ``--ros-args`` parameters."""
    exe_dir = Path(args.exe_dir)
    commands = {}
    for name in installed_nodes(exe_dir, sim=not args.no_sim):
        exe = exe_dir / name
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


def exit_status(code: int) -> int:
    """Bringup's exit status for a child that ended with ``code``: 128 + N for signal N."""
    if code < 0:
        return 128 + (-code)
    return code or 1


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    if not os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip():
        # unset or empty: LOCALHOST (an empty value would reach the children as "" and send
        # discovery traffic off the machine)
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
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
            with stop_signals_held():
                procs[name] = subprocess.Popen(cmd, preexec_fn=die_with_parent)
            print(f'bringup: started {name} (pid {procs[name].pid})', flush=True)
        while True:
            for name, proc in procs.items():
                if proc.poll() is not None:
                    print(f'bringup: {name} (pid {proc.pid}) {describe_exit(proc.returncode)};'
                          ' stopping all', file=sys.stderr, flush=True)
                    return exit_status(proc.returncode)
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        # a second Ctrl-C or SIGTERM must not cut the stop short: it would leave children
        ignore_stop_signals()
        stop(procs)
    return code


if __name__ == '__main__':
    sys.exit(main())
