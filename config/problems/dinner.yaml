# An end-coordinated problem (seed section 7.2.1, Figure 7.1): roast and rice for dinner.
#
# The roast cooks exactly 120 minutes, the rice exactly 30; the roast comes out first and
# the rice heat goes off within a minute after it. The seed's scheduler fails this: it
# starts the rice as soon as it can and never learns to kill time. Here temporal constraint
# propagation runs before the search and derives the missing constraint
# (MAY-START start-rice-simmering 90 put-roast-in-oven). Every task is an instant in the
# kitchen; times in minutes.
domain: places
name: dinner
start: {place: kitchen, time: 0}
coordinates: {kitchen: [0, 0]}
tasks:
  - {name: put-roast-in-oven, place: kitchen}
  - {name: take-roast-out, place: kitchen}
  - {name: start-rice-simmering, place: kitchen}
  - {name: turn-off-rice-heat, place: kitchen}
constraints:
  - {may_start: take-roast-out, after: put-roast-in-oven, delay: 120}   # roast >= 2 h
  - {may_start: turn-off-rice-heat, after: start-rice-simmering, delay: 30}  # rice >= 30 min
  - {deadline: take-roast-out, after: put-roast-in-oven, within: 120}   # roast <= 2 h
  - {deadline: turn-off-rice-heat, after: start-rice-simmering, within: 30}  # rice <= 30 min
  - {precedes: [take-roast-out, turn-off-rice-heat]}                    # roast before rice
  - {deadline: turn-off-rice-heat, after: take-roast-out, within: 1}    # within a minute
