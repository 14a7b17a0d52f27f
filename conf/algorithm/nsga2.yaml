# NSGA-II (Deb et al. 2002) as implemented by pymoo: pymoo.algorithms.moo.nsga2.NSGA2.
# Schema: experiments.config.NSGA2Config.
defaults:
  - /nsga2_schema@_here_
  - _self_

name: nsga2
pop_size: 100          # population (same key and default as MOPSO's swarm)
sbx_eta: 15.0          # SBX crossover distribution index (pymoo default)
sbx_prob: 0.9          # SBX crossover probability (pymoo default)
pm_eta: 20.0           # polynomial mutation distribution index (pymoo default)
