# World Map 2: a 24 m x 14 m hall; five convex obstacles crowd the diagonal to the goal.
name: map2
bounds: [0.0, 0.0, 24.0, 14.0]   # xmin, ymin, xmax, ymax [m]
start: [2.0, 11.5, 0.0]          # x [m], y [m], heading [rad]
goal: [22.0, 2.5]                # x [m], y [m]
obstacles:                        # convex polygons, [x, y] vertices [m]
  - [[6.5, 9.6], [9.0, 9.2], [9.5, 11.5], [7.0, 12.5]]
  - [[4.0, 5.0], [7.0, 5.5], [6.0, 8.0]]
  - [[11.5, 5.0], [14.0, 5.8], [13.0, 7.2], [11.0, 6.5]]
  - [[16.2, 7.0], [19.2, 6.5], [18.7, 9.5], [16.7, 9.0]]
  - [[17.0, 1.0], [19.0, 1.5], [18.5, 3.8], [17.2, 3.5]]
