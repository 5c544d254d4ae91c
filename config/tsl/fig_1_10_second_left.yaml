# Figure 1.10 (seed 1.2.4; Figures 1.9, 1.13, 1.14): follow the wall, spot the n-th corridor
# on the other side, turn into it. The three plans of the figure are the three statements:
#   plan-follow-right-wall  (loop every-4-feet look-right measure-distance steering-correction)
#       -> follow-wall: a wall check each time the drift may have reached a quarter of the
#          region's width (Figure 2.16 bound at the speed driven), head abeam as Figure 1.14;
#          abeam of the wall across, where the looks go, when its gaps meet the cone only
#          briefly (check_across): the head then never swings between checks and looks;
#   plan-spot-corridor      (loop every-12-feet look-left (if (at corridor) stop))
#       -> spot-corridor: a look to the other side every stretch over which the sonar cone
#          reads the corridor open (its width less the cone's footprint at the wall across,
#          less a margin: look_spacing), so no corridor is missed; several looks per
#          wall-check spacing at FAST (Figure 1.14: two measurements per head swing), from
#          the first opening that must be seen (first_look: those well before are counted
#          by position) until the n-th is seen, expected within its bounds; past them the
#          contingency stops the robot;
#   plan-turn-left          (precondition (at corridor)) (steer left) (drive on)
#       -> turn: after spot-corridor, steer onto the next segment's path (moved to where
#          the corridor was seen) at SLOW, so the next segment's looks go on while it turns;
#          (precondition (not (at corridor))) of the first plan is IF-SCHEDULED
#          spot-corridor MAKE-FINISHED follow-wall.
# Sides come from the route: the mirrored hallway follows the left wall and turns right.
index: traverse-1f-to-3f-region
name: follow-wall-to-nth-opening
parameters: [region, side, wall, wall_abeam, look_angle, check_across, landmark_kind,
             landmark_side, landmark_n, expected, opening_window, first_look,
             look_wall_distance, opening_depth, gaps, turn_angle, turn_yaw, next_segment,
             look_spacing, ping_time, robot, drift_budget, dl]
monitors:
  dist_to_wall: SONAR(check_angle)
  corridors_seen: OPENINGS(landmark_side, look_wall_distance, opening_depth, opening_window)
declarations:
  drift_allowed: region['width'] / 4.0
  check_every: min(drift_allowed, drift_budget) / robot['drift']['fast']
  # a look every look_spacing at most, aligned with the wall checks at FAST (a whole number
  # of check spacings per look, or of looks per check spacing): the head's swing pattern
  # then repeats and the scheduler can condense it
  look_every: >-
    max(1, floor(look_spacing / check_every)) * check_every
    if check_every <= look_spacing else check_every / ceil(check_every / look_spacing)
  hold_dist: region['wall_distance']
  check_angle: look_angle if check_across else wall_abeam
  check_side: landmark_side if check_across else side
constraints:
  - {true: landmark_kind == 'opening'}
  - {state_requirement: follow-wall-s1, test: STATE('sensor') == check_angle}
  - {state_requirement: spot-corridor-s1, test: STATE('sensor') == look_angle}
  - {state_requirement: spot-corridor, test: STATE('position') >= first_look}
  - {if_scheduled: spot-corridor, then: {make_finished: [follow-wall]}}
  - {follows: [turn, spot-corridor]}
  - {deadline: turn, at: dl}
resources:
  - [position, '*varied*', overall]
  - [sensor, check_angle, discontinuous]
  - [sensor, look_angle, discontinuous]
  - [drive, "'on'", discontinuous]
schema:
  - repeat: follow-wall
    parts:
      - when: {change: [lateral_drift, drift_allowed]}
      - step: follow-wall-s1
        action: make_steering_correction(measure_distance(EVALUATE(dist_to_wall)))
        duration: ping_time
        do: {op: wall-check, side: check_side, angle: check_angle, distance: hold_dist,
             wall: wall, gaps: gaps}
  - repeat: spot-corridor
    parts:
      - when: {change: [position, look_every]}
      - step: spot-corridor-s1
        action: look(landmark_side)
        duration: ping_time
        do: {op: look, side: landmark_side, angle: look_angle, purpose: "'opening'"}
      - while: corridors_seen < landmark_n
      - contingency:
          step: corridor-missed
          do: {op: fail, reason: "'corridor not seen within its bounds'"}
  - step: turn
    action: steer(landmark_side)
    do: {op: follow, segment: next_segment, speed: "robot['speeds']['slow']"}
