# hall_132: the long hallway of the seed's example task (section 2.7.10, Figure 2.22).
# The robot rolls down hall-132 and stops near its end, before the far wall. The route is
# vr1 (3F: start corner), vr2 (2F: one long straight wall), vr3/vr4 (3F: the far corner).
# Dimensions: 18.0 m long (x 1..19), 4.0 m wide (y 1..5). The width exceeds the sonar's
# D_max = 2.59 m (robot.yaml), so near the south wall only that wall is in range (2F) rather
# than both (1F). The far wall's position is known only within -2.5..+2.5 m (the seed's
# 40..60 ft bounds on vr2, section 2.7.10): hallway length 15.5..20.5 m, and the 2F stretch
# (length - 2 D_max) 10.3..15.3 m, 12.8 m nominal. Start 1.0 m off the south and west walls.
name: hall_132
description: Long hallway ending at a far wall whose position is known within +-2.5 m
robot_start: [2.0, 2.0, 0.0]
places:
  start: [2.0, 2.0, 0.0]           # 1 m from the west end and from the south wall (3F corner)
  end: [18.0, 2.0, 0.0]            # 1 m before the far wall (moves with it)
  hall_middle: [10.0, 2.0, 0.0]    # in the 2F stretch along the south wall
walls:
  - {id: south, points: [[1.0, 1.0], [19.0, 1.0]], note: the wall the robot follows}
  - {id: north, points: [[1.0, 5.0], [19.0, 5.0]], note: beyond D_max from the route}
  - {id: west_end, points: [[1.0, 1.0], [1.0, 5.0]]}
  - {id: far_wall, points: [[19.0, 1.0], [19.0, 5.0]], note: the landmark that ends vr2}
uncertain:
  - name: hall_length
    note: the far wall and the place in front of it move together along the hallway
    area: [[17.0, 0.5], [20.5, 0.5], [20.5, 5.5], [17.0, 5.5]]
    shift: [1.0, 0.0]
    range: [-2.5, 2.5]
