# Same-state front quality: python -m experiments fronts -m seed=0..9
# Every optimiser at the same fixed states per arena (experiments/front_states.py), one job
# per arena x algorithm x budget x distance x seed; at the end of the multirun the sweep
# folder gets front_quality.csv / .md and figures (experiments/front_quality.py).
# Schema: experiments.fronts.app.FrontsConfig (experiments.config.schema.Config plus `fronts`).
# The experiment overlays work here too: python -m experiments fronts -m +experiment=extended seed=0..9
defaults:
  - fronts_base_config     # the structured schema (experiments/fronts.py)
  - _self_
  - arena: map1            # conf/arena/<name>.yaml
  - algorithm: mopso       # conf/algorithm/<name>.yaml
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
  baseline: nsga2          # algorithm.name the statistics compare the others with

hydra:
  job:
    name: fronts
    chdir: false
  run:
    dir: results/fronts/${now:%Y-%m-%d}_${now:%H-%M-%S}_${arena.name}_${algorithm.name}_seed${seed}
  sweep:
    dir: results/fronts/${now:%Y-%m-%d}_${now:%H-%M-%S}
    subdir: ${arena.name}_${algorithm.name}_e${budget.evaluations}_${planner.distance}_seed${seed}
  sweeper:
    params:                # the default: the paper's arenas and optimisers
      arena: map1,map2
      algorithm: mopso,nsga2
  callbacks:
    front_quality:
      _target_: experiments.fronts.app.FrontQualityCallback
  help:
    app_name: python -m experiments fronts
    header: |
      ${hydra.help.app_name}: every optimiser at the same fixed states (a sweep with -m).
      Example: python -m experiments fronts -m seed=0..9   (2 arenas x 2 algorithms x 10 seeds)
