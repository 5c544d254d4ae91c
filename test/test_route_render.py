"""The map picture (issue 8): render_map draws regions, a route, paths and hits to a PNG."""

from bumpers_ros.paths import config_path, map_path
from bumpers_ros.route.planner import RoutePlanner
from bumpers_ros.route.render import main, render_map, segment_label
from bumpers_ros.world import load_map, load_robot

ROBOT = load_robot(config_path('robot.yaml'))
PNG = b'\x89PNG\r\n\x1a\n'


def test_render_map_draws_a_route_paths_and_hits(tmp_path):
    pl = RoutePlanner(load_map(map_path('hall_132')), ROBOT.radius, ROBOT.d_max)
    route = pl.plan((2.0, 2.0), (18.0, 2.0))
    out = render_map(pl, tmp_path / 'hall.png', route=route,
                     paths={'believed': [(2.0, 2.0), (10.0, 2.1), (17.9, 2.0)],
                            'true': [(2.0, 2.0), (10.0, 1.9), (18.0, 2.05)]},
                     hits=[(10.0, 1.0), (12.0, 1.0)], width_px=500)
    data = out.read_bytes()
    assert data.startswith(PNG) and 5_000 < len(data) < 300_000
    assert int.from_bytes(data[16:20], 'big') == 500          # the picture's width
    assert segment_label(route.segments[1]).startswith('1: 2F follow_wall right south')


def test_render_command_line(tmp_path, capsys):
    out = tmp_path / 'sl.png'
    assert main(['second_left', '--route', 'start', 'lab', '-o', str(out), '--width', '400']) == 0
    assert out.read_bytes().startswith(PNG)
    printed = capsys.readouterr().out
    assert 'opening left #2' in printed
    assert main(['second_left', '--route', 'start', 'nowhere', '-o', str(out)]) == 2
    assert 'nowhere' in capsys.readouterr().err
    assert main(['second_left', '--route', 'start', '15,8', '-o', str(out)]) == 2
    assert 'outside_building' in capsys.readouterr().err
    bad = tmp_path / 'bad.yaml'
    bad.write_text('walls: 3\n')
    assert main([str(bad), '-o', str(out)]) == 2
