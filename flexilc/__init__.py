"""flexilc: iterative learning control experiments on elastic-joint robot arms.

The core (plant, reference, feedback, learners, scenario, driver) is pure: it takes
arrays and small objects and returns histories. Parquet, Rerun, figures and the
command line live at the edges (:mod:`flexilc.io`, :mod:`flexilc.cli`) and only
consume those histories.
"""

__version__ = "0.1.0"
