# @package _global_
# The paper's claim as a confirmatory experiment at 30 seeds (issue 20): the paper's sweep
# (map1, map2 x MOPSO, NSGA-II at 10,000 evaluations per step, the Euclidean distance, every
# other default), with its family declared before the runs.
#   python -m experiments run -m +experiment=confirmatory seed=0..29 hydra.sweep.dir=results/confirmatory/paper
# results/reference/ stays the 10-seed paper sweep; seeds 0-9 here give byte-identical
# steps.csv to it. 30 seeds: at 30 vs 30 and Holm over 8 comparisons the first Holm step
# detects A12 >= 0.76 with 80 % power (10 seeds: 0.885 over 4; families.csv prints it).
budget:
  evaluations: 10000
planner:
  distance: euclidean

# Declared before the runs: the faithful MOPSO against NSGA-II on both maps, on the paper's
# totals (its claim) and on what the robots spend (physical energy and time, the primary
# endpoints beside them); Holm over these 8 comparisons.
report:
  baseline: nsga2
  confirmatory:
    algorithms: [mopso]
    metrics: [total_energy_J, total_time_s, physical_energy_J, physical_time_s]
    where:
      arena: [map1, map2]
      budget: {evaluations: [10000]}
      planner: {distance: [euclidean]}

hydra:
  sweeper:
    params:
      arena: map1,map2
      algorithm: mopso,nsga2
