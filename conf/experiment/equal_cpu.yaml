# @package _global_
# Equal CPU instead of equal evaluations (issue 20): each optimiser runs at the evaluations
# per step that give it the CPU per step of a reference level, read from the committed
# calibration table conf/equal_cpu.csv (benchmarks/cpu_per_step.py measured it; README and
# docs/performance.md say where and when). The table, not a timer, sets the budget, so the
# runs stay byte-identical on every machine.
#   python -m experiments run -m +experiment=equal_cpu seed=0..29 hydra.sweep.dir=results/confirmatory/equal_cpu
# A level is <reference>@<its evaluations>: nsga2@10000 is NSGA-II's CPU per step at 10,000
# evaluations; summary.json keeps both budget.equal_cpu and the evaluations it gave.
budget:
  equal_cpu: nsga2@10000
  evaluations: ${equal_cpu_budget:${budget.equal_cpu},${algorithm.name}}
planner:
  distance: euclidean

report:
  baseline: nsga2
  # declared before the runs: the paper's claim and the physical endpoints at equal CPU
  confirmatory:
    algorithms: [mopso]
    metrics: [total_energy_J, total_time_s, physical_energy_J, physical_time_s]
    where:
      arena: [map1, map2]
      budget: {equal_cpu: [nsga2@10000]}
      planner: {distance: [euclidean]}

hydra:
  sweeper:
    params:
      arena: map1,map2
      algorithm: mopso,mopso_tuned,nsga2,smsemoa
      budget.equal_cpu: nsga2@1000,nsga2@10000
