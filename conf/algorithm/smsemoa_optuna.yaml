# SMS-EMOA tuned by the one protocol of every optimiser (docs/tuning.md):
#   python -m experiments tune algorithm=smsemoa
# Optuna 5.1.0 TPESampler(seed=20, n_startup_trials=8), 20 trials, 2000 evaluations per step,
# planner.distance=lattice; training: generated arenas [100, 101, 102, 103] x run seeds [0, 1].
# Best: trial 5 of 20, objective 0.9970 (mean over instances of (E / E_ref + T / T_ref) / 2,
# reference: nsga2 as committed; 0 of its training runs failed). Trials: results/tuning/smsemoa/trials.csv.
defaults:
  - smsemoa
  - _self_

name: smsemoa_optuna
label: SMS-EMOA-optuna
pop_size: 50
crossover:
  eta: 4.558337343682673
  prob: 0.8857225691792814
mutation:
  eta: 26.644285953484065
