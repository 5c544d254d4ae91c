# A workstation problem of section 6.2 (Figure 6.2), from the seeded generator
# (bumpers_ros.schedule.generate.random_workstations(10, 3)): ten stations on a 100 x 100
# square, deadlines from a random path with its slop moved to the first stations.
domain: places
name: random-n10-s3
start: {place: start, time: 0}
speed: 1.0
coordinates:
  start: [23.796, 54.423]
  w1: [36.996, 60.392]
  w2: [62.572, 6.553]
  w3: [1.317, 83.747]
  w4: [25.935, 23.433]
  w5: [99.564, 47.026]
  w6: [83.646, 47.635]
  w7: [63.907, 15.062]
  w8: [63.486, 86.805]
  w9: [52.318, 74.125]
  w10: [67.141, 6.403]
tasks:
  - {name: w1, place: w1, deadline: 563.011}
  - {name: w2, place: w2, deadline: 215.075}
  - {name: w3, place: w3, deadline: 393.387}
  - {name: w4, place: w4, deadline: 341.825}
  - {name: w5, place: w5, deadline: 512.614}
  - {name: w6, place: w6, deadline: 182.486}
  - {name: w7, place: w7, deadline: 478.310}
  - {name: w8, place: w8, deadline: 281.748}
  - {name: w9, place: w9, deadline: 431.704}
  - {name: w10, place: w10, deadline: 611.262}
