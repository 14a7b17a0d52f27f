# No noise: the paper's model (the defaults of conf/config.yaml's noise node).
pose_xy_m: 0.0
pose_heading_rad: 0.0
clearance_m: 0.0
objective_rel: 0.0
alpha_rel: 0.0
d_rel: 0.0
margin_k: 0.0
max_collisions: 1
resample_evaluations: 0
