# High noise: 5 cm pose error, 5 % objective noise, 15 % actuation error.
pose_xy_m: 0.05
pose_heading_rad: 0.03
clearance_m: 0.03
objective_rel: 0.05
alpha_rel: 0.15
d_rel: 0.15
margin_k: 2.0            # plan with min_clearance_m + 2 clearance_m (0.11 m)
max_collisions: 1
resample_evaluations: 0
