# The plan library (seed 1.4, 2.7.2, 2.7.10; docs/instantiator.md): the TSL files the plan
# instantiator chooses from, relative to this file, and the task index each route segment
# asks for. Within an index the TRUE constraints choose; the most specific spec wins.
description: Plans for the Hero-1-class robot following walls, tracking landmarks, stopping
files:
  - tsl/fig_2_23_traverse_2f.yaml      # 2F/1F ended by a wall ahead (hall_132 vr2)
  - tsl/fig_1_10_second_left.yaml      # ended by the n-th opening (second_left)
  - tsl/robot_follow_wall.yaml         # ended by a corner, the n-th door, a region change, goal
  - tsl/robot_landmarks.yaml           # 3F, 0F, orient, goal
index:
  start: orient                       # before the first segment (optional)
  follow_wall: traverse-1f-to-3f-region
  track_landmark: cross-3f-region
  dead_reckoning: cross-0f-region
  goal: reach-goal
settings:
  deadline_factor: 2.0      # route deadline = factor x the route driven at SLOW
  drift_speed: fast         # Figure 2.16 bound for spacings that must hold at any speed
  look_margin: 0.1          # m off an opening's width: the look spacing
  look_lead: 1.0            # m the looks start before an opening's window when they skip the
                            # openings before it (counted by position)
  gap_margin: 0.2           # m each side of a gap in the followed wall
  stop_band: 0.3            # m
  goal_tolerance: 0.15      # m
  scan_step_deg: 10.0       # Figure 2.13 scan step
  min_spacing: 0.2          # m
  across_gap_max: 2.5       # m: wall checks read the wall the looks read if its gaps meet the
                            # cone over no more than this (width + 2 d tan(phi), d across)
