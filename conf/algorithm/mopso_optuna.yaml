# MOPSO tuned by the one protocol of every optimiser (docs/tuning.md):
#   python -m experiments tune algorithm=mopso
# Optuna 5.1.0 TPESampler(seed=20, n_startup_trials=8), 20 trials, 2000 evaluations per step,
# planner.distance=lattice; training: generated arenas [100, 101, 102, 103] x run seeds [0, 1].
# Best: trial 6 of 20, objective 0.9961 (mean over instances of (E / E_ref + T / T_ref) / 2,
# reference: nsga2 as committed; 0 of its training runs failed). Trials: results/tuning/mopso/trials.csv.
defaults:
  - mopso
  - _self_

name: mopso_optuna
label: MOPSO-optuna
pop_size: 50
archive_size: 156
n_div: 29
w: 0.5933852600225126
mutation_rate: 0.11169253973306094
grid_fitness_x: 12.547574508947452
velocity: smpso
mutation: coello
