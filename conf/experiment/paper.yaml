# @package _global_
# The paper's experiment (Table III): 2 arenas x MOPSO, NSGA-II at 10,000 evaluations per
# step, the Euclidean distance (the paper's eq. 12) and every other default. This is what
# `python -m experiments run -m seed=0..9` already does; the overlay names it, so that
#   python -m experiments run -m +experiment=paper seed=0..9
# is the same sweep (byte-identical steps.csv to results/reference/).
budget:
  evaluations: 10000
planner:
  distance: euclidean

# The claim this experiment tests (its confirmatory family, declared before the runs): the
# faithful MOPSO against NSGA-II on total energy and total time, on both maps, at 10,000
# evaluations with the Euclidean distance. conf/config.yaml holds the same as its default.
report:
  baseline: nsga2
  confirmatory:
    algorithms: [mopso]
    metrics: [total_energy_J, total_time_s]
    where:
      arena: [map1, map2]
      budget: {evaluations: [10000]}
      planner: {distance: [euclidean]}

hydra:
  sweeper:
    params:
      arena: map1,map2
      algorithm: mopso,nsga2
