# Designing a double play (seed section 6.3.2): man on first, ball hit near first base.
#
# The scheduler decides who fields the ball, which out comes first, and who covers second
# and first. Field coordinates in feet: home plate at the origin, first base up the x axis,
# third base up the y axis. Fielders run 25 ft/s, throws travel 110 ft/s. Deadlines (s after
# the ball is hit): tag at second 4.0 < force at second 4.5 < force at first 6.0, as the
# section orders them. For the bunt up the third-base line use baseball_bunt.yaml.
domain: baseball
name: double-play-near-first
start: {time: 0, ball: [95, 40]}       # the ball is fielded here
run_speed: 25
throw_speed: 110
bases: {home: [0, 0], first: [90, 0], second: [90, 90], third: [0, 90]}
players:
  pitcher: [42.8, 42.8]
  catcher: [-2, -2]
  first-baseman: [100, 12]
  second-baseman: [145, 60]
  shortstop: [65, 140]
  third-baseman: [12, 70]
tasks:
  - {name: field-ball, action: field, duration: 0.5}
  - {name: force-at-second, action: force, base: second, duration: [0.2, 0.3], deadline: 4.5,
     after: [field-ball]}
  - {name: force-at-first, action: force, base: first, duration: [0.2, 0.3], deadline: 6.0,
     after: [field-ball]}
  - {name: tag-at-second, action: tag, base: second, duration: [0.5, 0.7], deadline: 4.0,
     after: [force-at-first]}
constraints:
  # the force at first removes the force at second: the runner must then be tagged
  - {if_scheduled: force-at-first, if_not_scheduled: force-at-second,
     make_evaporate: [force-at-second]}
  - {if_scheduled: force-at-second, make_evaporate: [tag-at-second]}
