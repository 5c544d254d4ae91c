# The hallway of Figures 1.9, 1.13 and 5.13 (section 1.2.4, 5.4): follow the right-hand wall
# and turn left into the second left-branching corridor. Hand-written from what the route
# planner reports for maps/second_left.yaml from its start (3.0, 1.0): segment 0 is a 1F
# follow_wall segment along hall_south (right wall 0.94 m away), 17.75 .. 20.75 m long,
# ended by the 2nd opening on the left, whose centre lies 21.75 m +- 1.5 m down the hallway;
# the first opening's centre lies 6 m +- 1 m; both 1.9 m wide (2 m corridors). The plan
# instantiator generates problems of this form; this file is its reference (robot_domain.md).
#   - check-right-wall: the wall-following loop (Figure 1.10's plan-follow-right-wall), one
#     sonar check each time the lateral drift (Figure 2.16) may have reached 0.3 m: every
#     1.5 m at FAST, 2 m at MEDIUM, 3 m at SLOW; for as long as the looks to the left go on.
#   - look-left: plan-spot-corridor, a look to the left every 1.5 m (less than the opening's
#     1.9 m: no opening is missed) from the earliest point the first opening can start
#     (6 - 1 - 0.95 = 4.05 m), until the second opening is seen; it is expected within
#     19.3 .. 24.2 m (21.75 -+ 1.5 -+ 0.95).
#   - past-second-left: the contingency once the looks pass 24.2 m without the event.
#   - turn-left: plan-turn-left, once the opening is seen.
domain: robot
name: second_left_hallway
description: Follow the right wall down the hallway, turn left into the second left corridor
start: {time: 0, position: 0.0, head: 0.0}
route:
  goal_id: reference
  map: second_left
  start: {x: 3.0, y: 1.0, yaw: 0.0}
  goal: {x: 24.75, y: 9.0, yaw: 1.5708}
  segments:
    - index: 0
      feedback: follow_wall
      type: 1F
      side: right
      wall_distance: 0.9434
      width: 1.1
      start: 0.0
      length: [17.7546, 20.7546]
      entry: {x: 3.0, y: 1.0, yaw: -0.0059}
      exit: {x: 22.2543, y: 0.8867, yaw: -0.0059}
      landmark:
        kind: opening
        side: left
        n: 2
        distance: 21.7546
        width: 1.9
        bounds: [20.2546, 23.2546]
      openings:
        left:
          - {n: 1, side: left, start: 5.05, end: 6.95, distance: 6.0, width: 1.9,
             bounds: [5.0, 7.0]}
          - {n: 2, side: left, start: 20.805, end: 22.705, distance: 21.755, width: 1.9,
             bounds: [20.255, 23.255]}
        right: []
tasks:
  - name: check-right-wall
    requires: {head: -1.5708}
    duration: 0.1
    segment: 0
    repeat:
      when: {change: {property: position, by: {drift: 0.3}}}
      from: 0.0
      while: {loop: look-left}
    do: {action: follow_wall, side: right, distance: 0.9434}
  - name: look-left
    requires: {head: 1.5708}
    duration: 0.1
    segment: 0
    repeat:
      when: {change: {property: position, by: 1.5}}
      from: 4.05
      until: {event: opening, side: left, n: 2, window: [19.3, 24.2], wall_distance: 2.06,
              depth: 0.5}
      contingency: past-second-left
    do: {action: look, side: left, wall_distance: 2.06}
  - name: past-second-left
    requires: {head: 0.0}
    segment: 0
    do: {action: stop, reason: second left opening not seen by 24.2 m}
  - name: turn-left
    after: [look-left]
    segment: 0
    do: {action: turn, side: left, into: 1}
