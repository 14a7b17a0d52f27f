"""Looking at runs: the rerun recording, its blueprint, and the viewer."""
