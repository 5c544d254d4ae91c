# gymnasium: navigating across a gymnasium with a table in the centre (seed Figure 2.9,
# section 2.5). Dimensions: the hall is 20.0 m x 14.0 m (x 2..22, y 1..15) with a 2.4 m x
# 1.2 m table in the middle (x 10.8..13.2, y 7.4..8.6). Doors 1.2 m wide in the west and east
# walls (y 3.6..4.8) open into 1.5 m deep vestibules. With the sonar's D_max = 2.59 m the
# middle of the hall is 0F: more than D_max from every wall and from the table. The straight
# line west_door -> east_door (y = 4.2, 3.2 m from the south wall and from the table) crosses
# that 0F middle; the easy route goes round along the south wall (2F, 3F at the corners).
name: gymnasium
description: 20 m x 14 m gymnasium with a table in the middle; its middle is 0F
robot_start: [3.0, 4.2, 0.0]
places:
  start: [3.0, 4.2, 0.0]
  west_door: [3.0, 4.2, 0.0]        # inside the hall, 1 m in front of the west door
  east_door: [21.0, 4.2, 3.1416]    # inside the hall, 1 m in front of the east door
  table: [12.0, 6.8, 1.5708]        # 0.6 m south of the table, facing it
  north_mats: [12.0, 13.5, 0.0]     # on the carpet mats by the north wall
walls:
  - {id: south, points: [[2.0, 1.0], [22.0, 1.0]]}
  - {id: north, points: [[2.0, 15.0], [22.0, 15.0]]}
  - {id: west_s, points: [[2.0, 1.0], [2.0, 3.6]], note: west wall south of the door}
  - {id: west_n, points: [[2.0, 4.8], [2.0, 15.0]], note: west wall north of the door}
  - {id: east_s, points: [[22.0, 1.0], [22.0, 3.6]], note: east wall south of the door}
  - {id: east_n, points: [[22.0, 4.8], [22.0, 15.0]], note: east wall north of the door}
  - id: west_vestibule
    note: the west door's vestibule, 1.2 m wide and 1.5 m deep (closed door at x = 0.5)
    points: [[2.0, 3.6], [0.5, 3.6], [0.5, 4.8], [2.0, 4.8]]
  - id: east_vestibule
    note: the east door's vestibule (closed door at x = 23.5)
    points: [[22.0, 3.6], [23.5, 3.6], [23.5, 4.8], [22.0, 4.8]]
  - id: table
    note: the table in the centre, every side explicit
    polygon: [[10.8, 7.4], [13.2, 7.4], [13.2, 8.6], [10.8, 8.6]]
floors:
  - {surface: carpet, polygon: [[4.0, 12.0], [20.0, 12.0], [20.0, 14.8], [4.0, 14.8]]}
  - {surface: carpet, polygon: [[9.8, 6.4], [14.2, 6.4], [14.2, 9.6], [9.8, 9.6]]}
