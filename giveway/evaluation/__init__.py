"""Trials, metrics, scenarios and plots. Uses the env and policies, never training."""
