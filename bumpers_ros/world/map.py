"""The map model: walls, places, floor patches and uncertain groups (docs/maps.md).

A map is the robot's belief about the building (seed sections 2.2.2, 2.3): walls are
polylines or polygons whose every side is explicit; ``uncertain`` groups say that part of
the building is only known within bounds. The simulator builds one true world from the
nominal map with :meth:`Map.with_amounts`; the planners keep the nominal map and the bounds.
"""

from dataclasses import dataclass, field, replace
from functools import cached_property
import math
from pathlib import Path
from typing import Dict, Iterable, List, Mapping, NamedTuple, Optional, Sequence, Tuple

from shapely.geometry import LinearRing, LineString, MultiPoint, Point, Polygon
from shapely.strtree import STRtree
import yaml

Point2 = Tuple[float, float]

TOP_KEYS = {'name', 'description', 'robot_start', 'places', 'walls', 'floors', 'uncertain',
            'default_surface'}
WALL_KEYS = {'id', 'points', 'polygon', 'specular', 'note'}
FLOOR_KEYS = {'surface', 'polygon'}
UNCERTAIN_KEYS = {'name', 'area', 'shift', 'range', 'note'}
ON_WALL_TOLERANCE = 0.01   # m: a place this close to a wall line counts as inside it


class MapError(ValueError):
    """A map file is malformed: names the file, the entry and the reason."""

    def __init__(self, source: str, entry: str, reason: str):
        self.source = source
        self.entry = entry
        self.reason = reason
        super().__init__(f'{source}: {entry}: {reason}')


class Pose2D(NamedTuple):
    """A planar pose in the ``map`` frame (m, m, rad)."""

    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class Edge:
    """One straight side of a wall: the unit the sonar sees and the V-areas are built on."""

    wall_id: str
    index: int
    a: Point2
    b: Point2

    @property
    def id(self) -> str:
        return f'{self.wall_id}:{self.index}'

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)

    @property
    def line(self) -> LineString:
        return LineString([self.a, self.b])


@dataclass(frozen=True)
class Wall:
    """A wall or obstacle: an open polyline (``points``) or a closed polygon."""

    id: str
    points: Tuple[Point2, ...]
    closed: bool = False
    specular: bool = False

    @property
    def geometry(self):
        """Shapely geometry: a Polygon for closed walls, a LineString otherwise."""
        return Polygon(self.points) if self.closed else LineString(self.points)

    def edges(self) -> List[Edge]:
        """List the wall's straight sides, in order (closed walls include the closing side)."""
        pts = list(self.points) + ([self.points[0]] if self.closed else [])
        return [Edge(self.id, i, pts[i], pts[i + 1]) for i in range(len(pts) - 1)]


@dataclass(frozen=True)
class Floor:
    """A patch of floor surface (tile by default); the surface sets coasting and floor echo."""

    surface: str
    polygon: Tuple[Point2, ...]

    @property
    def geometry(self) -> Polygon:
        return Polygon(self.polygon)


@dataclass(frozen=True)
class UncertainGroup:
    """Vertices and places inside ``area`` move together by ``amount * shift``."""

    name: str
    area: Tuple[Point2, ...]
    shift: Point2
    range: Tuple[float, float]

    @property
    def geometry(self) -> Polygon:
        return Polygon(self.area)

    def contains(self, p: Sequence[float]) -> bool:
        """Tell whether a point lies inside (or on the border of) the group's area."""
        return self.geometry.covers(Point(p[0], p[1]))


@dataclass(frozen=True)
class Map:
    """A validated map; build one with :func:`load_map` or :func:`parse_map`."""

    name: str
    source: str
    robot_start: Pose2D
    places: Mapping[str, Pose2D]
    walls: Tuple[Wall, ...]
    floors: Tuple[Floor, ...] = ()
    uncertain: Tuple[UncertainGroup, ...] = ()
    default_surface: str = 'tile'
    description: str = ''
    amounts: Mapping[str, float] = field(default_factory=dict)
    warnings: Tuple[str, ...] = ()     # entries that load but are likely mistakes

    def edges(self) -> List[Edge]:
        """Every straight wall side in the map."""
        return [e for w in self.walls for e in w.edges()]

    def wall(self, wall_id: str) -> Wall:
        """Look a wall up by its id."""
        for w in self.walls:
            if w.id == wall_id:
                return w
        raise KeyError(wall_id)

    def bounds(self) -> Tuple[float, float, float, float]:
        """(min_x, min_y, max_x, max_y) of all walls."""
        xs = [p[0] for w in self.walls for p in w.points]
        ys = [p[1] for w in self.walls for p in w.points]
        return min(xs), min(ys), max(xs), max(ys)

    def surface_at(self, x: float, y: float) -> str:
        """Return the floor surface under a point (the last patch that covers it wins)."""
        surface = self.default_surface
        pt = Point(x, y)
        for f in self.floors:
            if f.geometry.covers(pt):
                surface = f.surface
        return surface

    def group(self, name: str) -> UncertainGroup:
        """Look an uncertain group up by its name."""
        for g in self.uncertain:
            if g.name == name:
                return g
        raise KeyError(name)

    def displacement(self, p: Sequence[float], amounts: Mapping[str, float]) -> Point2:
        """How far a point moves when each group is shifted by its amount."""
        dx = dy = 0.0
        for g in self.uncertain:
            if g.contains(p):
                a = float(amounts.get(g.name, 0.0))
                dx += a * g.shift[0]
                dy += a * g.shift[1]
        return dx, dy

    def with_amounts(self, amounts: Mapping[str, float]) -> 'Map':
        """Return the world with each uncertain group moved by its amount (docs/maps.md).

        Walls crossing a group's border stretch, walls inside it translate, places move.
        """
        for name, a in amounts.items():
            if name not in {g.name for g in self.uncertain}:
                known = ', '.join(g.name for g in self.uncertain) or 'none'
                raise MapError(self.source, f'uncertain {name}', f'no such group (known: {known})')
            g = self.group(name)
            lo, hi = g.range
            if not lo - 1e-9 <= a <= hi + 1e-9:
                raise MapError(self.source, f'uncertain {name}',
                               f'amount {a} is outside its range [{lo}, {hi}]')

        def move(p):
            dx, dy = self.displacement(p, amounts)
            return (p[0] + dx, p[1] + dy)

        def move_pose(p: Pose2D) -> Pose2D:
            x, y = move(p[:2])
            return Pose2D(x, y, p.yaw)

        walls = tuple(replace(w, points=tuple(move(p) for p in w.points)) for w in self.walls)
        places = {k: move_pose(v) for k, v in self.places.items()}
        return replace(self, walls=walls, places=places, robot_start=move_pose(self.robot_start),
                       amounts=dict(amounts))

    def obstacles(self):
        """All walls as one shapely geometry (for distance and containment queries)."""
        from shapely.ops import unary_union
        return unary_union([w.geometry for w in self.walls])

    @cached_property
    def _wall_index(self) -> STRtree:
        """Index the walls once per map: large generated maps have thousands."""
        return STRtree([w.geometry for w in self.walls])

    def point_in_wall(self, x: float, y: float, clearance: float = ON_WALL_TOLERANCE) -> bool:
        """Tell whether a point is inside a closed wall or within ``clearance`` of any wall."""
        pt = Point(x, y)
        near = self._wall_index.query(pt, predicate='dwithin', distance=max(clearance, 0.0))
        for w in (self.walls[i] for i in near):
            geom = w.geometry
            if (w.closed and geom.covers(pt)) or geom.distance(pt) < clearance:
                return True
        return False

    def resolve_place(self, spec: str) -> Pose2D:
        """Parse a goal or start written as a place name or as ``X,Y`` or ``X,Y,YAW``."""
        text = str(spec).strip()
        if text in self.places:
            return self.places[text]
        parts = text.split(',')
        try:
            values = [float(v) for v in parts]
        except ValueError:
            values = []
        if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
            known = ', '.join(sorted(self.places)) or 'none'
            raise MapError(self.source, f'place {text!r}',
                           f'not a place name (known: {known}) nor X,Y[,YAW]')
        return Pose2D(*values)


def load_map(path, amounts: Optional[Mapping[str, float]] = None) -> Map:
    """Load and validate a map YAML file; with ``amounts``, return that true world."""
    source = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise MapError(source, 'file', f'cannot be read ({exc.strerror or exc})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MapError(source, 'file', f'is not valid YAML ({exc})') from None
    m = parse_map(data, source)
    return m.with_amounts(amounts) if amounts else m


def parse_map(data, source: str = '<map>') -> Map:
    """Validate a map document already parsed from YAML (see docs/maps.md)."""
    if not isinstance(data, dict):
        raise MapError(source, 'file', 'must be a mapping with at least "walls"')
    _no_unknown(data, TOP_KEYS, source, 'map')
    name = str(data.get('name') or Path(source).stem)

    walls = _parse_walls(data.get('walls'), source)
    floors_raw = data.get('floors') or []
    if not isinstance(floors_raw, list):
        raise MapError(source, 'floors', 'must be a list of floor patches')
    floors = tuple(_parse_floor(i, f, source) for i, f in enumerate(floors_raw))
    groups = _parse_uncertain(data.get('uncertain') or [], source)

    places_raw = data.get('places') or {}
    if not isinstance(places_raw, dict):
        raise MapError(source, 'places', 'must be a mapping of name to [x, y] or [x, y, yaw]')
    places = {str(k): _pose(v, source, f'places.{k}') for k, v in places_raw.items()}
    if 'robot_start' in data:
        start = _pose(data['robot_start'], source, 'robot_start')
    elif 'start' in places:
        start = places['start']
    else:
        raise MapError(source, 'robot_start', 'missing (and no place named "start")')

    surface = data.get('default_surface', 'tile')
    if not isinstance(surface, str) or not surface:
        raise MapError(source, 'default_surface', 'must be a surface name such as tile')

    m = Map(name=name, source=source, robot_start=start, places=places, walls=walls,
            floors=floors, uncertain=groups, default_surface=surface,
            description=str(data.get('description', '')),
            warnings=tuple(f'{source}: {w}' for w in collinear_overlaps(walls)))
    for entry, pose in [('robot_start', start)] + [(f'places.{k}', v) for k, v in places.items()]:
        if m.point_in_wall(pose.x, pose.y):
            raise MapError(source, entry, f'({pose.x:g}, {pose.y:g}) lies inside a wall')
    return m


def collinear_overlaps(walls: Sequence[Wall], tolerance: float = 1e-3) -> List[str]:
    """Describe every pair of walls with collinear sides that overlap or repeat each other.

    Such walls load (the route planner merges them into one line), but they are usually a
    copy-and-paste slip, and a duplicate would otherwise count as a second wall for typing.
    """
    buckets: Dict[Tuple[int, int], List[Tuple[int, Edge, float, float]]] = {}
    for k, w in enumerate(walls):
        for e in w.edges():
            length = e.length
            ang = math.atan2(e.b[1] - e.a[1], e.b[0] - e.a[0]) % math.pi
            if ang > math.pi - tolerance:
                ang -= math.pi
            ux, uy = math.cos(ang), math.sin(ang)
            off = -uy * e.a[0] + ux * e.a[1]
            t0, t1 = sorted((ux * e.a[0] + uy * e.a[1], ux * e.b[0] + uy * e.b[1]))
            if length > tolerance:
                key = (int(math.floor(ang / tolerance)), int(math.floor(off / tolerance)))
                buckets.setdefault(key, []).append((k, e, t0, t1))
    out, seen = [], set()
    for (ka, ko), items in buckets.items():
        near = [it for da in (-1, 0, 1) for do in (-1, 0, 1)
                for it in buckets.get((ka + da, ko + do), ())]
        for k, e, t0, t1 in items:
            for k2, e2, s0, s1 in near:
                pair = tuple(sorted((e.id, e2.id)))
                if e2 is e or pair in seen or (k == k2 and walls[k].closed):
                    continue
                overlap = min(t1, s1) - max(t0, s0)
                if overlap > tolerance:
                    seen.add(pair)
                    out.append(f'walls {walls[k].id} and {walls[k2].id}: sides {e.id} and '
                               f'{e2.id} are collinear and overlap by {overlap:.3f} m '
                               f'(merged into one wall for planning)')
    return sorted(out)


def _no_unknown(entry: dict, allowed: Iterable[str], source: str, where: str) -> None:
    unknown = sorted(set(map(str, entry)) - set(allowed))
    if unknown:
        raise MapError(source, where, f'unknown key(s) {", ".join(unknown)}; '
                       f'allowed: {", ".join(sorted(allowed))}')


def _number(v, source: str, entry: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise MapError(source, entry, f'{v!r} is not a finite number')
    return float(v)


def _points(raw, source: str, entry: str, minimum: int) -> Tuple[Point2, ...]:
    if not isinstance(raw, (list, tuple)) or len(raw) < minimum:
        raise MapError(source, entry, f'needs a list of at least {minimum} [x, y] points')
    pts = []
    for i, p in enumerate(raw):
        if not isinstance(p, (list, tuple)) or len(p) != 2:
            raise MapError(source, f'{entry}[{i}]', f'{p!r} is not an [x, y] point')
        where = f'{entry}[{i}]'
        pts.append((_number(p[0], source, where), _number(p[1], source, where)))
    for i in range(len(pts) - 1):
        if math.dist(pts[i], pts[i + 1]) < 1e-9:
            raise MapError(source, f'{entry}[{i + 1}]', 'repeats the point before it')
    return tuple(pts)


def _simple_polygon(raw, source: str, entry: str) -> Tuple[Point2, ...]:
    pts = _points(raw, source, entry, 3)
    if math.dist(pts[0], pts[-1]) < 1e-9:
        pts = pts[:-1]
    if len(pts) < 3:
        raise MapError(source, entry, 'needs at least 3 distinct corners')
    if MultiPoint(pts).convex_hull.area < 1e-9:
        raise MapError(source, entry, 'polygon has no area')
    ring = LinearRing(pts)
    if not ring.is_simple:
        raise MapError(source, entry, 'polygon crosses itself')
    if Polygon(pts).area < 1e-9:
        raise MapError(source, entry, 'polygon has no area')
    return pts


def _pose(v, source: str, entry: str) -> Pose2D:
    if not isinstance(v, (list, tuple)) or len(v) not in (2, 3):
        raise MapError(source, entry, f'{v!r} is not [x, y] or [x, y, yaw]')
    return Pose2D(*(_number(x, source, entry) for x in v))


def _parse_walls(raw, source: str) -> Tuple[Wall, ...]:
    if not raw:
        raise MapError(source, 'walls', 'the map has no walls')
    if not isinstance(raw, list):
        raise MapError(source, 'walls', 'must be a list of walls')
    walls, seen = [], set()
    for i, w in enumerate(raw):
        if not isinstance(w, dict):
            raise MapError(source, f'walls[{i}]', 'must be a mapping with id and points/polygon')
        wid = str(w.get('id', f'w{i}'))
        entry = f'walls[{i}] ({wid})'
        _no_unknown(w, WALL_KEYS, source, entry)
        if wid in seen:
            raise MapError(source, entry, f'duplicate wall id {wid!r}')
        seen.add(wid)
        if ('points' in w) == ('polygon' in w):
            raise MapError(source, entry, 'needs exactly one of "points" or "polygon"')
        if 'polygon' in w:
            pts, closed = _simple_polygon(w['polygon'], source, f'{entry}.polygon'), True
        else:
            pts, closed = _points(w['points'], source, f'{entry}.points', 2), False
            if len(pts) > 2 and not LineString(pts).is_simple:
                raise MapError(source, f'{entry}.points', 'polyline crosses itself')
        specular = w.get('specular', False)
        if not isinstance(specular, bool):
            raise MapError(source, f'{entry}.specular', 'must be true or false')
        walls.append(Wall(wid, pts, closed, specular))
    return tuple(walls)


def _parse_floor(i: int, f, source: str) -> Floor:
    entry = f'floors[{i}]'
    if not isinstance(f, dict):
        raise MapError(source, entry, 'must be a mapping with surface and polygon')
    _no_unknown(f, FLOOR_KEYS, source, entry)
    surface = f.get('surface')
    if not isinstance(surface, str) or not surface:
        raise MapError(source, f'{entry}.surface', 'must be a surface name such as carpet')
    return Floor(surface, _simple_polygon(f.get('polygon'), source, f'{entry}.polygon'))


def _parse_uncertain(raw, source: str) -> Tuple[UncertainGroup, ...]:
    if not isinstance(raw, list):
        raise MapError(source, 'uncertain', 'must be a list of groups')
    groups: Dict[str, UncertainGroup] = {}
    for i, g in enumerate(raw):
        if not isinstance(g, dict):
            raise MapError(source, f'uncertain[{i}]', 'must be a mapping')
        name = str(g.get('name', f'group{i}'))
        entry = f'uncertain[{i}] ({name})'
        _no_unknown(g, UNCERTAIN_KEYS, source, entry)
        if name in groups:
            raise MapError(source, entry, f'duplicate group name {name!r}')
        area = _simple_polygon(g.get('area'), source, f'{entry}.area')
        shift = g.get('shift')
        if not isinstance(shift, (list, tuple)) or len(shift) != 2:
            raise MapError(source, f'{entry}.shift', 'must be a unit vector [dx, dy]')
        sx, sy = (_number(v, source, f'{entry}.shift') for v in shift)
        if abs(math.hypot(sx, sy) - 1.0) > 1e-6:
            raise MapError(source, f'{entry}.shift',
                           f'[{sx:g}, {sy:g}] is not a unit vector '
                           f'(length {math.hypot(sx, sy):g})')
        rng = g.get('range')
        if not isinstance(rng, (list, tuple)) or len(rng) != 2:
            raise MapError(source, f'{entry}.range', 'must be [min, max] in metres')
        lo, hi = (_number(v, source, f'{entry}.range') for v in rng)
        if lo > hi:
            raise MapError(source, f'{entry}.range', f'[{lo:g}, {hi:g}] is inverted (min > max)')
        groups[name] = UncertainGroup(name, area, (sx, sy), (lo, hi))
    return tuple(groups.values())
