# second_left: go down the hallway and turn left at the second left-branching corridor
# (seed Figures 1.9, 1.13 and 5.13; section 1.2.4). The robot follows the right-hand (south)
# wall and watches the left (north) wall for the openings; the goal `lab` is down the second
# corridor. The default map and the demo map.
# Dimensions: main hallway 30.0 m long (x 0..30), 3.0 m wide (y 0..3); two corridors 2.0 m
# wide branch north: the first at x 8..10 (8.0 m long), the second at x 23.75..25.75 (8.5 m
# long). The corridors' positions along the hallway are known only within bounds (seed
# section 5.4: the hallway length before the corridors is uncertain): the first within
# +-1.0 m, the second within +-1.5 m; the places in them move with them.
name: second_left
description: Hallway with two left-branching corridors at uncertain positions; lab down the second
robot_start: [3.0, 1.0, 0.0]
places:
  start: [3.0, 1.0, 0.0]               # in the hallway (beyond D_max of its west end), 1 m off
                                       # the right-hand (south) wall
  first_corridor: [9.0, 7.0, 1.5708]   # down the first left corridor
  lab: [24.75, 9.0, 1.5708]            # down the second left corridor, 2.5 m before its end
  hall_end: [28.5, 1.5, 0.0]           # east end of the main hallway
walls:
  - {id: hall_south, points: [[0.0, 0.0], [30.0, 0.0]], note: right-hand wall (followed)}
  - {id: hall_west, points: [[0.0, 0.0], [0.0, 3.0]]}
  - {id: hall_east, points: [[30.0, 0.0], [30.0, 3.0]]}
  - {id: hall_north_a, points: [[0.0, 3.0], [8.0, 3.0]], note: left wall before corridor 1}
  - {id: corr1_west, points: [[8.0, 3.0], [8.0, 11.0]]}
  - {id: corr1_end, points: [[8.0, 11.0], [10.0, 11.0]]}
  - {id: corr1_east, points: [[10.0, 11.0], [10.0, 3.0]]}
  - {id: hall_north_b, points: [[10.0, 3.0], [23.75, 3.0]], note: left wall between corridors}
  - {id: corr2_west, points: [[23.75, 3.0], [23.75, 11.5]]}
  - {id: corr2_end, points: [[23.75, 11.5], [25.75, 11.5]]}
  - {id: corr2_east, points: [[25.75, 11.5], [25.75, 3.0]]}
  - {id: hall_north_c, points: [[25.75, 3.0], [30.0, 3.0]], note: left wall after corridor 2}
uncertain:
  - name: first_corridor
    note: the first opening (and the place in it) lies 7..9 m down the hallway
    area: [[6.0, 2.0], [12.0, 2.0], [12.0, 13.0], [6.0, 13.0]]
    shift: [1.0, 0.0]
    range: [-1.0, 1.0]
  - name: second_corridor
    note: the second opening (and the lab) lies 22.25..25.25 m down the hallway
    area: [[21.5, 2.0], [28.0, 2.0], [28.0, 13.0], [21.5, 13.0]]
    shift: [1.0, 0.0]
    range: [-1.5, 1.5]
