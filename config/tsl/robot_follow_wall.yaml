# Wall following (seed 2.6.1, activity 1) for the other landmarks that end a follow_wall
# segment (route.md): a corner, the n-th door, a region change, the goal. All share the
# index of Figure 2.23 (fig_2_23_traverse_2f.yaml) and Figure 1.10
# (fig_1_10_second_left.yaml); their TRUE constraints choose among them (2.7.10). The wall
# check looks 45 deg forward of the wall (Figure 2.12) each time the drift (Figure 2.16) may
# have reached a quarter of the region's width; a check inside a door gap is not drift.
specs:
  - index: traverse-1f-to-3f-region
    name: follow-wall-to-corner
    description: follow the wall until the wall ahead is within its distance, then turn
    parameters: [region, obs_dir, landmark, landmark_kind, side, wall, wall_angle, gaps,
                 landmark_window, turn_angle, turn_yaw, ping_time, robot, dl]
    monitors:
      dist_to_wall: SONAR(wall_angle)
      dist_ahead: SONAR(obs_dir)
    declarations:
      drift_allowed: region['width'] / 4.0
      hold_dist: region['wall_distance']
      stop_dist: max(landmark['range'], 2 * robot['radius'])
      # the wall ahead comes within stop_dist at [window - range]: look from D_max / 2 before
      look_from: landmark_window[0] - landmark['range'] - robot['d_max'] / 2
      look_to: landmark_window[1] - landmark['range']
    constraints:
      - {true: obs_dir == 0}
      - {true: landmark_kind == 'corner'}
      - {state_requirement: follow-s1, test: STATE('sensor') == wall_angle}
      - {state_requirement: ahead-s1, test: STATE('sensor') == obs_dir}
      - {state_requirement: ahead, test: STATE('position') >= look_from}
      - {state_requirement: ahead, test: STATE('position') <= look_to}
      - {if_scheduled: ahead, then: {make_finished: [follow]}}
      - {follows: [turn, ahead]}
      - {deadline: turn, at: dl}
    resources:
      - [position, '*varied*', overall]
      - [sensor, wall_angle, discontinuous]
      - [sensor, obs_dir, discontinuous]
    schema:
      - repeat: follow
        parts:
          - when: {change: [lateral_drift, drift_allowed]}
          - step: follow-s1
            duration: ping_time
            do: {op: wall-check, side: side, angle: wall_angle, distance: hold_dist,
                 wall: wall, gaps: gaps}
      - repeat: ahead
        parts:
          - when: {change: [position, "robot['d_max'] / 2"]}
          - step: ahead-s1
            duration: ping_time
            do: {op: look, side: "'ahead'", angle: obs_dir, purpose: "'corner'"}
          - while: dist_ahead > stop_dist
      - step: turn
        do: {op: turn, angle: turn_angle, yaw: turn_yaw, after: 0.0}

  - index: traverse-1f-to-3f-region
    name: follow-wall-to-nth-door
    description: follow the wall, count the doors on the landmark side, turn into the n-th;
      the wall checks read the wall of the doors abeam when check_across (no head swings)
    parameters: [region, landmark_kind, landmark_side, landmark_n, side, wall, wall_angle,
                 look_angle, check_across, gaps, expected, opening_window, look_wall_distance,
                 opening_depth, look_spacing, turn_angle, turn_yaw, next_segment, ping_time,
                 robot, drift_budget, dl]
    monitors:
      dist_to_wall: SONAR(check_angle)
      doors_seen: OPENINGS(landmark_side, look_wall_distance, opening_depth, opening_window)
    declarations:
      drift_allowed: region['width'] / 4.0
      check_every: min(drift_allowed, drift_budget) / robot['drift']['fast']
      look_every: >-
        max(1, floor(look_spacing / check_every)) * check_every
        if check_every <= look_spacing else check_every / ceil(check_every / look_spacing)
      hold_dist: region['wall_distance']
      check_angle: look_angle if check_across else wall_angle
      check_side: landmark_side if check_across else side
      first_from: expected[0]['window'][0]
    constraints:
      - {true: landmark_kind == 'door'}
      - {state_requirement: follow-s1, test: STATE('sensor') == check_angle}
      - {state_requirement: doors-s1, test: STATE('sensor') == look_angle}
      - {state_requirement: doors, test: STATE('position') >= first_from}
      - {if_scheduled: doors, then: {make_finished: [follow]}}
      - {follows: [turn, doors]}
      - {deadline: turn, at: dl}
    schema:
      - repeat: follow
        parts:
          - when: {change: [lateral_drift, drift_allowed]}
          - step: follow-s1
            duration: ping_time
            do: {op: wall-check, side: check_side, angle: check_angle, distance: hold_dist,
                 wall: wall, gaps: gaps}
      - repeat: doors
        parts:
          - when: {change: [position, look_every]}
          - step: doors-s1
            duration: ping_time
            do: {op: look, side: landmark_side, angle: look_angle, purpose: "'door'"}
          - while: doors_seen < landmark_n
          - contingency:
              step: door-missed
              do: {op: fail, reason: "'door not seen within its bounds'"}
      # onto the next segment's path (moved by the door seen) at SLOW: its looks go on
      # while it turns (a blocking turn op would hold the belief on the counters)
      - step: turn
        do: {op: follow, segment: next_segment, speed: "robot['speeds']['slow']"}

  - index: traverse-1f-to-3f-region
    name: follow-wall-to-region-change
    description: follow the wall for the segment's length (the border is not a landmark)
    parameters: [region, landmark_kind, side, wall, wall_angle, gaps, end, turn_angle,
                 turn_yaw, ping_time, dl]
    monitors:
      dist_to_wall: SONAR(wall_angle)
      travelled: POSITION()
    declarations:
      drift_allowed: region['width'] / 4.0
      hold_dist: region['wall_distance']
    constraints:
      - {true: landmark_kind == 'region_change'}
      - {state_requirement: follow-s1, test: STATE('sensor') == wall_angle}
      - {deadline: follow, at: dl}
    schema:
      - repeat: follow
        parts:
          - when: {change: [lateral_drift, drift_allowed]}
          - step: follow-s1
            duration: ping_time
            do: {op: wall-check, side: side, angle: wall_angle, distance: hold_dist,
                 wall: wall, gaps: gaps}
          - while: travelled < end

  - index: traverse-1f-to-3f-region
    name: follow-wall-to-goal
    description: follow the wall until the goal
    parameters: [region, landmark_kind, side, wall, wall_angle, gaps, goal, goal_tolerance,
                 ping_time, dl]
    monitors:
      dist_to_wall: SONAR(wall_angle)
      to_goal: GOAL()
    declarations:
      drift_allowed: region['width'] / 4.0
      hold_dist: region['wall_distance']
    constraints:
      - {true: landmark_kind == 'goal'}
      - {state_requirement: follow-s1, test: STATE('sensor') == wall_angle}
      - {deadline: follow, at: dl}
    schema:
      - repeat: follow
        parts:
          - when: {change: [lateral_drift, drift_allowed]}
          - step: follow-s1
            duration: ping_time
            do: {op: wall-check, side: side, angle: wall_angle, distance: hold_dist,
                 wall: wall, gaps: gaps}
          - while: to_goal > goal_tolerance
