# Low noise: centimetre pose error, 1 % objective noise, 5 % actuation error.
pose_xy_m: 0.02
pose_heading_rad: 0.01
clearance_m: 0.01
objective_rel: 0.01
alpha_rel: 0.05
d_rel: 0.05
margin_k: 2.0            # plan with min_clearance_m + 2 clearance_m (0.07 m)
max_collisions: 1
resample_evaluations: 0
