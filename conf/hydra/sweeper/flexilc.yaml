# hydra/sweeper=flexilc (the default of `flexilc run -m`): Hydra's basic sweeper and its keys, with a
# check of the jobs sized for big sweeps (hydra_plugins/flexilc_sweeper/flexilc_sweeper.py).
_target_: hydra_plugins.flexilc_sweeper.flexilc_sweeper.FlexilcSweeper
max_batch_size: null   # jobs per batch handed to the launcher; null: all at once
params: null
