# World Map 1: a 20 m x 12 m hall with four convex obstacles between start and goal.
name: map1
bounds: [0.0, 0.0, 20.0, 12.0]   # xmin, ymin, xmax, ymax [m]
start: [2.0, 2.0, 0.0]           # x [m], y [m], heading [rad]
goal: [18.0, 10.0]               # x [m], y [m]
obstacles:                        # convex polygons, [x, y] vertices [m]
  - [[6.0, 3.0], [8.5, 3.0], [8.5, 6.0], [6.0, 6.0]]
  - [[11.0, 5.5], [13.5, 6.0], [12.5, 9.0], [10.5, 8.0]]
  - [[14.0, 1.0], [16.5, 1.0], [16.0, 4.0]]
  - [[3.0, 7.5], [5.0, 7.0], [5.5, 9.5], [3.5, 10.0]]
