"""Where the package's data lives: the installed share directory, or the source tree.

Parameters such as ``map`` and ``robot`` accept a path or a bare file name; a bare name is
looked up under ``maps/`` or ``config/`` of the package (docs/design.md).
"""

import os
from pathlib import Path

PACKAGE = 'bumpers_ros'
DEFAULT_MAP = 'second_left.yaml'
DEFAULT_ROBOT = 'robot.yaml'
DEFAULT_PLAN_LIBRARY = 'plan_library.yaml'


def share_dir() -> Path:
    """Return the package's share directory (installed) or the source checkout root."""
    source_root = Path(__file__).resolve().parent.parent
    if (source_root / 'maps').is_dir() and (source_root / 'package.xml').is_file():
        return source_root
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE))
    except (ImportError, LookupError, ValueError):
        return source_root


def resolve(name: str, folder: str) -> Path:
    """Turn a parameter value into a file path: an existing path, or a name under `folder`."""
    path = Path(os.path.expanduser(str(name)))
    if path.is_file():
        return path
    candidate = share_dir() / folder / path
    if candidate.is_file():
        return candidate
    return path


def map_path(name: str = DEFAULT_MAP) -> Path:
    """Resolve a map parameter (path or name in ``maps/``)."""
    if name and not str(name).endswith(('.yaml', '.yml')) and not Path(name).exists():
        name = f'{name}.yaml'
    return resolve(name or DEFAULT_MAP, 'maps')


def config_path(name: str) -> Path:
    """Resolve a configuration file parameter (path or name in ``config/``)."""
    return resolve(name, 'config')
