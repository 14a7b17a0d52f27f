# U-trap: a U-shaped pocket (3 m deep, 5.2 m wide inside) opens towards the start, right in
# front of the goal. The straight-line distance leads the box into the pocket, where it
# sticks against the base; a planner must go round the U (above or below it).
name: utrap
bounds: [0.0, 0.0, 20.0, 12.0]   # xmin, ymin, xmax, ymax [m]
start: [2.0, 6.0, 0.0]           # x [m], y [m], heading [rad]
goal: [16.0, 6.0]                # x [m], y [m], behind the base of the U
obstacles:                        # the U: base, lower arm, upper arm [m]
  - [[12.0, 3.0], [12.4, 3.0], [12.4, 9.0], [12.0, 9.0]]
  - [[9.0, 3.0], [12.0, 3.0], [12.0, 3.4], [9.0, 3.4]]
  - [[9.0, 8.6], [12.0, 8.6], [12.0, 9.0], [9.0, 9.0]]
