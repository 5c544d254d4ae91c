"""Issue 7 figures: service bursts, scheduler liveness during a 2000-task solve, memory.

``make bench BENCH=hardening`` (or ``python test/benchmarks/bench_hardening.py [--n 2000]``)
with an installed tree (``BUMPERS_INSTALL`` picks another one). Prints, for ``/sim/reset`` and
``/route_planner/plan_route``: 4 clients x 50 parallel requests, how many were answered and
the latency distribution, with the clients' default QoS (depth 10) and with deep client
queues; for the task scheduler: a workstation problem of ``--n`` tasks, then five small ones
and a parameter read every 0.5 s while it solves: their latencies, and the node's (and its
solver process's) resident memory before, at the peak and after.
"""

import argparse
import json
import os
from pathlib import Path
import statistics
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

from ros_harness import NodeProcesses, RosClient  # noqa: E402, I100


def rss_mb(pid: int) -> float:
    """Resident memory of a process and its children (MB)."""
    total = 0
    pids = [pid]
    try:
        for child in Path(f'/proc/{pid}/task/{pid}/children').read_text().split():
            pids.append(int(child))
    except OSError:
        pass
    for p in pids:
        try:
            for line in Path(f'/proc/{p}/status').read_text().splitlines():
                if line.startswith('VmRSS:'):
                    total += int(line.split()[1])
        except OSError:
            pass
    return total / 1024.0


def burst(ros, srv_type, name, request, deep: bool, clients=4, each=50, timeout=30.0):
    """Fire clients x each requests; (answered, sorted latencies in s)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    kwargs = {'qos_profile': QoSProfile(depth=clients * each,
                                        reliability=ReliabilityPolicy.RELIABLE)} if deep else {}
    made = [ros.node.create_client(srv_type, name, **kwargs) for _ in range(clients)]
    ros.wait_for(lambda: all(c.service_is_ready() for c in made), 20)
    sent, futures, done = time.monotonic(), [], {}
    for _ in range(each):
        for c in made:
            futures.append(c.call_async(request))

    def check():
        for k, f in enumerate(futures):
            if k not in done and f.done():
                done[k] = time.monotonic() - sent
        return len(done) == len(futures)
    ros.wait_for(check, timeout)
    for c in made:
        ros.node.destroy_client(c)
    return len(done), sorted(done.values())


def pct(values, q):
    """Return the q-quantile of sorted values (nan if empty)."""
    if not values:
        return float('nan')
    return values[min(len(values) - 1, int(q * len(values)))]


def bench_bursts(ros, nodes):
    """Burst answers and latencies of the simulator and route planner services."""
    from nav_msgs.srv import GetPlan
    from std_srvs.srv import Trigger
    req = GetPlan.Request()
    for pose, (x, y) in ((req.start, (1.0, 1.0)), (req.goal, (24.75, 9.0))):
        pose.header.frame_id = 'map'
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
    cases = (('simulator', '/sim/reset', Trigger, Trigger.Request()),
             ('route_planner', '/route_planner/plan_route', GetPlan, req))
    print(f'{"service":28} {"clients":8} {"answered":>8} {"p50 ms":>8} {"p95 ms":>8} '
          f'{"max ms":>8}')
    for exe, name, srv, request in cases:
        proc = nodes.start(exe, map='second_left.yaml')
        for deep in (False, True):
            n, lat = burst(ros, srv, name, request, deep)
            print(f'{name:28} {"deep" if deep else "default":8} {n:>5}/200 '
                  f'{pct(lat, .5) * 1e3:8.1f} {pct(lat, .95) * 1e3:8.1f} '
                  f'{(lat[-1] if lat else float("nan")) * 1e3:8.1f}', flush=True)
        nodes.stop_all()
        del proc


def bench_scheduler(ros, nodes, n: int, seconds: float):
    """Liveness and memory of the task scheduler while it solves a large problem."""
    from rcl_interfaces.srv import GetParameters
    from std_msgs.msg import String
    from bumpers_ros.schedule.generate import random_workstations, strip_meta
    proc = nodes.start('task_scheduler')
    solutions = ros.collect(String, '/task_scheduler/solution')
    pub = ros.publisher(String, '/task_scheduler/problem')
    ros.wait_for(lambda: pub.get_subscription_count() > 0, 20)
    ros.spin_for(1.0)
    before = rss_mb(proc.pid)
    big = json.dumps(strip_meta(random_workstations(n, 1)))
    small = {'domain': 'places', 'start': {'place': 'a'},
             'coordinates': {'a': [0, 0], 'b': [3, 4]}, 'tasks': [{'name': 'b'}]}
    t0 = time.monotonic()
    pub.publish(String(data=big))
    ros.spin_for(0.2)
    for k in range(5):
        pub.publish(String(data=json.dumps({**small, 'name': f'small-{k}'})))
    client = ros.node.create_client(GetParameters, '/task_scheduler/get_parameters')
    param_lat, peak, got_small = [], before, {}
    end = t0 + seconds
    while time.monotonic() < end:
        sent = time.monotonic()
        fut = client.call_async(GetParameters.Request(names=['improve']))
        ok = ros.wait_for(fut.done, 5.0)
        param_lat.append(time.monotonic() - sent if ok else float('inf'))
        peak = max(peak, rss_mb(proc.pid))
        for m in solutions:
            name = json.loads(m.data).get('name')
            if name and name.startswith('small') and name not in got_small:
                got_small[name] = time.monotonic() - t0
        if len(got_small) == 5 and len(solutions) >= 6:      # the large one is done too
            break
        ros.spin_for(0.5)
    big_done = [json.loads(m.data) for m in solutions
                if 'small' not in str(json.loads(m.data).get('name'))]
    finite = sorted(v for v in param_lat if v != float('inf'))
    print(f'\ntask_scheduler, {n}-workstation problem then 5 small ones, '
          f'{time.monotonic() - t0:.1f} s observed')
    print(f'  parameter reads: {len(finite)}/{len(param_lat)} answered within 5 s, '
          f'median {statistics.median(finite) * 1e3 if finite else float("nan"):.1f} ms, '
          f'max {finite[-1] * 1e3 if finite else float("nan"):.1f} ms')
    print(f'  small problems answered: {len(got_small)}/5, at '
          + ', '.join(f'{v:.1f}' for v in sorted(got_small.values())) + ' s')
    print(f'  large problem answered: {bool(big_done)}'
          + (f' (solve_time {big_done[0].get("solve_time")} s)' if big_done else ''))
    ros.spin_for(2.0)
    print(f'  resident memory MB (node + solver process): before {before:.0f}, '
          f'peak {peak:.0f}, after {rss_mb(proc.pid):.0f}')
    nodes.stop_all()


def main() -> int:
    """Run the benchmarks and print their tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--n', type=int, default=2000, help='tasks of the large problem')
    parser.add_argument('--seconds', type=float, default=90.0, help='watch the solve so long')
    parser.add_argument('--skip-bursts', action='store_true')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(10 + os.getpid() % 90))
    import rclpy
    rclpy.init()
    nodes, ros = NodeProcesses(), None
    try:
        ros = RosClient('bench_hardening')
        if not args.skip_bursts:
            bench_bursts(ros, nodes)
        bench_scheduler(ros, nodes, args.n, args.seconds)
    finally:
        nodes.stop_all()
        if ros is not None:
            ros.close()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
