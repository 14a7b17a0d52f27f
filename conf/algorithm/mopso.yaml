# MOPSO of Coello, Pulido & Lechuga (2004) as in the paper: boxpush.mopso.MOPSO.
# Schema: experiments.config.schema.MopsoConfig (every key of MOPSO's constructor but max_iter,
# which MOPSO derives from the planner's termination on budget.evaluations).
# docs/mopso.md explains every key; the opt-in variant is algorithm=mopso_tuned.
defaults:
  - /mopso_schema@_here_
  - _self_

_target_: boxpush.mopso.MOPSO   # built with hydra.utils.instantiate(_partial_=True)
name: mopso
label: MOPSO             # display name in tables
pop_size: 100            # particles (same key and default as NSGA-II's population)
archive_size: 100        # repository (external archive) size
n_div: 30                # adaptive-grid divisions per objective
w: 0.4                   # inertia weight
mutation_rate: 0.5       # Coello's mutation rate; decay exponent 5 / mutation_rate
grid_fitness_x: 10.0     # hypercube fitness x / count for the leader roulette
boundary: bound          # bound (paper: clip, reverse velocity) or random (re-draw)
boundary_velocity: -1.0  # factor on the velocity of a variable put on its bound
velocity: coello         # coello (paper) or smpso (constriction, Nebro et al. 2009)
velocity_limit: null     # |V| <= limit * (xu - xl); null: off for coello, 0.5 for smpso
mutation: coello         # coello (paper), polynomial or none
mutation_exponent: null  # overrides 5 / mutation_rate in the decay when set
pm_eta: 20.0             # polynomial mutation distribution index (mutation=polynomial)
pm_prob: null            # polynomial mutation probability per variable; null: 1 / n_var
pm_fraction: 0.15        # fraction of particles offered the polynomial mutation
