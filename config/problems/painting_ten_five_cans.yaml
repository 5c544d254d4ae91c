# The widget painting factory (seed 5.1, Figures 5.1, 5.8, 5.9): paint ten widgets with five
# cans of paint. A can paints two widgets; the painter's reservoir holds several cans; the
# robot carries one item at a time and stays at the painter while a widget is painted. Two
# ordered loops: get-paint / fill-painter (5 times) and get-widget / paint-widget /
# put-away-widget (10 times). Figure 5.1 is lost; the layout puts the paint stock next to the
# painted-widget stock and the widget stock next to the painter, so that after a widget is
# put away the robot fetches paint, and after filling the painter it fetches a widget
# (section 5.2). Result: the sequence of Figure 5.8, condensed into Figure 5.9's two blocks
# of 5 iterations each.
domain: workcell
name: painting_ten_five_cans
start: {time: 0, place: painter, hand: empty, painter: 0}
speed: 1.0
coordinates:
  painter: [0.0, 0.0]
  widget-stock: [0,3]
  paint-stock: [6,0]
  painted-widgets: [6,1]
counters: {painter: [0, 20]}
tasks:
  - {name: get-paint, place: paint-stock, hand: [empty, paint], duration: 1}
  - {name: fill-painter, place: painter, hand: [paint, empty], change: {painter: 2},
     duration: 1}
  - {name: get-widget, place: widget-stock, hand: [empty, widget], duration: 1}
  - {name: paint-widget, place: painter, hand: [widget, widget], change: {painter: -1},
     duration: 2}
  - {name: put-away-widget, place: painted-widgets, hand: [widget, empty], duration: 1}
loops:
  - {name: paint, tasks: [get-paint, fill-painter], repeat: {times: 5}}
  - {name: widgets, tasks: [get-widget, paint-widget, put-away-widget], repeat: {times: 10}}
