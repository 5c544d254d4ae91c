# A malformed plan: three errands that each must precede the next, in a circle. The SDA
# reduction of section 4.2.3 cannot clear it and names the cycle; `schedule` exits 1.
domain: places
name: cyclic-precedes
start: {place: home, time: 0}
coordinates: {home: [0, 0], bank: [3, 4], shop: [6, 0]}
tasks:
  - {name: cash-cheque, place: bank}
  - {name: buy-bread, place: shop}
  - {name: go-home, place: home}
constraints:
  - {precedes: [cash-cheque, buy-bread, go-home]}
  - {precedes: [go-home, cash-cheque]}
