"""Small synthetic worlds and robot variants for the simulator's unit tests."""

import copy
from pathlib import Path

import yaml

from bumpers_ros.sim.model import robot_model
from bumpers_ros.world.map import parse_map
from bumpers_ros.world.robot import parse_robot

ROOT = Path(__file__).resolve().parents[1]
ROBOT_DOC = yaml.safe_load((ROOT / 'config' / 'robot.yaml').read_text())
FAR = 200.0     # m: walls this far away never matter


def robot(**overrides):
    """Return the default robot with ``section__key=value`` overrides (a RobotConfig)."""
    doc = copy.deepcopy(ROBOT_DOC)
    for name, value in overrides.items():
        section, key = name.split('__')
        doc[section][key] = value
    return parse_robot(doc, '<test robot>')


def model(**overrides):
    """Return the RobotModel of :func:`robot`."""
    return robot_model(robot(**overrides))


def open_floor(surface='tile', start=(0.0, 0.0, 0.0), walls=(), floors=None):
    """Build a huge empty room (walls FAR away) with extra walls and floor patches."""
    box = {'id': 'room', 'points': [[-FAR, -FAR], [FAR, -FAR], [FAR, FAR], [-FAR, FAR],
                                    [-FAR, -FAR + 1]]}
    doc = {'name': 'test', 'robot_start': list(start), 'walls': [box, *walls],
           'default_surface': surface}
    if floors:
        doc['floors'] = floors
    return parse_map(doc, '<test map>')


def block(wall_id, x0, y0, x1, y1, specular=False):
    """Return a closed rectangular wall (its faces lie exactly on the given lines)."""
    return {'id': wall_id, 'polygon': [[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            'specular': specular}


# --- tests of the world the simulator builds ----------------------------------------------

def test_walls_are_static_boxes_taller_than_the_sonar():
    import pybullet
    from bumpers_ros.sim.simulation import Simulation
    world = open_floor(walls=[block('b', 1.0, -0.5, 1.5, 0.5)])
    with Simulation(world, robot(), seed=0) as sim:
        phys = sim.physics
        assert len(phys.edges) == len(world.edges())
        for body in phys.edges:
            lo, hi = pybullet.getAABB(body, physicsClientId=phys.client)
            assert hi[2] > sim.model.sonar_height + 0.1
            assert pybullet.getDynamicsInfo(body, -1, physicsClientId=phys.client)[0] == 0.0


def test_uncertain_amounts_given_or_drawn_inside_the_range():
    import numpy as np
    import pytest
    from bumpers_ros.sim.simulation import parse_amounts, Simulation, true_amounts
    from bumpers_ros.world.map import MapError
    doc = {'robot_start': [0, 0, 0],
           'walls': [{'id': 'far', 'points': [[5, -2], [5, 2]]},
                     {'id': 'near', 'points': [[-3, -2], [-3, 2]]}],
           'uncertain': [{'name': 'east', 'area': [[4, -3], [6, -3], [6, 3], [4, 3]],
                          'shift': [1, 0], 'range': [-1.0, 1.0]},
                         {'name': 'west', 'area': [[-4, -3], [-2, -3], [-2, 3], [-4, 3]],
                          'shift': [1, 0], 'range': [-0.5, 0.5]}]}
    nominal = parse_map(doc, '<amounts>')
    assert parse_amounts('east=0.7, west=-0.25') == {'east': 0.7, 'west': -0.25}
    assert parse_amounts('') == {}
    with pytest.raises(MapError, match='east=abc'):
        parse_amounts('east=abc')
    with pytest.raises(MapError, match='no such uncertain group'):
        true_amounts(nominal, {'north': 0.1}, np.random.default_rng(0))
    drawn = [true_amounts(nominal, {'east': 0.7}, np.random.default_rng(s)) for s in range(20)]
    assert all(d['east'] == 0.7 for d in drawn)
    assert all(-0.5 <= d['west'] <= 0.5 for d in drawn)
    assert len({d['west'] for d in drawn}) == 20
    with Simulation(nominal, robot(), seed=4, amounts={'east': 0.7}) as sim:
        assert sim.world.wall('far').points[0] == (5.7, -2.0)
        assert sim.world.wall('near').points[0][0] == -3 + sim.amounts['west']
        assert sim.amounts['east'] == 0.7
    with pytest.raises(MapError, match='outside its range'):
        Simulation(nominal, robot(), amounts={'east': 3.0})


def test_floor_lookup_agrees_with_the_map():
    import random
    from bumpers_ros.sim.world import FloorSurfaces
    world = open_floor('tile', floors=[
        {'surface': 'carpet', 'polygon': [[0, 0], [4, 0], [4, 3], [0, 3]]},
        {'surface': 'tile', 'polygon': [[1, 1], [2, 1], [2, 2], [1, 2]]}])
    lookup = FloorSurfaces(world)
    rng = random.Random(0)
    points = [(rng.uniform(-1, 5), rng.uniform(-1, 4)) for _ in range(300)] + [(0, 0), (1, 1.5)]
    assert all(lookup.at(x, y) == world.surface_at(x, y) for x, y in points)
    assert {lookup.at(x, y) for x, y in points} == {'tile', 'carpet'}


def test_bad_robot_entries_are_refused_by_name():
    import pytest
    from bumpers_ros.world.robot import RobotConfigError
    cases = {'steering__lost_step_probability': 1.5, 'drift__settle_length': 0.0,
             'sonar__rays': 2.5, 'head__rate_deg': 'fast'}
    for key, value in cases.items():
        entry = key.replace('__', '.')
        with pytest.raises(RobotConfigError, match=f'<test robot>: {entry}: '):
            model(**{key: value})
    with pytest.raises(RobotConfigError, match='drive.speeds: must rise'):
        model(drive__speeds={'slow': 0.3, 'medium': 0.2, 'fast': 0.4})
    with pytest.raises(RobotConfigError, match=r'steering.kick_per_metre: unknown key '
                       r'\(known: .*kick_per_m, lost_step_probability'):
        model(steering__kick_per_metre=1.0)
    with pytest.raises(RobotConfigError, match='surfaces.carpet.coast_deceleration: missing'):
        model(surfaces__carpet={'floor_echo_probability': 0.5})


def test_floor_surface_unknown_to_the_robot_is_refused():
    import pytest
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.world.map import MapError
    world = open_floor('linoleum')
    with pytest.raises(MapError, match="surface 'linoleum' is not in the robot file"):
        Simulation(world, robot())


def test_start_is_a_place_a_pose_or_the_maps_start():
    import pytest
    from bumpers_ros.sim.simulation import Simulation
    from bumpers_ros.world.map import MapError, Pose2D
    doc = {'robot_start': [0, 0, 0], 'places': {'dock': [2.0, 1.0, 1.5]},
           'walls': [{'id': 'w', 'polygon': [[4, -1], [5, -1], [5, 1], [4, 1]]}]}
    world = parse_map(doc, '<starts>')
    for start, pose in ((None, (0, 0, 0)), ('dock', (2.0, 1.0, 1.5)), ('1,-0.5', (1, -0.5, 0)),
                        ('1.5,0.5,-1', (1.5, 0.5, -1)), (Pose2D(-1, 0, 3.0), (-1, 0, 3.0))):
        with Simulation(world, robot(), start=start) as sim:
            assert tuple(sim.truth().pose) == pytest.approx(pose)
            sim.run(1.0)
            sim.reset()
            assert tuple(sim.truth().pose) == pytest.approx(pose)
    with pytest.raises(MapError, match="place 'lab'"):
        Simulation(world, robot(), start='lab')
    with pytest.raises(MapError, match=r'start: \(4.1, 0\) puts the robot body in a wall'):
        Simulation(world, robot(), start='4.1,0')
