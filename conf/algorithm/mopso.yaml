# MOPSO of Coello, Pulido & Lechuga (2004) as in the paper: boxpush.mopso.MOPSO.
# Schema: experiments.config.MopsoConfig (every key of MOPSO's constructor but max_iter,
# which the planner derives from the evaluation budget budget.evaluations).
defaults:
  - /mopso_schema@_here_
  - _self_

name: mopso
pop_size: 100          # particles (same key and default as NSGA-II's population)
archive_size: 100      # repository (external archive) size
n_div: 30              # adaptive-grid divisions per objective
w: 0.4                 # inertia weight
mutation_rate: 0.5     # Coello's mutation rate; decay exponent 5 / mutation_rate
boundary: bound        # bound (paper: clip, reverse velocity) or random (re-draw)
velocity: coello       # coello (paper) or smpso (constriction, Nebro et al. 2009)
mutation: coello       # coello (paper), polynomial or none
