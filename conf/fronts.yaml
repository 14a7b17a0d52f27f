# Same-state front quality: python -m experiments fronts -m seed=0..9
# Every optimiser at the same fixed states per arena (experiments/fronts/states.py), one job
# per arena x algorithm x budget x distance x seed; at the end of the multirun the sweep
# folder gets front_quality.csv / .md and figures (experiments/fronts/quality.py).
# Schema: experiments.config.schema.FrontsConfig (the run schema Config plus `fronts`).
# The experiment overlays work here too: python -m experiments fronts -m +experiment=extended seed=0..9
defaults:
  - fronts_base_config     # the structured schema (experiments/config/schema.py)
  - _self_
  - arena: map1            # conf/arena/<name>.yaml
  - algorithm: mopso       # conf/algorithm/<name>.yaml
  - hydra/app: boxpush     # the hydra settings run and fronts share (conf/hydra/app/)
  - override hydra/launcher: joblib

seed: 0                    # job seed; the optimiser seed of state i is drawn from it
budget:
  evaluations: 10000       # problem evaluations at every state, the same for every algorithm
planner:
  distance: euclidean      # distance to goal S in the objectives: euclidean, geodesic or lattice
output:
  recording: false         # no recordings in this benchmark

fronts:
  checkpoints: 10          # anytime snapshots per state, evenly spaced in evaluations
report:
  baseline: nsga2          # algorithm.name the statistics compare the others with (as in run)

hydra:
  job:
    name: fronts
  run:
    dir: results/fronts/${now:%Y-%m-%d}_${now:%H-%M-%S}_${arena.name}_${algorithm.name}_seed${seed}
  sweep:
    dir: results/fronts/${now:%Y-%m-%d}_${now:%H-%M-%S}
    # <arena>_<algorithm>_e<evaluations>_<distance>_seed<seed> (experiments/rundir/runnames.py)
    subdir: ${fronts_job_name:${arena.name},${algorithm.name},${budget.evaluations},${planner.distance},${seed}}
  callbacks:
    front_quality:
      _target_: experiments.fronts.app.FrontQualityCallback
  help:
    app_name: python -m experiments fronts
    header: |
      ${hydra.help.app_name}: every optimiser at the same fixed states (a sweep with -m).
      Example: python -m experiments fronts -m seed=0..9   (2 arenas x 2 algorithms x 10 seeds)
