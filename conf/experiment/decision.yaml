# @package _global_
# The decision rule against the fronts (issue 20, docs/fronts.md#planning-with-a-fixed-
# normalisation): the paper's arenas x four optimisers at 10,000 evaluations per step with
# the Euclidean distance, each planned with the paper's rule (planner.decision=front: min-max
# over the front found) and with the fixed one (planner.decision=fixed: objectives divided
# by the step's null-move objectives). Table III gets one block per rule.
#   python -m experiments run -m +experiment=decision seed=0..9    (160 runs)
# The front rule's runs of mopso and nsga2 are the paper's sweep (results/reference/), in
# directories named ..._decision=front.
budget:
  evaluations: 10000
planner:
  distance: euclidean

# No claim of the paper is about the fixed rule: every comparison is exploratory.
report:
  baseline: nsga2
  confirmatory: null

hydra:
  sweeper:
    params:
      arena: map1,map2
      algorithm: mopso,mopso_tuned,nsga2,smsemoa
      planner.decision: front,fixed
