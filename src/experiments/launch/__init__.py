"""Starting a command: ranges, checks before launch, the Hydra adapter, signals, faults, locks."""
