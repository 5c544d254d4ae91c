# Figure 2.15 (seed 2.7.1): stopping near a wall. The robot looks at the wall in direction
# obs_direction (rad, head angle) and turns the drive off once the wall is within max_stop;
# the sonar is read every (max_stop - min_stop) of travel, so it cannot overshoot min_stop.
# Written in TSL's YAML form (docs/tsl.md); (STATE 'sensor) is STATE('sensor').
index: landmark-stop
name: stop-near-wall
parameters: [obs_direction, min_stop, max_stop]
monitors:
  dist_to_wall: SONAR(obs_direction)
constraints:
  - {state_requirement: r1-s1, test: STATE('sensor') == obs_direction}
resources:
  - [sensor, obs_direction, discontinuous]
  - [position, '*varied*', overall]
  - [drive, "'on'", discontinuous]
  - [drive, "'off'", end]
schema:
  - repeat: r1
    parts:
      - when: {change: [position, max_stop - min_stop]}
      - step: r1-s1
        action: EVALUATE(dist_to_wall)
        do: {op: stop-near-wall, angle: obs_direction, min: min_stop, max: max_stop}
      - while: dist_to_wall > max_stop
      - after: {step: r1-after, action: stop_motor('drive')}
