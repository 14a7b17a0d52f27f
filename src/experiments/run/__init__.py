"""The run app: one box-pushing run per Hydra job, and the callback that reports a sweep."""
