"""Figures; every module here imports matplotlib lazily, inside its plotting functions."""
