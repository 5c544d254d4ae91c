#!/usr/bin/env python3
"""Print a map's region typing as ASCII art: a quick look at 0F/1F/2F/3F (seed section 2.3).

A preview for map authors, not the route planner: each free cell (at least R from every
wall) is labelled with the wall edges within D_max; no edge is 0F, one edge (or collinear
edges) 2F, only parallel edges 1F, anything else 3F. Walls (grown by R) print as '#', cells
the robot cannot reach from its start as blanks.

    .venv/bin/python tools/map_regions.py maps/hall_132.yaml [--cell 0.25]
"""

import argparse
import math
from pathlib import Path
import sys

from shapely.geometry import box, Point
from shapely.strtree import STRtree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bumpers_ros.paths import config_path, map_path  # noqa: E402
from bumpers_ros.world import load_map, load_robot  # noqa: E402


def region_type(edges) -> str:
    """Type a label (the edges in range) as 0F/1F/2F/3F, as in seed section 2.3."""
    if not edges:
        return '0'
    dirs = []
    for e in edges:
        ang = math.atan2(e.b[1] - e.a[1], e.b[0] - e.a[0]) % math.pi
        dirs.append(ang)
    if max(min(abs(d - dirs[0]), math.pi - abs(d - dirs[0])) for d in dirs) > 1e-3:
        return '3'
    # All parallel: collinear edges form one wall (2F); offset lines are two walls (1F).
    nx, ny = -math.sin(dirs[0]), math.cos(dirs[0])
    offsets = {round(e.a[0] * nx + e.a[1] * ny, 3) for e in edges}
    return '2' if len(offsets) == 1 else '1'


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('map')
    parser.add_argument('--cell', type=float, default=0.25, help='grid cell size (m)')
    args = parser.parse_args(argv)
    m = load_map(map_path(args.map))
    robot = load_robot(config_path('robot.yaml'))
    radius, d_max = robot.radius, robot.d_max
    edges = m.edges()
    tree = STRtree([e.line for e in edges])
    x0, y0, x1, y1 = m.bounds()
    free = box(x0 - 1, y0 - 1, x1 + 1, y1 + 1).difference(m.obstacles().buffer(radius))
    start = Point(m.robot_start.x, m.robot_start.y)
    reach = next(g for g in getattr(free, 'geoms', [free]) if g.covers(start))
    counts = {}
    rows = []
    ny = int(math.ceil((y1 - y0) / args.cell))
    nx = int(math.ceil((x1 - x0) / args.cell))
    for j in range(ny - 1, -1, -1):
        row = []
        for i in range(nx):
            p = Point(x0 + (i + 0.5) * args.cell, y0 + (j + 0.5) * args.cell)
            if m.point_in_wall(p.x, p.y, radius):
                row.append('#')
                continue
            if not reach.covers(p):
                row.append(' ')
                continue
            near = [edges[k] for k in tree.query(p, predicate='dwithin', distance=d_max)]
            t = region_type(near)
            counts[t] = counts.get(t, 0) + 1
            row.append(t)
        rows.append(''.join(row))
    print('\n'.join(rows))
    total = sum(counts.values()) or 1
    print(f'{m.name}: cell {args.cell} m, R {radius:.4f} m, D_max {d_max:.2f} m; ' + ', '.join(
        f'{k}F {100 * v / total:.0f}%' for k, v in sorted(counts.items())))
    return 0


if __name__ == '__main__':
    sys.exit(main())
