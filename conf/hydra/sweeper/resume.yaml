# Hydra's basic sweeper that leaves out the jobs whose run directory is already complete
# (hydra_plugins/boxpush_plugins/resume_sweeper.py): re-running a sweep into its folder
# sends only the missing runs to the launcher. `python -m experiments run -m` selects it
# unless hydra/sweeper=... is given; hydra/sweeper=basic sends every job again (complete
# runs are then skipped inside each job).
_target_: hydra_plugins.boxpush_plugins.resume_sweeper.ResumeSweeper
max_batch_size: null       # jobs handed to the launcher at once (null: all)
params: null               # the swept keys; conf/config.yaml sets hydra.sweeper.params
