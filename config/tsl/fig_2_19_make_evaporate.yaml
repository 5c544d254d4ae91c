# Figure 2.19 (seed 2.7.8): two ways to send a message; scheduling one evaporates the other.
index: send-message
name: telegram-or-letter
parameters: []
constraints:
  - {if_scheduled: send-telegram, then: {make_evaporate: [send-letter]}}
  - {if_scheduled: send-letter, then: {make_evaporate: [send-telegram]}}
schema:
  - {step: send-telegram, action: send_telegram()}
  - {step: send-letter, action: send_letter()}
