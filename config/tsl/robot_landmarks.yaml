# Crossing 3F and 0F regions, orienting and stopping (seed 2.6.1, activities 2-5; 2.7.2's
# cross-3F-region index). A 3F segment holds a course by the counters and finds the
# landmark with the scan of Figure 2.13 every S_max = D_max sin(theta2) (track a landmark);
# a 0F crossing holds its course and looks straight ahead every D_max (a landmark on the
# path: S_max = D_max), then positions and orients itself on the wall it finds (activity 5).
specs:
  - index: cross-3f-region
    name: track-landmark
    description: hold the course across the 3F region, scanning for its landmarks
    parameters: [robot, course_yaw, course_distance, scan_from, scan_to, scan_step,
                 scan_spacing, head_rate, ping_time, end, dl]
    monitors:
      travelled: POSITION()
    declarations:
      # a sighting corrects the course (2.6.1, activity 3): the scans are spaced by the drift
      # they allow, never more than S_max apart (Figure 2.13) even at the slowest speed
      drift_allowed: scan_spacing * robot['drift']['slow']
    # the course is held by the interpreter's servo along the segment's path while the
    # scans go on (a blocking course step would put every scan behind the crossing)
    constraints:
      - {deadline: scan, at: dl}
    schema:
      - repeat: scan
        parts:
          - when: {change: [lateral_drift, drift_allowed]}
          - step: scan-s1
            duration: abs(scan_to - scan_from) / head_rate + ping_time * (1 + abs(scan_to - scan_from) / scan_step)
            do: {op: scan, from: scan_from, to: scan_to, step: scan_step, purpose: "'landmark'"}
          - while: travelled < end

  - index: cross-3f-region
    name: track-landmark-to-goal
    description: hold the course to the goal across the 3F region
    parameters: [landmark_kind, course_yaw, course_distance, goal, goal_tolerance, dl]
    monitors:
      to_goal: GOAL()
    constraints:
      - {true: landmark_kind == 'goal'}
      - {deadline: course, at: dl}
    schema:
      - step: course
        do: {op: course, yaw: course_yaw, distance: course_distance}

  - index: cross-0f-region
    name: dead-reckoning
    description: hold the course across open floor, look ahead every D_max, then locate
    parameters: [course_yaw, course_distance, robot, end, side, wall, ping_time, dl]
    monitors:
      dist_ahead: SONAR(0.0)
      travelled: POSITION()
    declarations:
      d_max: robot['d_max']
    constraints:
      - {follows: [ahead, course]}
      - {follows: [locate, ahead]}
      - {state_requirement: ahead-s1, test: STATE('sensor') == 0.0}
      - {deadline: locate, at: dl}
    schema:
      - step: course
        do: {op: course, yaw: course_yaw, distance: course_distance}
      - repeat: ahead
        parts:
          - when: {change: [position, d_max]}
          - step: ahead-s1
            duration: ping_time
            do: {op: look, side: "'ahead'", angle: 0.0, purpose: "'far_wall'"}
          - while: travelled < end
      - step: locate
        duration: 4 * ping_time
        do: {op: orient, side: side, wall: wall, angles: '[0.0, 0.5]'}

  - index: orient
    name: orient-on-wall
    description: activity 4, before the first segment - two pings at the nearest wall
    parameters: [side, wall, wall_angle, wall_abeam, ping_time]
    schema:
      - step: orient
        duration: 2 * ping_time
        do: {op: orient, side: side, wall: wall, angles: '[wall_abeam, wall_angle]'}

  - index: reach-goal
    name: stop-at-goal
    description: drive to the goal's position along the route and stop
    parameters: [goal, goal_tolerance, dl]
    constraints:
      - {deadline: stop, at: dl}
    schema:
      - step: stop
        do: {op: goal, x: "goal['x']", y: "goal['y']", at: "goal['at']", tolerance: goal_tolerance}
