# Figure 2.20 (seed 2.7.8): a conjunctive pair. Whichever of jumping and yelling comes first,
# the other must be done within 2 of it (IF-NOT-SCHEDULED ... DEADLINE ... relative).
index: parachute-jump
name: proper-jump
parameters: []
constraints:
  - if_not_scheduled: yell-geronimo
    then: {deadline: yell-geronimo, within: 2, after: jump-from-plane}
  - if_not_scheduled: jump-from-plane
    then: {deadline: jump-from-plane, within: 2, after: yell-geronimo}
schema:
  - {step: jump-from-plane, action: jump()}
  - {step: yell-geronimo, action: yell('geronimo')}
