"""What a run and a sweep leave on disk: run files, checksums, run names, progress claims."""
