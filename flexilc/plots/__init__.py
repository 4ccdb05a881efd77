"""Figures (matplotlib, Agg). They read histories, saved Parquet or analysis results only."""

import logging

import matplotlib

matplotlib.use("Agg")
logging.getLogger("matplotlib").setLevel(logging.WARNING)
