# The one tuning protocol of every optimiser (python -m experiments tune algorithm=NAME;
# docs/tuning.md). Every algorithm gets the same sampler, trials, budget per step, training
# instances, reference and score; only its search space (conf/tuning/space/NAME.yaml)
# differs. Any key can be set on the command line as key=value (e.g. trials=4).
algorithm: null            # the optimiser tuned: a conf/algorithm name with a space file
action: tune               # tune | test (default vs tuned on the test instances) | summary (test.md from test.csv) | curve
trials: 20                 # trials per optimiser, evaluated one after another
sampler_seed: 20           # Optuna TPESampler(seed=...)
startup_trials: 8          # TPE's random trials before it models the history
budget_evaluations: 2000   # budget.evaluations of every run of every trial
planner:                   # planner keys of every run (distance=lattice: every run can reach)
  distance: lattice
  max_steps: 30
reference_algorithm: nsga2 # each instance's reference: this default config's run (the same for all)
failure_score: 2.0         # an instance not reached scores this (twice the reference)
train:                     # the training instances: generated arenas x run seeds
  generator_seeds: [100, 101, 102, 103]
  run_seeds: [0, 1]
test:                      # never seen by the tuner: other generated seeds and the hand-made arenas
  generator_seeds: [200, 201, 202, 203, 204]
  arenas: [map1, map2, passage, utrap, slalom]
  run_seeds: [0, 1, 2]
out: results/tuning        # trials, references, curves, test results
config_dir: conf/algorithm # where the tuned <algorithm>_optuna.yaml is written; null: not written
jobs: 2                    # processes that plan a trial's instances (results do not depend on it)
