"""Figures. They read histories, saved Parquet or analysis results only.

No backend is chosen here (a notebook keeps its inline backend); the command line sets
``MPLBACKEND=Agg`` before anything imports matplotlib.
"""

import logging

logging.getLogger("matplotlib").setLevel(logging.WARNING)
