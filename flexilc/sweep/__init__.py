"""Sweeps: ``flexilc collect`` (:mod:`flexilc.sweep.collect`). The sweeper that runs them is Hydra's
basic sweeper with a cheaper check, in ``hydra_plugins/flexilc_sweeper`` (Hydra's plugin namespace)."""
