# Figure 2.23 (seed 2.7.10): traversing a 2F region ended by a wall perpendicular to the
# path (hall-132-vr2). Loop r11 checks the wall each time the robot may have drifted half
# the optimal distance (a quarter of the region's width); loop r12 looks ahead for the far
# wall every d-max once the robot may be within d-max of the region's end; scheduling r12's
# end finishes r11 (IF-SCHEDULED r12 (MAKE-FINISHED r11)).
# In SI: the seed's (max 6 ...) feet becomes 2 R, its d-max 12 ft the robot's D_max, its
# sensor angle 45 (degrees) wall_angle (+-pi/4, on the wall's side). The seed's typos
# (rli-si, rl2, dist-to-31, SUNAR, MAI-LENGTH, initial-odometer) are read as meant.
index: traverse-1f-to-3f-region
name: end-1f-perpendicular-wall
parameters: [region, obs_dir, dl, robot, side, wall, wall_angle, gaps, ping_time,
             landmark_window, stop_band]
monitors:
  dist_to_wall: SONAR(wall_angle)
  dist_to_3f: SONAR(obs_dir)
declarations:
  optimal_dist: max(2 * robot['radius'], region['width'] / 2.0)
  d_max: robot['d_max']
  initial_position: STATE('position')
  # the seed's region length runs to the wall; a route segment ends where the wall reads
  # D_max, so the wall's own bounds (the landmark's) give the stretch of the looks ahead
  min_region_length: landmark_window[0] - initial_position
  max_region_length: landmark_window[1] - initial_position
  # a look ahead every stop band: the wall is seen within a stop band of coming into range
  # (the seed's look every d-max can pass the wall's latest place with it still out of
  # range); the looks go on half D_max past the latest place, for the encoder's error
  ahead_every: stop_band
  ahead_margin: d_max / 2.0
  hold_dist: region['wall_distance']
constraints:
  - {true: obs_dir == 0}
  - {state_requirement: r12, test: STATE('position') - initial_position >= min_region_length - d_max - ahead_margin}
  - {state_requirement: r12, test: STATE('position') - initial_position <= max_region_length - d_max + ahead_margin}
  - {may_start: r12, delay: 0, after: r11, from: start}
  - {state_requirement: r11-s1, test: STATE('sensor') == wall_angle}
  - {state_requirement: r12-s1, test: STATE('sensor') == obs_dir}
  - {if_scheduled: r12, then: {make_finished: [r11]}}
  - {deadline: r11, at: dl}
  - {deadline: r12, at: dl}
resources:
  - [position, '*varied*', overall]
  - [sensor, wall_angle, discontinuous]
  - [sensor, obs_dir, discontinuous]
  - [drive, "'on'", discontinuous]
relations:
  lateral_drift: lateral_drift / (drive_speed * drift_speed(drive_speed))
schema:
  - repeat: r11
    parts:
      - when: {change: [lateral_drift, optimal_dist / 2]}
      - step: r11-s1
        action: adjust_steering(wall_correction(EVALUATE(dist_to_wall), optimal_dist))
        duration: ping_time
        do: {op: wall-check, side: side, angle: wall_angle, distance: hold_dist, wall: wall,
             gaps: gaps}
  - repeat: r12
    parts:
      - when: {change: [position, ahead_every]}
      - step: r12-s1
        action: EVALUATE(dist_to_3f)
        duration: ping_time
        do: {op: look, side: "'ahead'", angle: obs_dir, purpose: "'far_wall'"}
      - while: dist_to_3f > d_max
utility: min(100, max(0, 50 + 50 * time / dl))
