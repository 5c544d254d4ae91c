"""Generated office floors: realistic maps of any size for tests and benchmarks.

A floor is a lobby in the south-west, a spine corridor up the west side and, off the spine,
east-running corridors with a row of rooms on each side (double-loaded, as in most office
buildings). Every room has one door onto its corridor, carpet, and (optionally) furniture:
an L-shaped desk, a chair, a bookcase and sometimes a round meeting table. Walls are straight
two-point polylines split at every junction, so one wall is one room side, and every side of
every object is explicit (seed section 2.2.2, restriction 4). Door positions and furniture
placement come from ``random.Random(seed)``: the same arguments give the same document.

Size: with the defaults a floor of ``rooms_x * rooms_y`` rooms has about
``21 * rooms_x * rooms_y`` wall segments; :func:`office_size_for_segments` picks the grid
for a target count, and ``BENCHMARK_SIZES`` holds the grids of the benchmark sizes:

    from bumpers_ros.world.generate import BENCHMARK_SIZES, office_floor
    doc = office_floor(*BENCHMARK_SIZES[800], seed=0)     # 8 x 5 rooms, 827 segments
"""

from collections import defaultdict
from dataclasses import dataclass
import math
import random
from typing import Dict, List, Optional, Tuple

from bumpers_ros.world.map import parse_map

Interval = Tuple[float, float]
EPS = 1e-6
MIN_DOOR = 0.9        # m: the robot (0.46 m across) passes with clearance
MIN_CORRIDOR = 1.8    # m
LOBBY_DEPTH = 6.0     # m
LOBBY_MAX_WIDTH = 10.0  # m
FURNITURE_MARGIN = 0.5  # m: furniture keeps this far from walls so the robot fits around it
# Target segment count -> (rooms_x, rooms_y) with the default layout and seed 0:
# 46, 191, 827 and 3156 segments (office_size_for_segments(target) recomputes them).
BENCHMARK_SIZES = {50: (1, 1), 200: (2, 4), 800: (8, 5), 3200: (13, 12)}


@dataclass(frozen=True)
class OfficeLayout:
    """The dimensions of a generated floor (m); defaults are a typical office building."""

    room_width: float = 5.0       # along the corridor
    room_depth: float = 4.5       # away from the corridor
    corridor_width: float = 2.0
    door_width: float = 1.0
    furnish: bool = True


def office_floor(rooms_x: int, rooms_y: int, seed: int = 0,
                 layout: Optional[OfficeLayout] = None, name: Optional[str] = None) -> dict:
    """Return a map document (for ``parse_map`` or ``yaml.safe_dump``) of an office floor.

    ``rooms_x`` rooms along each corridor, ``rooms_y`` rows of rooms (two rows per corridor).
    """
    lay = layout or OfficeLayout()
    _check(rooms_x, rooms_y, lay)
    rng = random.Random(seed)
    rw, rd, cw, dw = lay.room_width, lay.room_depth, lay.corridor_width, lay.door_width
    width = cw + rooms_x * rw
    lobby_w = min(width, LOBBY_MAX_WIDTH)
    lines = _Lines()
    places: Dict[str, List[float]] = {}
    furniture: List[dict] = []
    floors: List[dict] = []

    # Lobby (south-west) and the building's outline.
    y = LOBBY_DEPTH
    bands = []   # (row, y0, y1, door_side) with door_side 'top' or 'bottom'
    corridors = []
    for pair in range(math.ceil(rooms_y / 2)):
        bands.append((2 * pair, y, y + rd, 'top'))
        corridors.append((y + rd, y + rd + cw))
        y += rd + cw
        if 2 * pair + 1 < rooms_y:
            bands.append((2 * pair + 1, y, y + rd, 'bottom'))
            y += rd
    top = y
    lines.add_h(0.0, 0.0, lobby_w)
    lines.add_v(0.0, 0.0, top)
    lines.add_v(lobby_w, 0.0, LOBBY_DEPTH)
    lines.add_v(width, LOBBY_DEPTH, top)
    lines.add_h(top, 0.0, width)

    # Rooms, their doors, carpet and furniture.
    for row, y0, y1, door_side in bands:
        for col in range(rooms_x):
            x0 = cw + col * rw
            x1 = x0 + rw
            lines.add_h(y0, x0, x1)
            lines.add_h(y1, x0, x1)
            lines.add_v(x0, y0, y1)
            lines.add_v(x1, y0, y1)
            d0 = _snap(x0 + 0.5 + rng.random() * (rw - dw - 1.0))
            door_y = y1 if door_side == 'top' else y0
            lines.cut_h(door_y, d0, d0 + dw)
            room = f'room_{row + 1}{col + 1:02d}'
            inward = -1.0 if door_side == 'top' else 1.0   # +v points into the room

            def to_map(u, v, x0=x0, door_y=door_y, inward=inward):
                return [_snap(x0 + u), _snap(door_y + inward * v)]

            yaw = math.pi / 2 if inward > 0 else -math.pi / 2
            places[room] = to_map(d0 - x0 + dw / 2, 1.2) + [round(yaw, 4)]
            floors.append({'surface': 'carpet', 'polygon': [[x0, y0], [x1, y0], [x1, y1],
                                                            [x0, y1]]})
            if lay.furnish:
                furniture += _furnish(room, rng, rw, rd, to_map)

    # Corridors open onto the spine (x 0..cw) at their west ends.
    for k, (c0, c1) in enumerate(corridors):
        places[f'corridor_{k + 1}'] = [_snap(cw + 1.0), _snap((c0 + c1) / 2), 0.0]
    # The lobby: two pillars and a reception counter.
    for i, px in enumerate((lobby_w / 3, 2 * lobby_w / 3)):
        furniture.append(_rect(f'lobby_pillar_{i + 1}', px - 0.2, 2.8, px + 0.2, 3.2))
    furniture.append({'id': 'reception', 'polygon': _lshape(lobby_w - 2.6, 0.8, 1.8, 1.0,
                                                            0.6, 0.5, mirror=True)})
    places['lobby'] = [_snap(lobby_w / 2), 4.5, math.pi / 2]
    places['entrance'] = [_snap(min(lobby_w / 2, lobby_w - 3.2)), 1.0, math.pi / 2]
    places['start'] = list(places['entrance'])
    places = {k: [round(float(v), 4) for v in p] for k, p in places.items()}

    walls = [{'id': wid, 'points': pts} for wid, pts in lines.segments()] + furniture
    return {
        'name': name or f'office_{rooms_x}x{rooms_y}_s{seed}',
        'description': (f'Generated office floor: {rooms_x * rooms_y} rooms, '
                        f'{len(corridors)} corridors, spine and lobby (seed {seed})'),
        'robot_start': list(places['start']),
        'places': places,
        'walls': walls,
        'floors': floors,
    }


def segment_count(doc: dict) -> int:
    """Wall segments (straight sides) in a map document: what the sizes are measured in."""
    count = 0
    for w in doc['walls']:
        count += len(w['polygon']) if 'polygon' in w else len(w['points']) - 1
    return count


def office_size_for_segments(target: int, seed: int = 0,
                             layout: Optional[OfficeLayout] = None) -> Tuple[int, int]:
    """Return the (rooms_x, rooms_y) nearest a square with about ``target`` segments.

    Among grids within 5 % (or 5 segments) of the target, the squarest wins; if none is that
    close, the closest count wins.
    """
    per_room = 21
    n_est = max(1, round(target / per_room))
    candidates = []
    for ry in range(1, int(math.sqrt(n_est)) * 2 + 3):
        for rx in range(max(1, n_est // ry - 3), min(99, n_est // ry + 3) + 1):
            err = abs(segment_count(office_floor(rx, ry, seed, layout)) - target)
            candidates.append((err, abs(rx - ry), rx, ry))
    tolerance = max(5, 0.05 * target)
    close = [c for c in candidates if c[0] <= tolerance]
    if close:
        _, _, rx, ry = min(close, key=lambda c: (c[1], c[0]))
    else:
        _, _, rx, ry = min(candidates)
    return rx, ry


def placement_problems(m, radius: float) -> List[str]:
    """Why a map's places do not suit a robot of ``radius``: too near a wall, or unreachable.

    Free space is the walls' bounding box less every wall grown by ``radius`` (seed section
    2.5: the robot becomes a point); every place must lie in the same piece of it. The map
    loader's warnings (collinear walls that overlap: a duplicated wall) count as problems
    too, so a generated or shipped map has none.
    """
    from shapely.geometry import box, Point
    from shapely.ops import unary_union

    problems = list(m.warnings)
    walls = unary_union([w.geometry for w in m.walls])
    named = dict(m.places)
    named.setdefault('robot_start', m.robot_start)
    for name, p in named.items():
        clearance = walls.distance(Point(p.x, p.y))
        if clearance < radius or m.point_in_wall(p.x, p.y, radius):
            problems.append(f'place {name} ({p.x:g}, {p.y:g}) is {clearance:.3f} m from a wall '
                            f'(needs {radius} m)')
    x0, y0, x1, y1 = m.bounds()
    free = box(x0 - 1, y0 - 1, x1 + 1, y1 + 1).difference(walls.buffer(radius))
    pieces = list(getattr(free, 'geoms', [free]))
    where = {}
    for name, p in named.items():
        pt = Point(p.x, p.y)
        where[name] = next((i for i, g in enumerate(pieces) if g.covers(pt)), None)
    start_piece = where['robot_start']
    for name, piece in where.items():
        if piece != start_piece:
            problems.append(f'place {name} is not connected to robot_start through free space '
                            f'grown by {radius} m')
    return problems


def validated(doc: dict, source: str = '<generated>'):
    """Parse a generated document with the map loader (raises MapError if it is bad)."""
    return parse_map(doc, source)


def _check(rooms_x: int, rooms_y: int, lay: OfficeLayout) -> None:
    if not (isinstance(rooms_x, int) and isinstance(rooms_y, int)) or rooms_x < 1 or rooms_y < 1:
        raise ValueError(f'rooms_x and rooms_y must be positive integers, got {rooms_x}, '
                         f'{rooms_y}')
    if rooms_x > 99:
        raise ValueError(f'rooms_x {rooms_x} > 99: room numbers have two digits per row')
    if lay.door_width < MIN_DOOR:
        raise ValueError(f'door_width {lay.door_width} m < {MIN_DOOR} m: the robot must fit')
    if lay.corridor_width < MIN_CORRIDOR:
        raise ValueError(f'corridor_width {lay.corridor_width} m < {MIN_CORRIDOR} m')
    if lay.room_width < lay.door_width + 1.0 or lay.room_width < 3.5 or lay.room_depth < 3.5:
        raise ValueError('rooms must be at least 3.5 m x 3.5 m and 1 m wider than the door')


def _snap(v: float) -> float:
    """Round to 5 cm so generated coordinates read like a floor plan."""
    return round(round(v / 0.05) * 0.05, 3)


def _rect(wid: str, x0: float, y0: float, x1: float, y1: float) -> dict:
    return {'id': wid, 'polygon': [[_snap(x0), _snap(y0)], [_snap(x1), _snap(y0)],
                                   [_snap(x1), _snap(y1)], [_snap(x0), _snap(y1)]]}


def _lshape(u: float, v: float, length: float, depth: float, leg: float, leg_depth: float,
            mirror: bool = False) -> List[List[float]]:
    """Return an L-shaped desk outline: a top ``length`` x ``depth`` whose leg points to -v."""
    pts = [(0, 0), (leg, 0), (leg, leg_depth), (length, leg_depth), (length, depth), (0, depth)]
    if mirror:
        pts = [(length - a, b) for a, b in reversed(pts)]
    return [[_snap(u + a), _snap(v + b)] for a, b in pts]


def _furnish(room: str, rng: random.Random, rw: float, rd: float, to_map) -> List[dict]:
    """Desk, chair, bookcase (and sometimes a table) in the back half of a room."""
    m = FURNITURE_MARGIN
    left = rng.random() < 0.5
    a = m + rng.random() * 0.4 if left else rw - m - 1.6 - rng.random() * 0.4
    v0 = rd - m - 1.1
    desk = _lshape(a, v0, 1.6, 1.1, 0.6, 0.5, mirror=not left)
    chair_u = a + 0.9 if left else a + 0.25
    items = [
        {'id': f'{room}_desk', 'polygon': [to_map(u, v) for u, v in desk]},
        {'id': f'{room}_chair', 'polygon': [to_map(u, v) for u, v in (
            (chair_u, v0 + 0.05), (chair_u + 0.45, v0 + 0.05), (chair_u + 0.45, v0 + 0.4),
            (chair_u, v0 + 0.4))]},
    ]
    b = rw - m - 0.4 if left else m
    items.append({'id': f'{room}_bookcase', 'polygon': [to_map(u, v) for u, v in (
        (b, rd - m - 1.2), (b + 0.4, rd - m - 1.2), (b + 0.4, rd - m), (b, rd - m))]})
    if rng.random() < 1 / 3:
        desk_end = a + 1.6 if left else b + 0.4
        other = b if left else a
        cu, cv, r = (desk_end + other) / 2, rd - m - 0.9, 0.45
        if other - desk_end >= 2 * r + 2 * 0.3:
            octagon = [(cu + r * math.cos(math.pi / 8 + k * math.pi / 4),
                        cv + r * math.sin(math.pi / 8 + k * math.pi / 4)) for k in range(8)]
            items.append({'id': f'{room}_table', 'polygon': [
                [round(p, 3) for p in to_map(u, v)] for u, v in octagon]})
    return items


class _Lines:
    """Axis-aligned wall lines as interval sets, with door cuts, split at every junction."""

    def __init__(self):
        self.h: Dict[float, List[Interval]] = defaultdict(list)
        self.v: Dict[float, List[Interval]] = defaultdict(list)
        self.h_cuts: Dict[float, List[Interval]] = defaultdict(list)
        self.v_cuts: Dict[float, List[Interval]] = defaultdict(list)

    def add_h(self, y, x0, x1):
        self.h[_snap(y)].append((_snap(min(x0, x1)), _snap(max(x0, x1))))

    def add_v(self, x, y0, y1):
        self.v[_snap(x)].append((_snap(min(y0, y1)), _snap(max(y0, y1))))

    def cut_h(self, y, x0, x1):
        self.h_cuts[_snap(y)].append((_snap(x0), _snap(x1)))

    def segments(self) -> List[Tuple[str, List[List[float]]]]:
        """Every wall piece as (id, [[x, y], [x, y]]), horizontal ones first."""
        h = {c: _subtract(_merge(iv), self.h_cuts.get(c, [])) for c, iv in self.h.items()}
        v = {c: _subtract(_merge(iv), self.v_cuts.get(c, [])) for c, iv in self.v.items()}
        out = []
        for c in sorted(h):
            joints = {x for x, ivs in v.items() for a, b in ivs if a - EPS <= c <= b + EPS}
            for a, b in _split(h[c], joints):
                out.append((f'wall_h{len(out):04d}', [[a, c], [b, c]]))
        n_h = len(out)
        for c in sorted(v):
            joints = {y for y, ivs in h.items() for a, b in ivs if a - EPS <= c <= b + EPS}
            for a, b in _split(v[c], joints):
                out.append((f'wall_v{len(out) - n_h:04d}', [[c, a], [c, b]]))
        return out


def _merge(intervals: List[Interval]) -> List[Interval]:
    out: List[List[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + EPS:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def _subtract(intervals: List[Interval], cuts: List[Interval]) -> List[Interval]:
    out = list(intervals)
    for c0, c1 in cuts:
        nxt = []
        for a, b in out:
            if c1 <= a or c0 >= b:
                nxt.append((a, b))
                continue
            if c0 - a > EPS:
                nxt.append((a, c0))
            if b - c1 > EPS:
                nxt.append((c1, b))
        out = nxt
    return out


def _split(intervals: List[Interval], joints) -> List[Interval]:
    out = []
    for a, b in intervals:
        cuts = sorted(j for j in joints if a + EPS < j < b - EPS)
        edges = [a] + cuts + [b]
        out += [(edges[i], edges[i + 1]) for i in range(len(edges) - 1)]
    return out
