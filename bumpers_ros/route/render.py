"""A picture of a map as the route planner sees it (seed 2.3-2.5), to a PNG (matplotlib).

Regions are coloured by type (0F red, 1F yellow, 2F green, 3F blue; free space outside the
building grey), V-area borders are thin
black lines, uncertain areas are hatched, doors are orange, places are named; a planned
route is drawn with its segments numbered and labelled (type, feedback, landmark). The demo
also draws a believed path, a true path and sonar hit points over it::

    from bumpers_ros.route.render import render_map
    render_map(planner, 'office.png', route=planner.plan(a, b),
               paths={'believed': [(x, y), ...], 'true': [(x, y), ...]}, hits=[(x, y), ...])

Command line: ``render office --route lobby room_404 -o office.png`` (places or ``x,y``).
Exit status 2 for a bad map, robot or settings file or a refused route.
"""

import argparse
import math
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from bumpers_ros.paths import config_path, map_path
from bumpers_ros.route.outline import border_segments
from bumpers_ros.route.planner import (Route, RoutePlanner, RouteRefusal,
                                       specular_max_incidence)
from bumpers_ros.route.settings import load_settings, SettingsError
from bumpers_ros.route.spatial import outside_components
from bumpers_ros.world import load_map, load_robot, Map, MapError, RobotConfigError

Point2 = Tuple[float, float]
TYPE_COLOURS = {'0F': (0.85, 0.25, 0.25), '1F': (0.97, 0.82, 0.25), '2F': (0.35, 0.75, 0.35),
                '3F': (0.45, 0.6, 0.95)}
PATH_COLOURS = ('tab:blue', 'tab:red', 'tab:green', 'tab:orange', 'tab:brown', 'tab:cyan')


def planner_for(m: Union[Map, RoutePlanner], robot: Optional[str] = None,
                settings: Optional[str] = None) -> RoutePlanner:
    """Return a planner for a map (the given planner itself, or one built with the defaults)."""
    if isinstance(m, RoutePlanner):
        return m
    cfg = load_robot(config_path(robot or 'robot.yaml'))
    return RoutePlanner(m, cfg.radius, cfg.d_max,
                        load_settings(config_path(settings)) if settings else None,
                        specular_max_incidence(cfg))


def render_map(m: Union[Map, RoutePlanner], out_png, route: Optional[Route] = None,
               paths: Optional[Dict[str, Sequence[Point2]]] = None,
               hits: Optional[Sequence[Point2]] = None, *, v_areas: bool = True,
               places: bool = True, labels: bool = True, title: Optional[str] = None,
               width_px: int = 1100, dpi: int = 100) -> Path:
    """Draw the map, its regions and whatever is given over them; write a PNG, return its path.

    ``m``: a Map (a planner is built with config/robot.yaml and the default settings) or a
    RoutePlanner; ``route``: a planned Route, its segments labelled; ``paths``: name ->
    polyline (for example ``believed`` and ``true``); ``hits``: sonar hit points.
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon as PolygonPatch
    import matplotlib.pyplot as plt

    planner = planner_for(m)
    model = planner.model
    r = model.raster
    x0, y0, x1, y1 = r.x0, r.y0, r.x0 + r.nx * r.res, r.y0 + r.ny * r.res
    span_x, span_y = max(x1 - x0, 1e-3), max(y1 - y0, 1e-3)
    fig_w = width_px / dpi
    fig_h = max(3.0, min(fig_w * span_y / span_x + 0.8, 2.0 * fig_w))
    n_text = len(route.segments) if route is not None and labels else 0
    text_h = 0.14 * n_text + 0.25 if n_text else 0.0
    fig = plt.figure(figsize=(fig_w, fig_h + text_h), dpi=dpi)
    grid = fig.add_gridspec(2, 1, height_ratios=[fig_h, max(text_h, 1e-3)], hspace=0.02)
    ax = fig.add_subplot(grid[0])
    if n_text:                              # the segment list, under the map
        tax = fig.add_subplot(grid[1])
        tax.axis('off')
        tax.text(0.0, 1.0, '\n'.join(segment_label(s) for s in route.segments),
                 transform=tax.transAxes, fontsize=7, va='top', ha='left',
                 family='monospace')

    # regions by type (an RGBA image of the raster), white off free space
    codes = list(TYPE_COLOURS)
    region_code = np.array([codes.index(reg.type.value) for reg in model.regions] or [0])
    palette = np.array([TYPE_COLOURS[c] + (0.55,) for c in codes]
                       + [(1.0, 1.0, 1.0, 0.0), (0.8, 0.8, 0.8, 0.6)])
    kind = np.where(model.free, region_code[np.maximum(model.region_grid, 0)], len(codes))
    outside = outside_components(model.component, model.free)     # grey: not the building
    if outside.any():
        kind = np.where(model.free & outside[np.maximum(model.component, 0)], len(codes) + 1,
                        kind)
    ax.imshow(palette[kind], origin='lower', extent=(x0, x1, y0, y1), interpolation='nearest',
              zorder=0)
    if v_areas:
        borders = border_segments(model.varea_grid, model.free, (r.x0, r.y0, r.res))
        if len(borders):
            ax.add_collection(LineCollection(borders.reshape(-1, 2, 2), colors='0.25',
                                             linewidths=0.35, zorder=1))
    for g in model.map.uncertain:
        ax.add_patch(PolygonPatch(g.area, closed=True, fill=False, hatch='//',
                                  edgecolor='tab:purple', linewidth=0.8, zorder=2))
        cx, cy = np.mean(np.asarray(g.area), axis=0)
        ax.annotate(f'{g.name} ±', (cx, cy), fontsize=6, color='tab:purple', zorder=6)
    for w in model.map.walls:
        if w.closed:
            ax.add_patch(PolygonPatch(w.points, closed=True, facecolor='0.35',
                                      edgecolor='black', linewidth=0.8, zorder=3))
        else:
            xs, ys = zip(*w.points)
            ax.plot(xs, ys, color='black', linewidth=1.4, zorder=3, solid_capstyle='butt')
    doors = [d for ln in model.lines for d in ln.doors]
    if doors:
        ax.add_collection(LineCollection(np.asarray(doors), colors='tab:orange',
                                         linewidths=2.2, linestyles=':', zorder=3))
    if places:
        for name, p in model.map.places.items():
            ax.plot(p.x, p.y, marker='o', markersize=3, color='black', zorder=5)
            ax.annotate(name, (p.x, p.y), xytext=(3, 3), textcoords='offset points',
                        fontsize=6, zorder=6)
    legend = [plt.Rectangle((0, 0), 1, 1, color=TYPE_COLOURS[c], alpha=0.55, label=c)
              for c in codes]
    if route is not None:
        legend += _draw_route(ax, route, labels)
    for k, (name, pts) in enumerate((paths or {}).items()):
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if len(pts):
            (line,) = ax.plot(pts[:, 0], pts[:, 1], color=PATH_COLOURS[k % len(PATH_COLOURS)],
                              linewidth=1.2, zorder=7, label=name)
            legend.append(line)
    if hits is not None and len(hits):
        h = np.asarray(hits, dtype=float).reshape(-1, 2)
        legend.append(ax.scatter(h[:, 0], h[:, 1], s=4, color='tab:red', marker='.',
                                 zorder=8, label='sonar hits'))
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(y0 - 0.3, y1 + 0.3)
    ax.set_aspect('equal')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.tick_params(labelsize=7)
    ax.legend(handles=legend, fontsize=6, loc='upper right', framealpha=0.85)
    ax.set_title(title or _title(model.map.name, route), fontsize=9)
    fig.subplots_adjust(left=0.06, right=0.98, top=0.96, bottom=0.02)
    out = Path(out_png)
    fig.savefig(out, dpi=dpi, pil_kwargs={'optimize': True})
    plt.close(fig)
    return out


def _title(name: str, route: Optional[Route]) -> str:
    if route is None:
        return f'{name}: regions by type, V-area borders, doors (orange), uncertain areas'
    return (f'{name}: route ({route.length:.1f} m, {len(route.segments)} segments) from '
            f'({route.start[0]:g}, {route.start[1]:g}) to ({route.goal[0]:g}, '
            f'{route.goal[1]:g})')


def segment_label(seg) -> str:
    """Describe a segment in one line: index, type, feedback, what ends it."""
    lm = seg.landmark
    kind = lm.get('kind', '?')
    text = kind
    if kind in ('opening', 'door'):
        text = f"{kind} {lm.get('side', '?')} #{lm.get('n', '?')}"
    elif kind == 'corner':
        text = f"corner {lm.get('side', '')} ({(lm.get('wall') or {}).get('id', '?')})"
    elif kind == 'far_wall':
        text = f"far wall ({(lm.get('wall') or {}).get('id', '?')})"
    follow = f' {seg.side} {seg.wall.wall_id}' if seg.feedback == 'follow_wall' else ''
    return f'{seg.index}: {seg.type.value} {seg.feedback}{follow}, {seg.length:.1f} m -> {text}'


def _draw_route(ax, route: Route, labels: bool) -> List:
    """Draw the route, its segment borders and labels; return the legend handles."""
    pts = np.asarray(route.points)
    (line,) = ax.plot(pts[:, 0], pts[:, 1], color='magenta', linewidth=1.8, zorder=7,
                      label='route')
    handles = [line]
    for seg in route.segments:
        ax.plot(seg.entry.x, seg.entry.y, marker='|', markersize=9, color='magenta', zorder=8,
                markeredgewidth=1.5)
    ax.plot(*route.start, marker='s', color='magenta', markersize=5, zorder=8)
    ax.plot(*route.goal, marker='*', color='magenta', markersize=9, zorder=8)
    if labels:
        for seg in route.segments:
            p = seg.path[len(seg.path) // 2] if len(seg.path) > 2 else (
                0.5 * (seg.entry.x + seg.exit.x), 0.5 * (seg.entry.y + seg.exit.y))
            ax.annotate(str(seg.index), p, fontsize=7, color='white', weight='bold',
                        ha='center', va='center', zorder=9,
                        bbox={'boxstyle': 'circle,pad=0.15', 'facecolor': 'magenta',
                              'edgecolor': 'none'})
    return handles


def main(argv: Optional[List[str]] = None) -> int:
    """Command line: render MAP [--route START GOAL] [-o OUT.png]."""
    parser = argparse.ArgumentParser(
        prog='render', description='Draw a map with its regions (by type), V-area borders, '
        'doors, uncertain areas and places, and optionally a planned route, to a PNG.')
    parser.add_argument('map', help='map name in maps/ or a path to a map YAML file')
    parser.add_argument('--route', nargs=2, metavar=('START', 'GOAL'),
                        help='plan and draw a route between two places (names or x,y)')
    parser.add_argument('-o', '--output', help='PNG file (default: MAP.png)')
    parser.add_argument('--robot', default='robot.yaml', help='robot file (R and D_max)')
    parser.add_argument('--config', default='route_planner.yaml', help='settings file')
    parser.add_argument('--no-v-areas', action='store_true', help='leave V-area borders out')
    parser.add_argument('--width', type=int, default=1100, help='picture width in pixels')
    args = parser.parse_args(argv)
    try:
        m = load_map(map_path(args.map))
        planner = planner_for(m, args.robot, args.config)
        route = None
        if args.route:
            start, goal = (m.resolve_place(p) for p in args.route)
            route = planner.plan(start[:2], goal[:2])
    except (MapError, RobotConfigError, SettingsError) as exc:
        print(f'render: {exc}', file=sys.stderr)
        return 2
    except RouteRefusal as exc:
        print(f'render: route refused ({exc.kind}): {exc}', file=sys.stderr)
        return 2
    if not 200 <= args.width <= 6000 or not math.isfinite(args.width):
        print('render: --width must be 200..6000 pixels', file=sys.stderr)
        return 2
    out = args.output or f'{m.name}.png'
    render_map(planner, out, route=route, v_areas=not args.no_v_areas, width_px=args.width)
    print(out)
    if route is not None:
        for seg in route.segments:
            print(segment_label(seg))
    return 0


if __name__ == '__main__':
    sys.exit(main())
