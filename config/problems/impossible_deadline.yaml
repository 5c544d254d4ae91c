# An impossible deadline: the bank is 50 units away at speed 1 but closes at 30.
# `schedule` exits 1 and names the task and its deadline.
domain: places
name: impossible-deadline
start: {place: home, time: 0}
coordinates: {home: [0, 0], bank: [30, 40], shop: [6, 0]}
tasks:
  - {name: buy-bread, place: shop}
  - {name: cash-cheque, place: bank, deadline: 30}
