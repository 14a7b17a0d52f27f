# Opt-in noise handling (the paper's "dynamic optimizing algorithms"): MOPSO as in the
# paper (every key as in mopso.yaml) that re-evaluates its repository every generation.
#   reevaluate: repository members re-evaluated per generation (0 = off, the plain
#     MOPSO; at most archive_size). The fewest-sampled members go first; each member keeps
#     the running mean of all its samples (objectives and constraint values), and
#     non-dominance and the grid are re-applied to the means. The re-evaluations are paid
#     from the same budget.evaluations as the swarm (a generation costs pop_size +
#     reevaluate evaluations), so the swarm makes fewer moves. docs/noise.md ("Noise
#     handling") explains it; the code: boxpush/mopso/dynamic.py.
# Use: python -m experiments run algorithm=mopso_dynamic noise=high
defaults:
  - mopso
  - _self_

name: mopso_dynamic
label: MOPSO (dynamic)
reevaluate: 20           # members re-evaluated per generation (a 100-particle swarm: 120 per generation)
