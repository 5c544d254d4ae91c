# Figure 2.21 (seed 2.7.9; the figure itself is lost, reconstructed from the text): the PROG
# orders going to the basement, hammering the nail and going upstairs; reading the book is
# unordered. The UTILITY rates reading highly upstairs when comfy chairs are free, and in the
# basement otherwise: it takes the four arguments of 2.7.9 (schedule, world, time, step) and
# returns 0..100 (50: does not matter).
index: hammer-and-read
name: hammer-nail-read-kant
parameters: [comfy_quotient]
constraints:
  - {true: comfy_quotient >= 0}
schema:
  - prog: p1
    body:
      - {step: go-to-basement, action: go('basement')}
      - {step: hammer-nail, action: hammer('nail')}
      - {step: go-upstairs, action: go('upstairs')}
  - {step: read-book, action: read('Critique of Pure Reason')}
utility: >-
  50 if step != 'read-book' else
  (min(100, 50 + 50 * comfy_quotient) if world['place'] == 'upstairs'
   else max(0, 50 - 50 * comfy_quotient))
