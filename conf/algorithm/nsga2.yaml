# NSGA-II (Deb et al. 2002) as implemented by pymoo: pymoo.algorithms.moo.nsga2.NSGA2.
# Schema: experiments.config.schema.NSGA2Config. Operators are nested _target_ nodes.
defaults:
  - /nsga2_schema@_here_
  - _self_

_target_: pymoo.algorithms.moo.nsga2.NSGA2
name: nsga2
label: NSGA-II         # display name in tables
pop_size: 100          # population (same key and default as MOPSO's swarm)
crossover:
  _target_: boxpush.operators.SBX   # pymoo's SBX, power portable
  eta: 15.0            # SBX distribution index (pymoo default)
  prob: 0.9            # SBX crossover probability (pymoo default)
mutation:
  _target_: boxpush.operators.PM     # pymoo's PM, power portable
  eta: 20.0            # polynomial mutation distribution index (pymoo default)
survival:              # pymoo's, ties sorted stably: the same on every CPU (boxpush.operators)
  _target_: boxpush.operators.RankAndCrowding
