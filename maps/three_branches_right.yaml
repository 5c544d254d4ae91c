# three_branches_right: a hallway with three corridors branching off to the right; the route
# takes the third (docs/maps.md). The robot follows the hallway's unbroken left (north) wall
# and counts the openings on the right; the third ends its first segment. The third
# corridor's position along the hallway is known only within +-1.0 m (it and the goal in it
# move together), so that opening's bounds span 2.0 m.
# Dimensions: hallway 3.0 m wide (y 9..12), 30 m long (x 0..30); corridors 2.0 m wide
# branch south at x 6..8, 13..15 and 20..22, each 8 m long (to y 1).
name: three_branches_right
description: Hallway with three right-branching corridors; the goal is down the third
robot_start: [3.0, 10.5, 0.0]
places:
  start: [3.0, 10.5, 0.0]              # in the hallway, beyond D_max of its west end
  first: [7.0, 4.0, -1.5708]           # down the first corridor
  second: [14.0, 4.0, -1.5708]
  third: [21.0, 3.0, -1.5708]          # down the third corridor, 2.0 m before its end
  hall_end: [28.5, 10.5, 0.0]
walls:
  - {id: hall_north, points: [[0.0, 12.0], [30.0, 12.0]], note: unbroken left wall (followed)}
  - {id: hall_west, points: [[0.0, 9.0], [0.0, 12.0]]}
  - {id: hall_east, points: [[30.0, 9.0], [30.0, 12.0]]}
  - {id: hall_south_a, points: [[0.0, 9.0], [6.0, 9.0]]}
  - {id: b1_west, points: [[6.0, 9.0], [6.0, 1.0]]}
  - {id: b1_end, points: [[6.0, 1.0], [8.0, 1.0]]}
  - {id: b1_east, points: [[8.0, 1.0], [8.0, 9.0]]}
  - {id: hall_south_b, points: [[8.0, 9.0], [13.0, 9.0]]}
  - {id: b2_west, points: [[13.0, 9.0], [13.0, 1.0]]}
  - {id: b2_end, points: [[13.0, 1.0], [15.0, 1.0]]}
  - {id: b2_east, points: [[15.0, 1.0], [15.0, 9.0]]}
  - {id: hall_south_c, points: [[15.0, 9.0], [20.0, 9.0]]}
  - {id: b3_west, points: [[20.0, 9.0], [20.0, 1.0]]}
  - {id: b3_end, points: [[20.0, 1.0], [22.0, 1.0]]}
  - {id: b3_east, points: [[22.0, 1.0], [22.0, 9.0]]}
  - {id: hall_south_d, points: [[22.0, 9.0], [30.0, 9.0]]}
uncertain:
  - name: third_branch
    note: the third corridor (and the place in it) lies 19..23 m down the hallway
    area: [[18.5, 0.0], [23.5, 0.0], [23.5, 10.0], [18.5, 10.0]]
    shift: [1.0, 0.0]
    range: [-1.0, 1.0]
