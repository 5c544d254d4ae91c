"""The install tree is what a ROS install expects (docs/design.md).

After ``make build`` (colcon --merge-install into install/), ``ros2 run bumpers_ros <exe>``
and ``ros2 launch bumpers_ros ...`` must find everything: the ament resource index marker,
the share directory with package.xml, config/, maps/ and launch/, and one executable in
lib/bumpers_ros/ for every entry point that exists so far.
"""

import os
from pathlib import Path
import re
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALL = Path(os.environ.get('BUMPERS_INSTALL', ROOT / 'install'))
SHARE = INSTALL / 'share' / 'bumpers_ros'
LIB = INSTALL / 'lib' / 'bumpers_ros'
# docs/design.md: the executables `ros2 run bumpers_ros <exe>` must find.
DESIGN_EXECUTABLES = ['simulator', 'route_planner', 'plan_instantiator', 'task_scheduler',
                      'robot_interpreter', 'bringup', 'schedule', 'navigate']

pytestmark = pytest.mark.skipif(
    not (INSTALL / 'setup.bash').is_file(),
    reason='install/ does not exist: run `make build` first (`make test` builds it)')


def console_scripts():
    """Map each console_scripts name in setup.py to its module's source file."""
    text = (ROOT / 'setup.py').read_text()
    found = re.findall(r"'(\w+)\s*=\s*([\w.]+):(\w+)'", text)
    return {exe: ROOT / (module.replace('.', '/') + '.py') for exe, module, _ in found}


def entry_module(exe):
    """Return the source file of an executable (setup.py's entry point, else nodes/<exe>.py)."""
    return console_scripts().get(exe, ROOT / 'bumpers_ros' / 'nodes' / f'{exe}.py')


def test_package_is_in_the_ament_resource_index():
    marker = INSTALL / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'bumpers_ros'
    assert marker.is_file()


def test_share_directory_has_package_xml_config_maps_and_launch():
    assert (SHARE / 'package.xml').is_file()
    assert '<name>bumpers_ros</name>' in (SHARE / 'package.xml').read_text()
    for folder in ('config', 'maps', 'launch'):
        source = ROOT / folder
        if not source.is_dir():
            continue
        expected = {p.relative_to(source) for p in source.rglob('*')
                    if p.is_file() and '__pycache__' not in p.parts}
        installed = {p.relative_to(SHARE / folder) for p in (SHARE / folder).rglob('*')
                     if p.is_file()}
        assert expected <= installed, f'{folder}/ missing {sorted(map(str, expected - installed))}'
    assert {'hall_132.yaml', 'second_left.yaml', 'gymnasium.yaml', 'office.yaml'} <= {
        p.name for p in (SHARE / 'maps').glob('*.yaml')}
    assert (SHARE / 'config' / 'robot.yaml').is_file()


@pytest.mark.parametrize('exe', DESIGN_EXECUTABLES)
def test_design_executable_is_installed_once_its_module_exists(exe):
    if not entry_module(exe).is_file():
        pytest.skip(f'{exe}: its entry point module {entry_module(exe).relative_to(ROOT)} '
                    'does not exist yet')
    assert exe in console_scripts(), f'{exe} has a module but no console_scripts line'
    path = LIB / exe
    assert path.is_file(), f'{path} missing: `ros2 run bumpers_ros {exe}` would fail'
    assert os.access(path, os.X_OK), f'{path} is not executable'


def test_every_console_script_with_a_module_is_installed():
    for exe, module in console_scripts().items():
        if module.is_file():
            assert os.access(LIB / exe, os.X_OK), exe


def test_ament_index_finds_the_share_directory():
    env = dict(os.environ, AMENT_PREFIX_PATH=str(INSTALL))
    code = ('from ament_index_python.packages import get_package_share_directory as g; '
            "print(g('bumpers_ros'))")
    result = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                            text=True, timeout=30, cwd='/')
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()).resolve() == SHARE.resolve()
