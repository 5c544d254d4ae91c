"""The route planner's settings, read from ``config/route_planner.yaml`` (the one place).

Every key is required and checked: a bad file is refused with the file, the entry and why.
"""

from dataclasses import dataclass, fields
import math
from pathlib import Path
from typing import Optional

import yaml

from bumpers_ros.paths import config_path
from bumpers_ros.route.regions import TypingRules

DEFAULT_FILE = 'route_planner.yaml'


class SettingsError(ValueError):
    """The settings file is malformed: names the file, the entry and the reason."""

    def __init__(self, source: str, entry: str, reason: str):
        super().__init__(f'{source}: {entry}: {reason}')


@dataclass(frozen=True)
class SearchWeights:
    """Costs of the conduit search: the five rules of seed section 2.5.1."""

    weight_1f: float
    weight_2f: float
    weight_3f: float
    weight_0f: float
    unoriented: float
    region_change: float
    v_region_change: float
    wall_change: float
    end_not_3f: float
    narrow_width: float
    narrow_weight: float
    narrow_portal: float
    heuristic_weight: float
    max_expansions: float


@dataclass(frozen=True)
class RouteOptions:
    """How the route is cut into segments and how landmarks are looked for."""

    min_run: float
    turn_deg: float
    opening_depth: float
    look_ahead_factor: float
    sample_step: float


@dataclass(frozen=True)
class Settings:
    """All of the route planner's settings."""

    resolution: float
    min_v_region_area: float
    typing: TypingRules
    search: SearchWeights
    route: RouteOptions
    max_cells: float = 4e6


def load_settings(path=None) -> Settings:
    """Read and check the settings file (default: the installed config/route_planner.yaml)."""
    path = Path(path) if path else config_path(DEFAULT_FILE)
    source = str(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SettingsError(source, 'file', f'cannot be read ({exc.strerror or exc})') from None
    except yaml.YAMLError as exc:
        raise SettingsError(source, 'file', f'is not valid YAML ({exc})') from None
    if not isinstance(data, dict):
        raise SettingsError(source, 'file', 'must be a mapping of sections')

    def section(name: str) -> dict:
        sec = data.get(name)
        if not isinstance(sec, dict):
            raise SettingsError(source, name, 'missing section')
        return sec

    def number(sec: dict, where: str, key: str, positive: bool = False) -> float:
        if key not in sec:
            raise SettingsError(source, f'{where}.{key}', 'missing')
        v = sec[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SettingsError(source, f'{where}.{key}', f'{v!r} is not a finite number')
        if v < 0 or (positive and v == 0):
            raise SettingsError(source, f'{where}.{key}',
                                f'{v!r} must be {"positive" if positive else "non-negative"}')
        return float(v)

    def flag(sec: dict, where: str, key: str) -> bool:
        if key not in sec:
            raise SettingsError(source, f'{where}.{key}', 'missing')
        if not isinstance(sec[key], bool):
            raise SettingsError(source, f'{where}.{key}', f'{sec[key]!r} is not true or false')
        return sec[key]

    def build(cls, name: str, positive=()):
        sec = section(name)
        known = {f.name: f.type for f in fields(cls)}
        unknown = sorted(set(sec) - set(known))
        if unknown:
            raise SettingsError(source, name, f'unknown key(s) {", ".join(unknown)}')
        return cls(**{k: flag(sec, name, k) if kind in (bool, 'bool')
                      else number(sec, name, k, k in positive) for k, kind in known.items()})

    raster = section('raster')
    unknown = sorted(set(raster) - {'resolution', 'min_v_region_area', 'max_cells'})
    if unknown:
        raise SettingsError(source, 'raster', f'unknown key(s) {", ".join(unknown)}')
    resolution = number(raster, 'raster', 'resolution', positive=True)
    min_area = number(raster, 'raster', 'min_v_region_area')
    max_cells = number(raster, 'raster', 'max_cells', positive=True)
    typing = build(TypingRules, 'regions', positive={'long_wall_factor'})
    search = build(SearchWeights, 'search',
                   positive={'weight_1f', 'weight_2f', 'weight_3f', 'weight_0f',
                             'max_expansions'})
    route = build(RouteOptions, 'route', positive={'sample_step', 'look_ahead_factor'})
    return Settings(resolution, min_area, typing, search, route, max_cells)


def settings_or_default(settings: Optional[Settings]) -> Settings:
    """Return the given settings, or those of the package's default file."""
    return settings if settings is not None else load_settings()
