# Section 3.2.1, Table 3.1: the drive (2.5 ft/s alone, 2 ft/s together) and the head
# (3 deg/s alone, 2 deg/s together) share the batteries. Moving 10 ft and turning the head
# 40 degrees: the drive is done at 5 s (10 ft at 2 ft/s), the head has turned 10 degrees by
# then and turns the other 30 alone at 3 deg/s: both are done at 15 s (not 13.3, not 20).
# Then the head alone turns back to 0: 40 degrees at 3 deg/s, 13.3 s more.
domain: physics
name: interacting_motors
start: {time: 0, drive: 0.0, head: 0.0}
physics:
  drive: {rate: 2.5, together: 2.0, units: ft}
  head: {rate: 3.0, together: 2.0, units: deg}
tasks:
  - {name: drive-and-look, requires: {drive: 10, head: 40}}
  - {name: look-ahead, requires: {head: 0}}
constraints:
  - {precedes: [drive-and-look, look-ahead]}
