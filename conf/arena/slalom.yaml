# Slalom: three thin (0.1 m) walls, alternately from the bottom and the top wall, leave 3 m
# gaps at alternate ends: the box must weave through them. The straight line to the goal
# runs into the first wall; thin walls also test that the swept-collision test and the
# lattice's edges never let the box jump through one.
name: slalom
bounds: [0.0, 0.0, 24.0, 10.0]   # xmin, ymin, xmax, ymax [m]
start: [2.0, 2.0, 0.0]           # x [m], y [m], heading [rad]
goal: [22.0, 8.0]                # x [m], y [m]
obstacles:                        # thin walls [m]
  - [[6.0, 0.0], [6.1, 0.0], [6.1, 7.0], [6.0, 7.0]]
  - [[12.0, 3.0], [12.1, 3.0], [12.1, 10.0], [12.0, 10.0]]
  - [[18.0, 0.0], [18.1, 0.0], [18.1, 7.0], [18.0, 7.0]]
