"""boxpush's Hydra plugins (Hydra loads launchers and sweepers only from hydra_plugins)."""
