# NSGA-II tuned by the one protocol of every optimiser (docs/tuning.md):
#   python -m experiments tune algorithm=nsga2
# Optuna 5.1.0 TPESampler(seed=20, n_startup_trials=8), 20 trials, 2000 evaluations per step,
# planner.distance=lattice; training: generated arenas [100, 101, 102, 103] x run seeds [0, 1].
# Best: trial 13 of 20, objective 0.9963 (mean over instances of (E / E_ref + T / T_ref) / 2,
# reference: nsga2 as committed; 0 of its training runs failed). Trials: results/tuning/nsga2/trials.csv.
defaults:
  - nsga2
  - _self_

name: nsga2_optuna
label: NSGA-II-optuna
pop_size: 50
crossover:
  eta: 16.609021789311633
  prob: 0.5283992688834679
mutation:
  eta: 12.85923543057995
