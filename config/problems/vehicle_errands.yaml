# Errands with a car in the shop (seed section 6.3.1, Table 6.3, Appendix A).
#
# Figure 6.4 (the distance map) is lost; these distances (miles) are reconstructed from the
# transition delays Appendix A prints, with walking 5 mph, driving 30 mph, minus 2 mph per
# load carried on foot, and times in minutes:
#   from home at 30 mph: laundr-o-mat 60 min, garage 60, grocery 62, post office 56
#     -> 30, 30, 31, 28 miles
#   from the laundr-o-mat at 30 mph: garage 4, grocery 2, post office 4 -> 2, 1, 2 miles
#   from the garage at 5 mph: post office 24, grocery 12, laundr-o-mat 24 -> 2, 1, 2 miles
#   from the grocery at 3 mph (carrying food): post office 40, garage 20, laundr-o-mat 20
#     -> 2, 1, 1 miles
# Re-simulating the seed's order with these distances gives exactly Table 6.3's earliest
# times 61, 66, 98, 123, 187, 192, 198, 254 (test/test_schedule_problems.py checks it).
domain: vehicles
name: vehicle-errands
description: >-
  Drop the car at Glacial Muffler (120-150 min repair), do the laundry (washer, then dryer
  40-70 min later, then fold 60-90 min after that), buy food, mail letters, and be home
  within 290 minutes (Appendix A's deadline).
units: mph
time_unit: 60                 # minutes per hour: minutes = miles / mph x 60
walking_speed: 5
driving_speed: 30
load_slowdown: 2              # each load carried on foot slows walking by 2 mph
loads: [laundry, food]
vehicle: car
minimum_speed: 1
start: {place: home, time: 0, possessions: [car, laundry]}
distances:
  home: {laundr-o-mat: 30, garage: 30, grocery: 31, po: 28}
  laundr-o-mat: {garage: 2, grocery: 1, po: 2}
  garage: {grocery: 1, po: 2}
  grocery: {po: 2}
tasks:
  # The car stays the robot's: while it is in the shop the car-unavailable restriction
  # below (triggered by drop-off-car, released by pick-up-car) makes every trip a walk.
  - {name: drop-off-car, place: garage, duration: 1}
  - {name: pick-up-car, place: garage, gets: [car], duration: 1}
  - {name: drop-off-laundry, place: laundr-o-mat, gives: [laundry], duration: 1}
  - {name: transfer-laundry, place: laundr-o-mat, duration: [5, 10]}
  - {name: pick-up-laundry, place: laundr-o-mat, gets: [laundry], duration: 1}
  - {name: food-shopping, place: grocery, gets: [food], duration: [20, 30]}
  - {name: mail-letters, place: po, duration: [2, 5]}
  - name: go-home
    place: home
    duration: 0
    deadline: 290
    after: [pick-up-car, pick-up-laundry, mail-letters, food-shopping]
constraints:
  - {bounded: [drop-off-car, pick-up-car], delay: 120, within: 150}
  - {bounded: [drop-off-laundry, transfer-laundry], delay: 40, within: 70}
  - {bounded: [transfer-laundry, pick-up-laundry], delay: 60, within: 90}
restrictions:
  - name: car-unavailable
    property: car
    behaviour: walk           # the car is in the shop: every transition is on foot
    trigger: {if_scheduled: drop-off-car}
    release: {task: pick-up-car}
