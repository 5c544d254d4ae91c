"""The peers a user would pick instead of our scheduler: PyVRP and OR-Tools' routing solver.

Both get the same section 6.2 instance as one vehicle that starts at the robot's station,
does not return (an open route: every arc into a free sink costs 0), and must visit each
workstation within [0, deadline]; distances and times are integers (``SCALE`` per unit,
rounded up, deadlines rounded down); each runs under a fixed time limit. The tour each
returns is re-checked in real arithmetic by the benchmark.

Rounding up can make a tour that is exactly on time in real numbers (the random path itself:
its last station has no slop) late in integers; so each deadline gets an allowance of
``n + 1`` integer units (``ALLOWANCE_PER_LEG`` per leg; at most ``(n + 1) / SCALE`` of a
distance unit), and the benchmark accepts that much lateness from every solver alike.
"""

from dataclasses import dataclass
import math
import time
from typing import List, Mapping, Optional
import warnings

import numpy as np

SCALE = 10000
ALLOWANCE_PER_LEG = 1


def allowance(n: int) -> float:
    """Lateness (distance units) that integer rounding may hide on a tour of n legs."""
    return ALLOWANCE_PER_LEG * (n + 1) / SCALE


@dataclass
class PeerResult:
    """One peer's answer: its visiting order (None if it found no tour) and CPU seconds."""

    order: Optional[List[str]]
    cpu_time: float


def _matrix(doc: Mapping) -> tuple:
    """Place names (start first) and the scaled, rounded-up distance matrix with a sink."""
    names = list(doc['coordinates'])
    start = doc['start']['place']
    names.remove(start)
    names.insert(0, start)
    xy = np.array([doc['coordinates'][k] for k in names], dtype=float)
    speed = float(doc.get('speed', 1.0))
    dist = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    n = len(names)
    mat = np.zeros((n + 1, n + 1), dtype=np.int64)          # row/column n is the sink
    mat[:n, :n] = np.ceil(dist / speed * SCALE - 1e-9).astype(np.int64)
    mat[n, :n] = 10 ** 9                                     # nothing leaves the sink
    return names, mat


def _deadlines(doc: Mapping, names: List[str]) -> List[int]:
    deadline = {task['place']: float(task['deadline']) for task in doc['tasks']}
    slack = ALLOWANCE_PER_LEG * len(names)          # n + 1 units: one per rounded-up leg
    return [int(math.floor(deadline[name] * SCALE)) + slack for name in names[1:]]


def solve_pyvrp(doc: Mapping, time_limit: float, seed: int = 0) -> PeerResult:
    """Solve with PyVRP 0.14 (iterated local search), stopped by MaxRuntime."""
    import pyvrp
    from pyvrp.stop import MaxRuntime

    names, mat = _matrix(doc)
    n = len(names)
    locations = [pyvrp.Location(int(round(x * SCALE)), int(round(y * SCALE)))
                 for x, y in (doc['coordinates'][k] for k in names)]
    locations.append(pyvrp.Location(0, 0))                   # the sink (distances: matrix)
    clients = [pyvrp.Client(location=k, tw_early=0, tw_late=late, name=names[k])
               for k, late in enumerate(_deadlines(doc, names), start=1)]
    depots = [pyvrp.Depot(location=0, name='start'), pyvrp.Depot(location=n, name='sink')]
    vehicles = [pyvrp.VehicleType(1, start_depot=0, end_depot=1)]
    data = pyvrp.ProblemData(locations, clients, depots, vehicles, [mat], [mat])
    began = time.process_time()
    with warnings.catch_warnings():          # "penalty bound" notes on hard instances
        warnings.simplefilter('ignore')
        result = pyvrp.solve(data, MaxRuntime(time_limit), seed=seed, collect_stats=False,
                             display=False)
    cpu = time.process_time() - began
    best = result.best
    if not best.is_feasible() or not best.routes():
        return PeerResult(None, cpu)
    route = best.routes()[0]
    order = [names[act.idx + 1] for act in route if _is_client(act)]
    return PeerResult(order, cpu)


def _is_client(activity) -> bool:
    flag = activity.is_client
    return flag() if callable(flag) else bool(flag)


def solve_ortools(doc: Mapping, time_limit: float) -> PeerResult:
    """OR-Tools routing with a time dimension: PATH_CHEAPEST_ARC, then guided local search."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    names, mat = _matrix(doc)
    n = len(names)
    manager = pywrapcp.RoutingIndexManager(n + 1, 1, [0], [n])
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitMatrix(mat.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    horizon = int(mat[:n, :n].sum(axis=1).max()) + max(_deadlines(doc, names) + [0])
    routing.AddDimension(transit, horizon, horizon, True, 'time')   # waiting allowed
    dim = routing.GetDimensionOrDie('time')
    for k, late in enumerate(_deadlines(doc, names), start=1):
        dim.CumulVar(manager.NodeToIndex(k)).SetRange(0, late)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = (
        routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC)
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH)
    params.time_limit.FromMilliseconds(int(time_limit * 1000))
    began = time.process_time()
    solution = routing.SolveWithParameters(params)
    cpu = time.process_time() - began
    if solution is None:
        return PeerResult(None, cpu)
    order, index = [], routing.Start(0)
    while not routing.IsEnd(index):
        node = manager.IndexToNode(index)
        if node != 0:
            order.append(names[node])
        index = solution.Value(routing.NextVar(index))
    return PeerResult(order, cpu)


PEERS = {
    'pyvrp': solve_pyvrp,
    'ortools': lambda doc, time_limit, seed=0: solve_ortools(doc, time_limit),
}
