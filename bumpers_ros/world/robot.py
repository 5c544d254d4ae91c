"""The robot description in ``config/robot.yaml`` (seed section 2.2, docs/simulator.md).

The loader keeps the document as nested read-only attributes so every module reads the same
numbers; derived values (``sonar.d_max``) are computed here, once.
"""

import math
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import yaml


class RobotConfigError(ValueError):
    """The robot file is malformed: names the file, the entry and the reason."""

    def __init__(self, source: str, entry: str, reason: str):
        self.source, self.entry, self.reason = source, entry, reason
        super().__init__(f'{source}: {entry}: {reason}')


class Section:
    """Read-only attribute view of one mapping of the robot file."""

    def __init__(self, data: Mapping[str, Any], path: str):
        self._data = MappingProxyType(dict(data))
        self._path = path

    def __getattr__(self, name: str):
        if name.startswith('_'):
            raise AttributeError(name)
        try:
            value = self._data[name]
        except KeyError:
            raise AttributeError(f'robot config has no {self._path}{name}') from None
        return Section(value, f'{self._path}{name}.') if isinstance(value, Mapping) else value

    def get(self, name: str, default=None):
        value = self._data.get(name, default)
        return Section(value, f'{self._path}{name}.') if isinstance(value, Mapping) else value

    def keys(self):
        return self._data.keys()

    def as_dict(self) -> dict:
        return {k: (v.as_dict() if isinstance(v, Section) else v) for k, v in self._data.items()}


class RobotConfig(Section):
    """The whole robot file; ``radius`` and ``d_max`` are the two numbers planners need."""

    def __init__(self, data: Mapping[str, Any], source: str):
        super().__init__(data, '')
        self._source = source

    @property
    def source(self) -> str:
        return self._source

    @property
    def radius(self) -> float:
        """Body radius R (m): the planners grow walls by it."""
        return float(self.body.radius)

    @property
    def d_max(self) -> float:
        """D_max = H / sin(phi) (seed section 2.2.2), in metres."""
        return self.sonar.height / math.sin(math.radians(self.sonar.half_angle_deg))


REQUIRED = {
    'body': ('radius', 'wheelbase'),
    'drive': ('speeds',),
    'sonar': ('height', 'half_angle_deg'),
}


def load_robot(path) -> RobotConfig:
    """Load and check the robot YAML; every error names the file, entry and reason."""
    source = str(path)
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise RobotConfigError(source, 'file', f'cannot be read ({exc.strerror or exc})') from None
    except yaml.YAMLError as exc:
        raise RobotConfigError(source, 'file', f'is not valid YAML ({exc})') from None
    return parse_robot(data, source)


def parse_robot(data, source: str = '<robot>') -> RobotConfig:
    """Check a robot document already parsed from YAML (tests build variants this way)."""
    if not isinstance(data, dict):
        raise RobotConfigError(source, 'file', 'must be a mapping of sections')
    for section, keys in REQUIRED.items():
        if not isinstance(data.get(section), dict):
            raise RobotConfigError(source, section, 'missing section')
        for key in keys:
            if key not in data[section]:
                raise RobotConfigError(source, f'{section}.{key}', 'missing')
    for entry in ('body.radius', 'body.wheelbase', 'sonar.height', 'sonar.half_angle_deg'):
        section, key = entry.split('.')
        v = data[section][key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise RobotConfigError(source, entry, f'{v!r} must be a positive number')
    if not 0 < data['sonar']['half_angle_deg'] < 90:
        raise RobotConfigError(source, 'sonar.half_angle_deg', 'must lie between 0 and 90')
    return RobotConfig(data, source)
