# Ray through hydra-ray-launcher (pip install -e ".[ray]"): a local Ray on this machine,
# or an existing Ray cluster. Replaces the plugin's own hydra/launcher=ray config (same
# schema, RayLauncherConf) with one that works on an existing cluster too.
#   python -m experiments run -m seed=0..9 hydra/launcher=ray                   local Ray
#   python -m experiments run -m seed=0..9 hydra/launcher=ray hydra.launcher.ray.init.address=auto
#     (from a node of a cluster started with `ray start`; or address=ray://HEAD:10001)
# Workers must see the repository and the sweep folder at the same path (a shared file
# system): the sweep folder is made absolute before the jobs are sent.
_target_: hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher
ray:
  init:                    # keyword arguments of ray.init()
    # local: always a new Ray on this machine (null would join the last `ray start` cluster
    # recorded in /tmp/ray/ray_current_cluster, and hang if it is gone); auto, HOST:6379
    # or ray://HOST:10001: join an existing cluster
    address: local
    # The plugin always passes object_store_memory (75 MiB) unless the key is set, and Ray
    # refuses it when joining a cluster: null lets Ray size it (locally: 30 % of memory).
    object_store_memory: null
  remote:                  # options of ray.remote() for every run
    num_cpus: 1            # one core per run: Ray runs as many runs at once as it has cores
