# Task selection for the Forbin planner (seed section 6.4, Tables 6.4 and 6.5).
#
# Make a widget (on its shelf by time 35) and a gizmo. Each needs the right bit in the lathe,
# by one of three plans that evaporate each other (section 4.5): 1 nothing (the bit is
# already there), 2 put the bit into an empty chuck, 3 take the old bit out, put the right
# one in and return the old one to the rack. The lathe runs 11 units for a widget and 14 for
# a gizmo (the text says the reverse; Table 6.5 uses these). While it runs the chuck may not
# change (a restriction released 11 / 14 after the button is pushed). Every action takes 1.
# Table 6.5's answer finishes at 46.
domain: factory
name: forbin-factory
start: {place: bit-rack, time: 0, chuck: null}
hands: [hand1, hand2]
distances:                    # Table 6.4, travel times
  hopper: {chuck: 2, control: 3, bit-rack: 3, widget-shelf: 5, gizmo-shelf: 6}
  chuck: {control: 1, bit-rack: 3, widget-shelf: 5, gizmo-shelf: 5}
  control: {bit-rack: 3, widget-shelf: 6, gizmo-shelf: 5}
  bit-rack: {widget-shelf: 3, gizmo-shelf: 3}
  widget-shelf: {gizmo-shelf: 2}
tasks:
  # widget: the three bit plans
  - {name: widget-bit-there, action: check-bit, bit: widget, duration: 0}
  - {name: widget-get-bit, action: get-bit, bit: widget, place: bit-rack, duration: 1}
  - {name: widget-put-bit, action: put-bit, bit: widget, place: chuck, duration: 1,
     after: [widget-get-bit]}
  - {name: widget-swap-get-bit, action: get-bit, bit: widget, place: bit-rack, duration: 1}
  - {name: widget-swap-remove-bit, action: remove-bit, keep: widget, place: chuck,
     duration: 1}
  - {name: widget-swap-put-bit, action: put-bit, bit: widget, place: chuck, duration: 1,
     after: [widget-swap-get-bit, widget-swap-remove-bit]}
  - {name: widget-swap-return-bit, action: return-bit, keep: widget, place: bit-rack,
     duration: 1, after: [widget-swap-remove-bit]}
  # widget: run the lathe, store the widget
  - {name: widget-push-button, action: push-button, bit: widget, place: control, duration: 1,
     after: [widget-bit-there, widget-put-bit, widget-swap-put-bit]}
  - {name: widget-get, action: get-product, product: widget, place: hopper, duration: 1}
  - {name: widget-put, action: put-product, product: widget, place: widget-shelf,
     duration: 1, deadline: 35, after: [widget-get]}
  # gizmo: the three bit plans
  - {name: gizmo-bit-there, action: check-bit, bit: gizmo, duration: 0}
  - {name: gizmo-get-bit, action: get-bit, bit: gizmo, place: bit-rack, duration: 1}
  - {name: gizmo-put-bit, action: put-bit, bit: gizmo, place: chuck, duration: 1,
     after: [gizmo-get-bit]}
  - {name: gizmo-swap-get-bit, action: get-bit, bit: gizmo, place: bit-rack, duration: 1}
  - {name: gizmo-swap-remove-bit, action: remove-bit, keep: gizmo, place: chuck,
     duration: 1}
  - {name: gizmo-swap-put-bit, action: put-bit, bit: gizmo, place: chuck, duration: 1,
     after: [gizmo-swap-get-bit, gizmo-swap-remove-bit]}
  - {name: gizmo-swap-return-bit, action: return-bit, keep: gizmo, place: bit-rack,
     duration: 1, after: [gizmo-swap-remove-bit]}
  # gizmo: run the lathe, store the gizmo
  - {name: gizmo-push-button, action: push-button, bit: gizmo, place: control, duration: 1,
     after: [gizmo-bit-there, gizmo-put-bit, gizmo-swap-put-bit]}
  - {name: gizmo-get, action: get-product, product: gizmo, place: hopper, duration: 1}
  - {name: gizmo-put, action: put-product, product: gizmo, place: gizmo-shelf, duration: 1,
     after: [gizmo-get]}
constraints:
  - {may_start: widget-get, after: widget-push-button, delay: 11}    # the widget run
  - {may_start: gizmo-get, after: gizmo-push-button, delay: 14}      # the gizmo run
alternatives:
  - name: widget-bit
    plans: [[widget-bit-there], [widget-get-bit, widget-put-bit],
            [widget-swap-get-bit, widget-swap-remove-bit, widget-swap-put-bit,
             widget-swap-return-bit]]
  - name: gizmo-bit
    plans: [[gizmo-bit-there], [gizmo-get-bit, gizmo-put-bit],
            [gizmo-swap-get-bit, gizmo-swap-remove-bit, gizmo-swap-put-bit,
             gizmo-swap-return-bit]]
restrictions:
  - {name: widget-run, property: chuck, filter: unchanged,
     trigger: {if_scheduled: widget-push-button}, release: {rel_time: 11}}
  - {name: gizmo-run, property: chuck, filter: unchanged,
     trigger: {if_scheduled: gizmo-push-button}, release: {rel_time: 14}}
