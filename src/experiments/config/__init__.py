"""What a run is configured with: its schema, the algorithms, arena files, validation."""
