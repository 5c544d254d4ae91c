# Table 5.1 (section 5.3): two one-step loops after a one-shot task, one spaced every second
# (loop-1, 15 iterations), the other every five seconds (loop-2, 3 iterations). Steps 5 and
# 6 (loop-1 then loop-2) look like a legal piece to repeat, but the PO delays of loop-2's
# cycle differ at its two ends (0 before step 5, 5 after step 6): repeating it would run
# both loops every second. The delays match only across steps 1-6 (1 and 5 at both ends),
# so that is the piece extracted: 5 x loop-1 and 1 x loop-2, repeated 3 times.
domain: places
name: table_5_1
start: {place: here, time: 0}
coordinates: {here: [0, 0]}
tasks:
  - {name: one-shot, place: here}
  - name: loop-1
    place: here
    repeat: {times: 15, when: {change: {property: time, by: 1}}}
  - name: loop-2
    place: here
    repeat: {times: 3, when: {change: {property: time, by: 5}}}
constraints:
  - {may_start: loop-1, after: one-shot, delay: 1}
  - {may_start: loop-2, after: one-shot, delay: 5}
