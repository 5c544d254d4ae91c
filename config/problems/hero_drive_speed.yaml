# Figure 3.3 / section 3.1.2: the robot drives down a hallway and must look at the wall on
# the left at 4 ft and on the right at 8 ft; the sonar head turns at 18 deg/s (Figure 1.14).
# ?drive-speed (0, 0.2, 0.4, 1.0 ft/s, default 1.0) is set per transition by
# "match-first highest+wait": drive no faster than needed to arrive when the head is there.
#   look-left:  head 0 -> +90 takes 5 s; 4 ft at 1.0 ft/s = 4 s <= 5 s      -> 1.0 ft/s
#   look-right: head +90 -> -90 takes 10 s; 4 ft at 0.4 ft/s = 10 s <= 10 s -> 0.4 ft/s
# Picking up the box puts the drive in low gear (a behaviour restriction, section 3.2.2:
# at most 0.2 ft/s) until the box is put down; carrying it 2 ft then takes 10 s. Once it is
# released, look-ahead (2 ft more, head -90 -> 0) drives at 1.0 ft/s again: the head was
# last required at 17 s, so its time-stamp (Table 3.2) says it turned during the carry and
# there is nothing to match. Done at 6, 17, 21, 33, 35 s. The itinerary's transition
# steps carry the chosen '?drive-speed'; `--json` shows them.
domain: physics
name: hero_drive_speed
start: {time: 0, position: 0.0, head: 0.0}
physics:
  position:
    rate: '?drive-speed'
    units: ft
    range: [0, 100]
    variables:
      '?drive-speed':
        values: [0.0, 0.2, 0.4, 1.0]
        default: 1.0
        strategy: [match-first, highest+wait]
  head: {rate: 18, units: deg, range: [-175, 175]}
tasks:
  - {name: look-left, requires: {position: 4, head: 90}, duration: 1}
  - {name: look-right, requires: {position: 8, head: -90}, duration: 1}
  - {name: pick-up-box, requires: {position: 10}, duration: 2}
  - {name: put-down-box, requires: {position: 12}, duration: 2}
  - {name: look-ahead, requires: {position: 14, head: 0}}
constraints:
  - {precedes: [look-left, look-right, pick-up-box, put-down-box, look-ahead]}
restrictions:
  - name: low-gear
    property: position
    behaviour: {max_rate: 0.2}
    trigger: {if_scheduled: pick-up-box}
    release: {task: put-down-box}
