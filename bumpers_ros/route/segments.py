"""Route segments: stretches of one feedback type with what the instantiator needs (docs/route.md).

The route is sampled every raster cell; each sample takes the type of its V-region and the
line of its V-area (in 1F: its hallway's pair of lines, whose two walls the sonar cannot tell
apart). Runs of equal (type, key) shorter than ``min_run`` join their longer neighbour
(V-region borders are ragged). A 3F run between two 1F/2F runs that share a wall is absorbed
into one wall-following segment (the robot keeps following the wall past an opening or a
door; it is one of the segment's landmarks, Figure 1.9). Then neighbouring runs of one
feedback type merge: 1F/2F sharing a wall, every 3F run, every 0F run.

Each segment carries (``Segment.as_dict`` is the ``bumpers/route/1`` form, docs/route.md):
type, V-regions and regions, the V-area wall (id, edges, geometry, side, distance), width,
length and its bounds, entry and exit poses, the openings seen on each side, and the landmark
that ends it: ``far_wall``, ``opening`` (n-th on the left/right, with every opening's position
bounds), ``door`` (n-th door on a side), ``corner``, ``region_change`` or ``goal``. Every one
is observable from the segment's end: a wall ahead is found by a ray along the direction of
travel there and counts only within D_max (and, if specular, at a small enough incidence).

Length bounds (seed sections 2.3, 2.7.10): a segment ends at a region border, which moves
with the lines that come into or go out of range across it (the last segment: with the goal),
and starts where the previous one ended; each ``uncertain`` group that moves one end but not
the other by ``amount * shift`` changes the length by ``amount * (shift . direction)``,
summed over groups as intervals. A landmark's bounds come alike from its own walls.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from bumpers_ros.route.raster import Line
from bumpers_ros.route.regions import RegionType
from bumpers_ros.route.settings import RouteOptions
from bumpers_ros.route.spatial import SpatialModel

Point2 = Tuple[float, float]
WALL_FOLLOWING = (RegionType.F1, RegionType.F2)
DOOR_MATCH = 0.3     # m: an opening whose centre lies this close to a map door's gap is it


@dataclass
class Pose:
    x: float
    y: float
    yaw: float

    def as_dict(self) -> dict:
        return {'x': round(self.x, 4), 'y': round(self.y, 4), 'yaw': round(self.yaw, 4)}


@dataclass
class Opening:
    """A gap in the wall on one side: where its centre is along the segment, and bounds."""

    side: str
    n: int
    s_start: float
    s_end: float
    centre: Point2
    bounds: Tuple[float, float]
    complete: bool
    jambs: List[Point2] = field(default_factory=list)
    door: Optional[dict] = None       # the map door it is (wall, line, gap ends), if it is one
    door_n: int = 0                   # its number among the doors on that side (1, 2, ...)

    @property
    def width(self) -> float:
        return self.s_end - self.s_start

    @property
    def s_centre(self) -> float:
        return 0.5 * (self.s_start + self.s_end)

    def as_dict(self) -> dict:
        return {'n': self.n, 'side': self.side, 'start': round(self.s_start, 3),
                'end': round(self.s_end, 3), 'distance': round(self.s_centre, 3),
                'width': round(self.width, 3),
                'centre': [round(self.centre[0], 3), round(self.centre[1], 3)],
                'bounds': [round(self.bounds[0], 3), round(self.bounds[1], 3)],
                'complete': self.complete, 'door': self.door is not None}

    def door_dict(self) -> dict:
        """Return the door form: the opening's fields, n counted among doors, the map door."""
        return dict(self.as_dict(), n=self.door_n, opening_n=self.n, **(self.door or {}))


@dataclass
class Segment:
    """One stretch of the route with a single feedback type (the payload's unit)."""

    index: int
    type: RegionType
    path: List[Point2]
    v_regions: List[int]
    regions: List[int]
    wall: Optional[Line]
    side: str
    wall_distance: float
    width: float
    min_width: float
    length: float
    min_length: float
    max_length: float
    entry: Pose
    exit: Pose
    landmark: dict
    openings: Dict[str, List[Opening]] = field(default_factory=dict)
    v_areas: List[dict] = field(default_factory=list)
    doors: Dict[str, List[Opening]] = field(default_factory=dict)

    @property
    def feedback(self) -> str:
        """The observation strategy family of section 2.6.1 the segment calls for."""
        return {RegionType.F0: 'dead_reckoning', RegionType.F1: 'follow_wall',
                RegionType.F2: 'follow_wall', RegionType.F3: 'track_landmark'}[self.type]

    def as_dict(self) -> dict:
        wall = None
        if self.wall is not None:
            wall = dict(self.wall.as_dict(), side=self.side,
                        distance=round(self.wall_distance, 4))
        return {
            'index': self.index, 'type': self.type.value, 'feedback': self.feedback,
            'zero_f': self.type is RegionType.F0,
            'v_regions': self.v_regions, 'regions': self.regions, 'wall': wall,
            'width': round(self.width, 4), 'min_width': round(self.min_width, 4),
            'length': round(self.length, 4), 'min_length': round(self.min_length, 4),
            'max_length': round(self.max_length, 4),
            'entry': self.entry.as_dict(), 'exit': self.exit.as_dict(),
            'landmark': plain(self.landmark),
            'openings': {k: [o.as_dict() for o in v] for k, v in self.openings.items()},
            'doors': {k: [o.door_dict() for o in v] for k, v in self.doors.items()},
            'v_areas': self.v_areas,
            'path': [[round(x, 4), round(y, 4)] for x, y in self.path],
        }


def plain(value):
    """Return ``value`` with numpy scalars turned into Python numbers (a JSON-ready payload)."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


class _Polyline:
    """Arc-length access to the route polyline."""

    def __init__(self, pts: Sequence[Point2]):
        self.pts = np.asarray(pts, dtype=float)
        seg = np.diff(self.pts, axis=0)
        self.lens = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.lens)])
        self.heading = np.arctan2(seg[:, 1], seg[:, 0]) if len(seg) else np.zeros(0)
        self.length = float(self.cum[-1])

    def piece(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.cum, s, side='right') - 1, 0, len(self.lens) - 1)

    def at(self, s):
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        k = self.piece(s)
        t = (s - self.cum[k]) / np.maximum(self.lens[k], 1e-12)
        p = self.pts[k] + (self.pts[k + 1] - self.pts[k]) * t[..., None]
        return p, self.heading[k]

    def pose(self, s: float, arriving: bool = False) -> Pose:
        """Position and heading at arc length s (``arriving``: of the piece that ends there)."""
        p, h = self.at(np.array([s]))
        if arriving and s > 1e-9:
            _, h = self.at(np.array([max(0.0, s - 1e-6)]))
        return Pose(float(p[0, 0]), float(p[0, 1]), float(h[0]))

    def between(self, s0: float, s1: float) -> List[Point2]:
        inner = [tuple(self.pts[k]) for k in range(len(self.pts)) if s0 < self.cum[k] < s1]
        a, _ = self.at(np.array([s0, s1]))
        return [tuple(a[0])] + [(float(x), float(y)) for x, y in inner] + [tuple(a[1])]


def build_segments(model: SpatialModel, points: Sequence[Point2],
                   opt: RouteOptions) -> List[Segment]:
    """Cut the route where the feedback type changes and describe each stretch."""
    route = _Polyline(points)
    if route.length < 1e-9:
        p = points[0]
        route = _Polyline([p, (p[0] + 1e-6, p[1])])
    res = model.raster.res
    n = max(2, int(math.ceil(route.length / res)) + 1)
    s = np.linspace(0.0, route.length, n)
    xy, heading = route.at(s)
    vr = _vregions_along(model, xy)
    types = np.array([_type_code(model.vregions[v].type) for v in vr])
    lines = np.array([model.vregions[v].line for v in vr])
    keys, key_lines = _follow_keys(model, vr, types, lines)
    runs = _runs(types, keys)
    runs = _merge_short(runs, s, opt.min_run)
    runs = _absorb(runs, key_lines)
    bounds = [0.0] + [0.5 * (s[r[3] - 1] + s[r[3]]) for r in runs[:-1]] + [route.length]
    segs: List[Segment] = []
    start_ref: List[Point2] = [tuple(points[0])]
    for k, (code, line, a, b) in enumerate(runs):
        seg, end_ref = _describe(model, route, k, code, a, b, bounds[k], bounds[k + 1], s, xy,
                                 heading, vr, lines, start_ref, k == len(runs) - 1, opt)
        segs.append(seg)
        start_ref = end_ref
    return segs


TYPES = [RegionType.F0, RegionType.F1, RegionType.F2, RegionType.F3]


def _type_code(t: RegionType) -> int:
    return TYPES.index(t)


def _vregions_along(model: SpatialModel, xy: np.ndarray) -> np.ndarray:
    """V-region of each sample; samples off free space take their nearest neighbour's."""
    j, i = model.raster.cell_of(xy[:, 0], xy[:, 1])
    vr = np.where(j >= 0, model.vregion_grid[np.maximum(j, 0), np.maximum(i, 0)], -1)
    good = np.nonzero(vr >= 0)[0]
    if good.size == 0:
        cell = model.nearest_free_cell(float(xy[0, 0]), float(xy[0, 1]), 1.0)
        fill = int(model.vregion_grid[cell]) if cell else 0
        return np.full(len(vr), fill)
    idx = np.arange(len(vr))
    nearest = good[np.clip(np.searchsorted(good, idx), 0, good.size - 1)]
    prev = good[np.clip(np.searchsorted(good, idx) - 1, 0, good.size - 1)]
    pick = np.where(np.abs(prev - idx) <= np.abs(nearest - idx), prev, nearest)
    return np.where(vr >= 0, vr, vr[pick])


def _follow_keys(model: SpatialModel, vr: np.ndarray, types: np.ndarray,
                 lines: np.ndarray) -> Tuple[np.ndarray, Dict[int, frozenset]]:
    """Key each sample by what the robot tracks: its V-area line; in 1F the hallway's pair.

    In a 1F hallway the sonar cannot tell its two walls apart (2.3), so crossing from one
    wall's V-area to the other's is no new segment: a 1F sample's key is its region's pair
    of lines (one key per pair, numbered after the lines).
    """
    keys = lines.copy()
    f1 = np.nonzero(types == _type_code(RegionType.F1))[0]
    pairs: Dict[Tuple[int, ...], int] = {}
    for k in f1:
        pair = model.regions[model.vregions[int(vr[k])].region].lines
        keys[k] = len(model.lines) + pairs.setdefault(pair, len(pairs))
    key_lines = {int(v): frozenset([int(v)]) for v in np.unique(lines)}
    key_lines.update({len(model.lines) + n: frozenset(p) for p, n in pairs.items()})
    return keys, key_lines


def _runs(types: np.ndarray, lines: np.ndarray) -> List[list]:
    """Maximal runs of equal (type, line): [type, line, first sample, end sample)."""
    change = np.nonzero((types[1:] != types[:-1]) | (lines[1:] != lines[:-1]))[0] + 1
    edges = np.concatenate([[0], change, [len(types)]])
    return [[int(types[a]), int(lines[a]), int(a), int(b)] for a, b in zip(edges[:-1], edges[1:])]


def _merge_short(runs: List[list], s: np.ndarray, min_run: float) -> List[list]:
    """Join runs shorter than ``min_run`` to their longer neighbour, shortest first."""
    def length(r):
        return s[min(r[3], len(s) - 1)] - s[r[2]]
    while len(runs) > 1:
        k = min(range(len(runs)), key=lambda i: length(runs[i]))
        if length(runs[k]) >= min_run:
            break
        if k == 0:
            j = 1
        elif k == len(runs) - 1:
            j = k - 1
        else:
            j = k - 1 if length(runs[k - 1]) >= length(runs[k + 1]) else k + 1
        lo, hi = min(j, k), max(j, k)
        keep = runs[j]
        runs[lo:hi + 1] = [[keep[0], keep[1], runs[lo][2], runs[hi][3]]]
        runs = _join_equal(runs, lambda r: (r[0], r[1]))
    return runs


def _join_equal(runs: List[list], key) -> List[list]:
    out: List[list] = []
    for r in runs:
        if out and key(out[-1]) == key(r):
            out[-1] = [out[-1][0], out[-1][1], out[-1][2], r[3]]
        else:
            out.append(list(r))
    return out


def _absorb(runs: List[list], key_lines: Dict[int, frozenset]) -> List[list]:
    """3F between two wall-following runs along one wall joins them; then merge by feedback.

    Two runs are along one wall when their lines share one (a 2F run's line, a 1F run's
    pair): the robot keeps following that wall past an opening (Figure 1.9).
    """
    wf = {_type_code(t) for t in WALL_FOLLOWING}
    f3 = _type_code(RegionType.F3)

    def shared(a, b):
        return a[0] == b[0] and bool(key_lines[a[1]] & key_lines[b[1]])

    changed = True
    while changed:
        changed = False
        for k in range(1, len(runs) - 1):
            a, m, b = runs[k - 1], runs[k], runs[k + 1]
            if m[0] == f3 and a[0] in wf and shared(a, b):
                runs[k - 1:k + 2] = [[a[0], a[1], a[2], b[3]]]
                changed = True
                break
    out: List[list] = []
    for r in runs:
        if out and (out[-1][0] == r[0] == f3 or out[-1][0] == r[0] and r[0] in wf
                    and shared(out[-1], r)) or out and out[-1][0] == r[0] == 0:
            out[-1] = [out[-1][0], out[-1][1], out[-1][2], r[3]]
        else:
            out.append(list(r))
    return out


def _describe(model, route, k, code, a, b, s0, s1, s, xy, heading, vr, lines, start_ref,
              last, opt):
    """Build segment ``k`` over samples [a, b) and return it with its end reference points."""
    rtype = TYPES[code]
    idx = np.arange(a, b)
    vrs = list(dict.fromkeys(int(v) for v in vr[idx]))
    regs = list(dict.fromkeys(model.vregions[v].region for v in vrs))
    counts = np.bincount(lines[idx], minlength=len(model.lines))
    line = model.lines[int(np.argmax(counts))]
    on = idx[lines[idx] == line.index]
    side, dist = _side(line, xy[on], heading[on])
    entry, exit_ = route.pose(s0), route.pose(s1, arriving=True)
    widths = _widths(model, xy[idx], heading[idx], set(vrs), opt)
    width = float(np.median(widths)) if widths.size else 0.0
    min_width = float(widths.min()) if widths.size else 0.0
    direction = (math.cos(exit_.yaw), math.sin(exit_.yaw))
    chord = (exit_.x - entry.x, exit_.y - entry.y)
    if math.hypot(*chord) > 1e-6:
        direction = (chord[0] / math.hypot(*chord), chord[1] / math.hypot(*chord))
    look = math.atan2(direction[1], direction[0])
    if rtype in WALL_FOLLOWING:       # the robot keeps parallel to the wall it follows
        u = line.direction
        if u[0] * direction[0] + u[1] * direction[1] < 0:
            u = (-u[0], -u[1])
        look = math.atan2(u[1], u[0])
        heading_out = Pose(exit_.x, exit_.y, look)
    else:                             # ahead is the direction of travel at the segment's end
        heading_out = Pose(exit_.x, exit_.y, exit_.yaw)
    scan = _Scan(model, route, s0, s1, heading_out, look, opt)
    seen = {side_: scan.openings(side_) for side_ in ('left', 'right')}
    for side_ in seen:
        for o in seen[side_]:
            o.door = _door_at(model, o.centre, o.width)
        n = 0
        for o in seen[side_]:
            if o.door is not None:
                n += 1
                o.door_n = n
    for o in seen['left'] + seen['right']:
        lo, hi = along_interval(model, o.jambs, start_ref, direction)
        o.bounds = (o.s_centre + lo, o.s_centre + hi)
    length = s1 - s0
    openings = {side_: [o for o in seen[side_] if o.s_start <= length] for side_ in seen}
    doors = {side_: [o for o in openings[side_] if o.door is not None] for side_ in openings}
    before = int(vr[b - 1])
    after = int(vr[b]) if b < len(vr) else before
    landmark, landmark_ref = _landmark(model, route, scan, seen, s0, s1, heading_out, last,
                                       before, after, rtype in WALL_FOLLOWING, opt)
    # The segment's end moves with the lines that come into or go out of range across the
    # border it ends at (the goal, for the last segment); the landmark with its own walls.
    if last:
        end_ref = [(exit_.x, exit_.y)]
    else:
        end_ref = _line_points(model, sum(_changed_lines(model, before, after), [])) \
            or [(exit_.x, exit_.y)]
    lo, hi = along_interval(model, end_ref, start_ref, direction)
    if 'bounds' not in landmark:      # where the landmark is, along the segment, at the extremes
        l_lo, l_hi = along_interval(model, landmark_ref, start_ref, direction)
        landmark['bounds'] = [round(landmark['distance'] + l_lo, 4),
                              round(landmark['distance'] + l_hi, 4)]
    seg = Segment(k, rtype, route.between(s0, s1), vrs, regs, line, side, dist, width, min_width,
                  length, max(0.0, length + lo), length + hi, entry, exit_, landmark, openings,
                  _v_area_runs(model, s[idx] - s0, lines[idx], length, opt.min_run), doors)
    return seg, end_ref


def _door_at(model: SpatialModel, centre: Point2, width: float) -> Optional[dict]:
    """Find the map door (a gap in one line, :attr:`Line.doors`) an opening's centre is in."""
    doors = model.__dict__.get('_doors')
    if doors is None:
        doors = [(ln, k, p, q) for ln in model.lines for k, (p, q) in enumerate(ln.doors)]
        model.__dict__['_doors'] = doors
    best, best_d = None, math.inf
    for ln, k, p, q in doors:
        gap = math.dist(p, q)
        ux, uy = (q[0] - p[0]) / gap, (q[1] - p[1]) / gap
        t = (centre[0] - p[0]) * ux + (centre[1] - p[1]) * uy      # along the door's line
        d = abs((centre[0] - p[0]) * uy - (centre[1] - p[1]) * ux)  # across it
        if -DOOR_MATCH <= t <= gap + DOOR_MATCH and d < 1.0 and d < best_d:
            best, best_d = (ln, k, p, q), d
    if best is None:
        return None
    ln, k, p, q = best
    return {'wall': ln.wall_id, 'line': ln.index, 'index': k,
            'geometry': [[round(p[0], 4), round(p[1], 4)], [round(q[0], 4), round(q[1], 4)]],
            'gap': round(math.dist(p, q), 4)}


def _v_area_runs(model: SpatialModel, s: np.ndarray, lines: np.ndarray, length: float,
                 min_run: float) -> List[dict]:
    """Annotate the segment with the V-areas it traverses (seed 2.5.1, step 5)."""
    if s.size == 0:
        return []
    change = np.nonzero(lines[1:] != lines[:-1])[0] + 1
    starts = np.concatenate([[0], change])
    runs = []
    for a, b in zip(starts, np.concatenate([change, [len(lines)]])):
        lo = 0.0 if a == 0 else 0.5 * (s[a - 1] + s[a])
        hi = length if b == len(lines) else 0.5 * (s[b - 1] + s[b])
        if runs and (hi - lo < min_run or runs[-1][0] == int(lines[a])):
            runs[-1][2] = hi
            continue
        runs.append([int(lines[a]), lo, hi])
    return [dict(model.lines[ln].as_dict(), start=round(lo, 4), end=round(hi, 4))
            for ln, lo, hi in runs]


def _side(line: Line, pts: np.ndarray, hdg: np.ndarray) -> Tuple[str, float]:
    """Which side of the direction of travel the wall is on, and the median distance to it."""
    if len(pts) == 0:
        return 'left', 0.0
    a, b = np.array(line.a), np.array(line.b)
    d = b - a
    t = np.clip(((pts - a) @ d) / (d @ d), 0.0, 1.0)
    foot = a + t[:, None] * d
    v = foot - pts
    cross = np.cos(hdg) * v[:, 1] - np.sin(hdg) * v[:, 0]
    dist = float(np.median(np.hypot(v[:, 0], v[:, 1])))
    return ('left' if np.sum(np.sign(cross)) >= 0 else 'right'), dist


def _widths(model: SpatialModel, pts: np.ndarray, hdg: np.ndarray, vrs: set,
            opt: RouteOptions) -> np.ndarray:
    """Extent across the direction of travel, inside the segment's V-regions, per sample."""
    if len(pts) == 0:
        return np.zeros(0)
    r = model.raster
    step = max(1, int(round(opt.sample_step / r.res)))
    pts, hdg = pts[::step], hdg[::step]
    allowed = np.zeros(len(model.vregions) + 1, dtype=bool)
    allowed[list(vrs)] = True
    reach = np.arange(1, int(math.ceil(2 * model.d_max / r.res)) + 1) * r.res
    total = np.zeros(len(pts))
    for sign in (1.0, -1.0):
        nx, ny = -np.sin(hdg) * sign, np.cos(hdg) * sign
        px = pts[:, 0, None] + nx[:, None] * reach[None, :]
        py = pts[:, 1, None] + ny[:, None] * reach[None, :]
        j, i = r.cell_of(px, py)
        v = np.where(j >= 0, model.vregion_grid[np.maximum(j, 0), np.maximum(i, 0)], -1)
        inside = allowed[v]                      # v == -1 indexes the extra False slot
        first_out = np.where(inside.all(axis=1), reach.size, np.argmin(inside, axis=1))
        total += first_out * r.res
    return total + r.res


class _Scan:
    """Side and forward sonar-like scans (raster ray marching against the real walls)."""

    def __init__(self, model: SpatialModel, route: _Polyline, s0: float, s1: float,
                 exit_: Pose, look: float, opt: RouteOptions):
        self.model, self.opt = model, opt
        r = model.raster
        self.forward = self.ray(np.array([[exit_.x, exit_.y]]), np.array([exit_.yaw]),
                                opt.look_ahead_factor * model.d_max)[0]
        ahead = min(self.forward, opt.look_ahead_factor * model.d_max)
        ds = opt.sample_step
        s_in = np.arange(s0, s1, ds)
        p_in, _ = route.at(s_in)
        s_out = np.arange(ds, max(ahead - model.radius, 0.0), ds)
        p_out = np.column_stack([exit_.x + np.cos(exit_.yaw) * s_out,
                                 exit_.y + np.sin(exit_.yaw) * s_out])
        self.s = np.concatenate([s_in - s0, (s1 - s0) + s_out])
        self.p = np.vstack([p_in, p_out]) if len(p_out) else p_in
        self.h = np.concatenate([np.full(len(p_in), look), np.full(len(p_out), exit_.yaw)])
        self.side_dist = {}
        for side, sign in (('left', 1.0), ('right', -1.0)):
            self.side_dist[side] = self.ray(self.p, self.h + sign * math.pi / 2, model.d_max)
        self.res = r.res

    def ray(self, p: np.ndarray, angle: np.ndarray, reach: float) -> np.ndarray:
        """Distance to the first wall along each ray, ``inf`` if none within ``reach``."""
        r = self.model.raster
        if len(p) == 0:
            return np.zeros(0)
        steps = np.arange(1, int(math.ceil(reach / (0.5 * r.res))) + 1) * 0.5 * r.res
        px = p[:, 0, None] + np.cos(angle)[:, None] * steps[None, :]
        py = p[:, 1, None] + np.sin(angle)[:, None] * steps[None, :]
        j, i = r.cell_of(px, py)
        jj, ii = np.maximum(j, 0), np.maximum(i, 0)
        wall = (j < 0) | (r.dist[jj, ii] <= 0.75 * r.res) | r.inside[jj, ii]
        first = np.argmax(wall, axis=1)
        return np.where(wall.any(axis=1), steps[first], np.inf)

    def openings(self, side: str) -> List[Opening]:
        """Gaps on one side: runs where the side reading jumps past the wall by opening_depth."""
        d = self.side_dist[side]
        s = self.s
        finite = np.isfinite(d)
        base_set = d[finite]
        if base_set.size < max(3, 0.3 * len(d)):
            return []
        base = float(np.median(base_set))
        gap = ~finite | (d > base + self.opt.opening_depth)
        out: List[Opening] = []
        k = 0
        n = len(d)
        while k < n:
            if not gap[k]:
                k += 1
                continue
            e = k
            while e + 1 < n and gap[e + 1]:
                e += 1
            s_a = s[k] - 0.5 * self.opt.sample_step
            s_b = s[e] + 0.5 * self.opt.sample_step
            complete = k > 0 and e < n - 1
            if s_b - s_a >= 2 * self.model.radius:
                mid = (k + e) // 2
                nx, ny = math.cos(self.h[mid] + (1 if side == 'left' else -1) * math.pi / 2), \
                    math.sin(self.h[mid] + (1 if side == 'left' else -1) * math.pi / 2)
                centre = (float(self.p[mid, 0] + nx * base), float(self.p[mid, 1] + ny * base))
                jambs = [self._hit(k - 1, side), self._hit(e + 1, side)]
                o = Opening(side, len(out) + 1, float(s_a), float(s_b), centre, (0.0, 0.0),
                            complete)
                o.jambs = [j for j in jambs if j is not None] or [centre]
                out.append(o)
            k = e + 1
        return out

    def _hit(self, k: int, side: str) -> Optional[Point2]:
        if k < 0 or k >= len(self.s) or not np.isfinite(self.side_dist[side][k]):
            return None
        a = self.h[k] + (1 if side == 'left' else -1) * math.pi / 2
        d = self.side_dist[side][k]
        return (float(self.p[k, 0] + math.cos(a) * d), float(self.p[k, 1] + math.sin(a) * d))


def _landmark(model, route, scan: '_Scan', seen: Dict[str, List[Opening]], s0, s1,
              exit_: Pose, last, before: int, after: int, follows_wall: bool, opt):
    """Find the landmark that ends the segment and the map points its position moves with."""
    length = s1 - s0
    d_max = model.d_max
    if last:
        return {'kind': 'goal', 'distance': round(length, 4),
                'point': [round(exit_.x, 4), round(exit_.y, 4)]}, [(exit_.x, exit_.y)]
    turn, s_turn = _turn(route, s1, exit_, opt, d_max)
    ahead_seen = math.isfinite(scan.forward) and scan.forward <= d_max + 2 * model.raster.res
    ahead = None
    if ahead_seen:
        hx = exit_.x + math.cos(exit_.yaw) * scan.forward
        hy = exit_.y + math.sin(exit_.yaw) * scan.forward
        j, i = model.cell(hx, hy)
        ahead = model.lines[int(model.raster.nearest[j, i])] if j >= 0 else None
        incidence = _incidence(ahead, exit_.yaw) if ahead is not None else 0.0
        if ahead is not None and incidence > model.specular_max_incidence \
                and _specular(model, ahead):
            ahead_seen = False           # a specular wall at a glancing angle: no echo
    if turn and follows_wall:          # counting openings along a followed wall (Figure 1.9)
        for o in seen[turn]:
            if not o.complete and ahead_seen:
                continue               # open up to the wall ahead: that is a corner
            if o.s_start - 0.5 <= s_turn - s0 <= o.s_end + 0.5:
                side_list = [x for x in seen[turn] if x.n <= o.n]
                if o.door is not None:     # the n-th door on that side
                    return ({'kind': 'door', 'side': turn, 'n': o.door_n, 'opening_n': o.n,
                             'distance': round(o.s_centre, 4), 'width': round(o.width, 4),
                             'door': o.door,
                             'doors': [x.door_dict() for x in side_list if x.door],
                             'openings': [x.as_dict() for x in side_list]}, o.jambs)
                return ({'kind': 'opening', 'side': turn, 'n': o.n,
                         'distance': round(o.s_centre, 4), 'width': round(o.width, 4),
                         'openings': [x.as_dict() for x in side_list]}, o.jambs)
    # a wall ahead the sonar sees from the segment's end: within D_max (one raster step of
    # slack: the border where it comes into range is where the segment ends)
    if ahead_seen:
        line = ahead
        if not turn and not follows_wall:      # a 3F segment that turned against this wall
            turn = _turned(route, s0, s1, opt)
        kind = 'corner' if turn else 'far_wall'
        lm = {'kind': kind, 'distance': round(length + scan.forward, 4),
              'range': round(scan.forward, 4),
              'wall': line.as_dict() if line is not None else None}
        if line is not None:
            lm['incidence_deg'] = round(math.degrees(_incidence(line, exit_.yaw)), 1)
        if turn:
            lm['side'] = turn
        ref = [line.a, line.b] if line is not None else [(hx, hy)]
        return lm, ref
    gained, lost = _changed_lines(model, before, after)
    lm = {'kind': 'region_change', 'distance': round(length, 4),
          'gained': [model.lines[ln].as_dict() for ln in gained],
          'lost': [model.lines[ln].as_dict() for ln in lost]}
    if turn:
        lm['side'] = turn
    return lm, _line_points(model, gained + lost) or [(exit_.x, exit_.y)]


def _incidence(line: Line, yaw: float) -> float:
    """Angle (rad) between a ray at ``yaw`` and the line's normal (0: head-on)."""
    u = line.direction
    return math.asin(min(1.0, abs(u[0] * math.cos(yaw) + u[1] * math.sin(yaw))))


def _specular(model: SpatialModel, line: Line) -> bool:
    """Tell whether the map marks the line's wall(s) specular (glass: steep echoes lost)."""
    walls = {e.wall_id for e in line.edges}
    return any(w.specular for w in model.map.walls if w.id in walls)


def _turned(route: '_Polyline', s0: float, s1: float, opt: RouteOptions) -> Optional[str]:
    """'left' or 'right' if the heading changes by more than turn_deg within [s0, s1]."""
    a = route.pose(min(s1, s0 + 1e-6)).yaw
    b = route.pose(s1, arriving=True).yaw
    d = (b - a + math.pi) % (2 * math.pi) - math.pi
    if abs(d) <= math.radians(opt.turn_deg):
        return None
    return 'left' if d > 0 else 'right'


def _changed_lines(model: SpatialModel, before: int, after: int) -> Tuple[List[int], List[int]]:
    """Lines that come into range (gained) and go out of range (lost) across a border."""
    here = set(model.regions[model.vregions[before].region].lines)
    there = set(model.regions[model.vregions[after].region].lines)
    return sorted(there - here), sorted(here - there)


def _line_points(model: SpatialModel, lines: Sequence[int]) -> List[Point2]:
    return [p for ln in lines for p in (model.lines[ln].a, model.lines[ln].b)]


def _turn(route: _Polyline, s1: float, exit_: Pose, opt: RouteOptions, d_max: float):
    """('left'/'right'/None, arc length where the route leaves the exit heading)."""
    far = min(route.length, s1 + opt.look_ahead_factor * d_max)
    p, _ = route.at(np.array([far]))
    dx, dy = p[0, 0] - exit_.x, p[0, 1] - exit_.y
    if math.hypot(dx, dy) < 0.5 * d_max:      # too little route left to tell a turn
        return None, s1
    ang = math.atan2(dy, dx) - exit_.yaw
    ang = (ang + math.pi) % (2 * math.pi) - math.pi
    if abs(ang) < math.radians(opt.turn_deg):
        return None, s1
    side = 'left' if ang > 0 else 'right'
    # where the route first turns away from the exit heading by more than turn_deg
    for k in range(len(route.lens)):
        if route.cum[k + 1] <= s1 + 1e-9:
            continue
        dh = (route.heading[k] - exit_.yaw + math.pi) % (2 * math.pi) - math.pi
        if abs(dh) > math.radians(opt.turn_deg):
            v = route.pts[k] - np.array([exit_.x, exit_.y])
            return side, s1 + float(v[0] * math.cos(exit_.yaw) + v[1] * math.sin(exit_.yaw))
    return side, far


def along_interval(model: SpatialModel, end_pts: Sequence[Point2],
                   start_pts: Optional[Sequence[Point2]], direction) -> Tuple[float, float]:
    """How much (end - start) . direction can change over the map's uncertain groups."""
    lo = hi = 0.0
    for g in model.map.uncertain:
        f_end = np.mean([g.contains(p) for p in end_pts]) if end_pts else 0.0
        f_start = np.mean([g.contains(p) for p in start_pts]) if start_pts else 0.0
        c = float((f_end - f_start) * (g.shift[0] * direction[0] + g.shift[1] * direction[1]))
        a, b = c * g.range[0], c * g.range[1]
        lo += min(a, b)
        hi += max(a, b)
    return lo, hi
