# @package hydra
# Hydra settings that both apps share (conf/config.yaml: run; conf/fronts.yaml: fronts).
# Each app sets its own job name, folders, callback and help in its own hydra: block.
job:
  chdir: false             # jobs write into hydra.runtime.output_dir explicitly
sweeper:
  params:                  # the default multirun: the paper's arenas x algorithms
    arena: map1,map2
    algorithm: mopso,nsga2
