"""The same-state front benchmark: fixed states, its jobs, their files and their quality."""
