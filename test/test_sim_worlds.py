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
    """The default robot with ``section__key=value`` overrides (a RobotConfig)."""
    doc = copy.deepcopy(ROBOT_DOC)
    for name, value in overrides.items():
        section, key = name.split('__')
        doc[section][key] = value
    return parse_robot(doc, '<test robot>')


def model(**overrides):
    """The RobotModel of :func:`robot`."""
    return robot_model(robot(**overrides))


def open_floor(surface='tile', start=(0.0, 0.0, 0.0), walls=(), floors=None):
    """A huge empty room (walls FAR away) with optional extra walls and floor patches."""
    box = {'id': 'room', 'points': [[-FAR, -FAR], [FAR, -FAR], [FAR, FAR], [-FAR, FAR],
                                    [-FAR, -FAR + 1]]}
    doc = {'name': 'test', 'robot_start': list(start), 'walls': [box, *walls],
           'default_surface': surface}
    if floors:
        doc['floors'] = floors
    return parse_map(doc, '<test map>')


def block(wall_id, x0, y0, x1, y1, specular=False):
    """A closed rectangular wall (its faces lie exactly on the given lines)."""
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
