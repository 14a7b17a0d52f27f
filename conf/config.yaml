# Experiment configuration: one box-pushing run (python -m experiments run) or, with -m,
# the paper's sweep over arenas x algorithms x seeds (python -m experiments run -m seed=0..9).
# Schema: experiments.config.schema.Config (a mistyped key or a wrong type fails at composition).
defaults:
  - base_config            # the structured schema (experiments/config/schema.py)
  - _self_
  - arena: map1            # conf/arena/<name>.yaml
  - algorithm: mopso       # conf/algorithm/<name>.yaml
  - noise: none            # conf/noise/<level>.yaml: none (the paper), low, high
  - hydra/app: boxpush     # the hydra settings run and fronts share (conf/hydra/app/)
  - override hydra/launcher: joblib   # n_jobs=-1: all cores; hydra/launcher=basic: one at a time

seed: 0                    # run seed; every step's optimiser seed is drawn from it

budget:
  evaluations: 10000       # problem evaluations per step, the same for every algorithm

# Model constants and decision-variable bounds (boxpush.ModelParams), SI units.
model:
  box_length_m: 1.2        # L [m], box length along its heading
  box_width_m: 0.8         # W [m], the rear edge EF the robots push on
  mass_kg: 40.0            # m [kg], box mass
  contact_offset_m: 0.25   # [m] each contact point's distance from the centre of EF
  robot_radius_m: 0.15     # [m] robots are discs centred this far behind their contacts
  k_time: 20.0             # t3 = k_time * sqrt(S) [s / sqrt(m)]
  k_energy: 400.0          # E3 = k_energy * S [J / m]
  k_penalty: 500.0         # E4 = k_penalty * 2^(-clearance / 1 m) [J]
  epsilon_m: 0.3           # [m] goal reached when the box centre is this close to the goal
  min_clearance_m: 0.05    # [m] hard constraint: swept clearance of box and robots >= this
  alpha_max_rad: 1.0471975511965976   # [rad] turn alpha in [-alpha_max, alpha_max] (pi/3)
  d1_min_m: 0.05           # [m] the pivot keeps this distance from both contact points
  f_rot_min_n: 5.0         # [N] lower bound of the rotation force
  f_rot_max_n: 100.0       # [N] upper bound of the rotation force
  f_trans_min_n: 5.0       # [N] lower bound of the translation force
  f_trans_max_n: 100.0     # [N] upper bound of the translation force
  d_min_m: 0.0             # [m] lower bound of the translation distance
  d_max_m: 2.0             # [m] upper bound of the translation distance

planner:
  max_steps: 30            # steps before a run ends with status max_steps (at most 100,000)
  distance: euclidean      # distance to goal S: euclidean (paper's eq. 12), geodesic or lattice
  geodesic_cell_m: 0.1     # [m] grid cell of the geodesic distance
  geodesic_max_cells: 4000000  # a larger geodesic grid is refused before the run (~0.8 GB)
  # lattice: a cost-to-go over the box's pose (x, y, heading), built once per arena and
  # model and cached on disk (docs/model.md); these keys are read only by distance=lattice
  lattice_cell_m: 0.2      # [m] position cell of the lattice
  lattice_headings: 32     # heading bins over a full turn (a multiple of 4)
  lattice_turn_bins: 2     # turn primitives of 1..this many heading bins, either way
  lattice_push_cells: 4    # primitives push the box at most this many cells
  lattice_margin_m: 0.05   # [m] the lattice's motions keep model.min_clearance_m + this
  lattice_dead_end_m: 20.0 # [m] added to S where the box has no collision-free way on
  lattice_max_nodes: 4000000  # memory bound: cells in x * cells in y * headings
  lattice_cache_dir: null  # null: $BOXPUSH_LATTICE_CACHE, else ~/.cache/boxpush/lattice
  progress_tol_m: 0.001    # [m] a step gaining less than this towards the goal stalls
  stall_patience: 3        # this many stalled steps in a row end the run as stuck
  # The decision rule that takes one solution of each step's front (boxpush.decision;
  # docs/fronts.md#planning-with-a-fixed-normalisation): front = the paper's least sum of
  # objectives min-max normalised over the front found; fixed = the least f1/s + f2/J, with
  # [s, J] = decision_scale, or null: the objectives of the step's null move (no turn, no push)
  decision: front
  decision_scale: null     # [time s, energy J]: the fixed rule's divisors (read by fixed only)

# Noisy sensing and acting (boxpush.noise; docs/model.md "Noise"): all zero is the paper's
# noise-free model, and then the runs are byte-identical to the reference.
noise:
  pose_xy_m: 0.0           # [m] perceived box centre: Gaussian error per axis, per step
  pose_heading_rad: 0.0    # [rad] perceived heading error, per step
  clearance_m: 0.0         # [m] measured clearance error, per evaluation (penalty and constraint)
  objective_rel: 0.0       # each objective value times (1 + N(0, this)), per evaluation
  alpha_rel: 0.0           # executed turn = commanded * (1 + N(0, this))
  d_rel: 0.0               # executed push = commanded * (1 + N(0, this))
  margin_k: 0.0            # plan with clearance >= min_clearance_m + margin_k * clearance_m
  max_collisions: 1        # the run ends "collided" after this many contacts
  resample_evaluations: 0  # of each step's budget, kept back to resample the final front

output:
  recording: true          # write recording.rrd (rerun) into every run directory

report:                    # the sweep's report (python -m experiments report DIR --baseline NAME)
  baseline: nsga2          # algorithm.name that every other algorithm is compared with
  # The comparisons that test a claim (docs/statistics.md#families): Holm runs within this
  # family only; every other comparison is exploratory. The default is the paper's claim.
  # null: no confirmatory family.
  confirmatory:
    algorithms: [mopso]                        # each against the baseline
    metrics: [total_energy_J, total_time_s]
    where:                                     # config values a group must have
      arena: [map1, map2]
      budget: {evaluations: [10000]}
      planner: {distance: [euclidean]}
  equivalence_margin: 0.01 # TOST margin and Bayesian ROPE: +-this fraction of the baseline median

hydra:
  job:
    name: boxpush
  run:
    dir: results/runs/${now:%Y-%m-%d}_${now:%H-%M-%S}_${arena.name}_${algorithm.name}_seed${seed}
  sweep:
    dir: results/sweeps/${now:%Y-%m-%d}_${now:%H-%M-%S}
    # <arena>_<algorithm>_seed<seed>, then _key=value for every other overridden key, e.g.
    # map1_mopso_seed0_distance=geodesic (experiments/rundir/runnames.py), so no two jobs share one
    subdir: ${run_name:${arena.name},${algorithm.name},${seed},${hydra.overrides.task}}
  callbacks:
    report:
      _target_: experiments.run.callbacks.ReportCallback
  help:
    app_name: python -m experiments run
    header: |
      ${hydra.help.app_name}: plan box-pushing runs (one run, or a sweep with -m).
      Example: python -m experiments run -m seed=0..9   (2 arenas x 2 algorithms x 10 seeds)
