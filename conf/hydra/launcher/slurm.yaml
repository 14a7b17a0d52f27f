# Slurm through hydra-submitit-launcher (pip install -e ".[slurm]"): one Slurm array job
# per sweep, one array task per run. The repository, its virtual environment and the sweep
# folder must be on a file system that every node sees at the same path.
#   python -m experiments run -m seed=0..9 hydra/launcher=slurm hydra.launcher.partition=cpu
# Any key of submitit_slurm works: hydra.launcher.account=..., hydra.launcher.qos=...,
# hydra.launcher.additional_parameters='{mail-type: END}'. Keep the submitting process
# alive until the sweep ends (tmux, screen or nohup); if it dies, the jobs still finish:
# `python -m experiments report DIR` then writes the report.
defaults:
  - submitit_slurm         # hydra-submitit-launcher's schema; this file sets its defaults

partition: null            # Slurm partition (null: the cluster's default partition)
timeout_min: 60            # [min] wall-time limit of one run (a default-budget run: ~1 min)
cpus_per_task: 1           # a run is single-threaded (numpy in one thread)
mem_gb: 1                  # [GB] per run: a default run peaks well under 1 GB
array_parallelism: 64      # at most this many runs at once (Slurm's array throttle %64)
max_num_timeout: 0         # a timed-out run is not resubmitted; re-run the sweep to redo it
# Shell lines run in the job script before the run: make the job's environment the
# submitting one (a virtual environment is activated; nothing is done without one).
# ${oc.env:...} is resolved once, when the sweep is submitted.
setup:
  - "export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1"
  - "if [ -n '${oc.env:VIRTUAL_ENV,}' ]; then . '${oc.env:VIRTUAL_ENV,}/bin/activate'; fi"
