# Figure 5.10 (section 5.3): three workstations visited over and over in an unordered loop.
# The robot starts at A and visits A, B, C; the next round starts where it stands (C) and
# goes C, B, A; the one after starts at A again. An unordered loop is repetitive only once
# two unwound iterations are in the same order: here the third round repeats the first, and
# the piece after the first round (C B A, A B C) is condensed. The loop's cycle-task (a no-op
# that every step waits on before its next round) keeps each round complete.
# Figure 5.10 is lost; the stations lie on a line, A - B 1 m - C 2 m further.
domain: places
name: unordered_workstations
start: {place: A, time: 0}
coordinates: {A: [0, 0], B: [1, 0], C: [3, 0]}
tasks:
  - {name: visit-a, place: A, duration: 1}
  - {name: visit-b, place: B, duration: 1}
  - {name: visit-c, place: C, duration: 1}
loops:
  - {name: rounds, tasks: [visit-a, visit-b, visit-c], ordered: false, repeat: {times: 9}}
