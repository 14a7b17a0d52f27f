# Submitit's local executor with a parallelism cap: the cluster path (each run a pickled
# job in its own process, logs in <sweep_dir>/.submitit/) on one machine, to try cluster
# settings before sending a sweep to Slurm. Plain submitit_local starts every job at once.
#   python -m experiments run -m seed=0..9 hydra/launcher=local_submitit
#   python -m experiments run -m seed=0..9 hydra/launcher=local_submitit hydra.launcher.max_parallel=4
# The keys are submitit_local's (hydra-submitit-launcher) plus max_parallel.
_target_: hydra_plugins.boxpush_plugins.capped_local.CappedLocalLauncher
max_parallel: 2            # at most this many jobs at once (a slot frees when a job ends)
submitit_folder: ${hydra.sweep.dir}/.submitit/%j   # pickled job, result, stdout/stderr
timeout_min: 60            # [min] a job still running then is killed (re-run: it is redone)
cpus_per_task: 1           # not enforced by the local executor
gpus_per_node: null
tasks_per_node: 1          # one process per run
mem_gb: null               # not enforced by the local executor
nodes: 1                   # the local executor has one node
name: ${hydra.job.name}
stderr_to_stdout: false
