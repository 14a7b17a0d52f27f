# @package _global_
# The extended experiment: every arena x four optimisers x four budgets x three distances.
#   python -m experiments run -m +experiment=extended seed=0..9      (2,880 runs)
#   python -m experiments fronts -m +experiment=extended seed=0..9   (same-state fronts)
# Arenas: the paper's map1, map2, and passage, utrap, slalom, large (conf/arena/).
# Budgets are evaluations per step; every algorithm gets the same population (100).
# max_steps is 80 because the large arena takes about 34 steps corner to corner; every
# other arena ends (goal or stuck) in far fewer, so the cap changes nothing there.
# The committed subset (results/extended/README.md) narrows this grid from the command line.
planner:
  max_steps: 80
hydra:
  sweeper:
    params:
      arena: map1,map2,passage,utrap,slalom,large
      algorithm: mopso,mopso_tuned,nsga2,smsemoa
      budget.evaluations: 1000,2000,5000,10000
      planner.distance: euclidean,geodesic,lattice
