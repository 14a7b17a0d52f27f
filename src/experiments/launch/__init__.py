"""Starting a command: ranges, validation before launch, the Hydra adapter, signals, faults, the lock."""
