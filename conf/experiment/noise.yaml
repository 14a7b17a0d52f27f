# @package _global_
# The paper's future work: noisy sensing and acting (boxpush.noise), with and without the
# noise handling that resamples the final front inside the same budget (2,000 of 10,000),
# and MOPSO's own noise handling (algorithm=mopso_dynamic: it re-evaluates and averages its
# repository every generation, inside the same budget).
#   python -m experiments run -m +experiment=noise seed=0..9      (540 runs)
# Noise levels are the config group conf/noise/ (none, low, high). The distance is the
# heading-aware lattice for every arena, so that the harder arena (utrap, which the
# straight-line distance cannot solve) is comparable with the paper's two.
planner:
  distance: lattice
hydra:
  sweeper:
    params:
      arena: map1,map2,utrap
      algorithm: mopso,mopso_dynamic,nsga2
      noise: none,low,high
      noise.resample_evaluations: 0,2000
