"""What a run is configured with: the structured schema, the algorithms, arena files and validation."""
