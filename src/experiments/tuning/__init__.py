"""Tuning every optimiser by one protocol: seeded Optuna TPE over planned runs."""
