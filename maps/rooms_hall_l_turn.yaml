# rooms_hall_l_turn: a hallway lined with rooms on its left that turns left (an L) at its end
# (docs/maps.md). The robot follows the hallway past three room doors, turns left against the
# hallway's end wall and follows the north leg to the goal. Tests the route planner's
# visibility-aware typing: the rooms' partitions meet the hallway wall from behind and a
# cabinet stands 0.5 m behind it, none of which the sonar sees from the hallway, and the door
# gaps (1.0 m) do not split the hallway wall (it stays one long wall, so the hallway is 1F).
# Dimensions: hallway 2.0 m wide (y 0..2), 20 m long (x 0..20); three rooms 6.0 m x 4.5 m
# north of it (x 0..18, y 2..6.5), doors 1.0 m wide at x 2.5, 8.5, 14.5; the north leg
# 2.0 m wide (x 18..20) runs from the hallway up to y 14.
name: rooms_hall_l_turn
description: Hallway past three room doors, then an L-turn to the left at its end
robot_start: [3.0, 1.0, 0.0]
places:
  start: [3.0, 1.0, 0.0]               # in the hallway, beyond D_max of its west end
  room_1: [3.0, 4.5, 1.5708]
  room_2: [9.0, 4.5, 1.5708]
  room_3: [15.0, 4.5, 1.5708]
  corner: [19.0, 1.0, 1.5708]          # where the hallway turns
  leg_end: [19.0, 12.0, 1.5708]        # up the north leg, 2 m before its end wall
walls:
  - {id: hall_south, points: [[0.0, 0.0], [20.0, 0.0]], note: the hallway's outer wall}
  - {id: hall_west, points: [[0.0, 0.0], [0.0, 6.5]]}
  - {id: hall_north_1, points: [[0.0, 2.0], [2.5, 2.0]], note: room wall with door 1 at x 2.5..3.5}
  - {id: hall_north_2, points: [[3.5, 2.0], [8.5, 2.0]], note: door 2 at x 8.5..9.5}
  - {id: hall_north_3, points: [[9.5, 2.0], [14.5, 2.0]], note: door 3 at x 14.5..15.5}
  - {id: hall_north_4, points: [[15.5, 2.0], [18.0, 2.0]]}
  - {id: partition_1, points: [[6.0, 2.0], [6.0, 6.5]], note: meets the hallway wall from behind}
  - {id: partition_2, points: [[12.0, 2.0], [12.0, 6.5]]}
  - {id: rooms_back, points: [[0.0, 6.5], [18.0, 6.5]]}
  - {id: leg_west, points: [[18.0, 2.0], [18.0, 14.0]], note: the leg's west wall (room 3's east)}
  - {id: east, points: [[20.0, 0.0], [20.0, 14.0]], note: the hallway's end wall and the leg's east wall}
  - {id: leg_end, points: [[18.0, 14.0], [20.0, 14.0]]}
  - {id: cabinet, polygon: [[10.5, 2.5], [11.5, 2.5], [11.5, 2.9], [10.5, 2.9]],
     note: in room 2 and 0.5 m behind the hallway wall}
