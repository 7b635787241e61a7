"""Command-line entry points (Hydra). Each converts its config once and calls plain functions."""
