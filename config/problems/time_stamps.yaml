# Section 3.2.1, Table 3.2: one second per motor step; both motors may run at once.
#   state-1: head 0, body 0 (the start);  state-2: body 5;  state-3: head 5, body 5.
# State 1 -> 2 takes 5 s. The head's time-stamp says it was last required at 0, so while the
# body moves it gets ready for state 3: state 2 -> 3 costs no delay (finish 5, not 10).
domain: physics
name: time_stamps
start: {time: 0, head: 0, body: 0}
physics:
  head: {rate: 1.0, units: step}
  body: {rate: 1.0, units: step}
tasks:
  - {name: state-2, requires: {body: 5}}
  - {name: state-3, requires: {head: 5, body: 5}}
constraints:
  - {precedes: [state-2, state-3]}
