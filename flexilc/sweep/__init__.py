"""Sweeps: the Hydra sweeper flexilc runs multiruns with, and ``flexilc collect``."""
