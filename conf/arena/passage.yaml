# Passage: a 4 m long, 1.1 m wide passage through a wall, entered from off its axis.
# Tests whether the planner lines the box up before the mouth. The box with its robots is
# 0.8 m wide, plus 2 x 0.05 m minimum clearance = 0.9 m: the passage is 0.2 m wider, so
# inside it the heading must stay within about 0.15 rad of the axis (y = 5). The start is
# 3 m off the axis; the goal is up and to the right of the exit. A box that reaches the
# mouth at a bad heading wedges: the robots can only push, so it cannot back out.
name: passage
bounds: [0.0, 0.0, 16.0, 10.0]   # xmin, ymin, xmax, ymax [m]
start: [2.0, 2.0, 0.0]           # x [m], y [m], heading [rad]
goal: [14.0, 8.0]                # x [m], y [m]
obstacles:                        # the wall's two halves, x from 7 to 11 [m]
  - [[7.0, 0.0], [11.0, 0.0], [11.0, 4.45], [7.0, 4.45]]
  - [[7.0, 5.55], [11.0, 5.55], [11.0, 10.0], [7.0, 10.0]]
