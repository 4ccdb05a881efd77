# hydra/launcher=flexilc: a sweep's jobs on warm worker processes of this machine, each composing a config
# once per set of group choices (hydra_plugins/flexilc_launcher/flexilc_launcher.py); job folders as
# the basic launcher writes them.
_target_: hydra_plugins.flexilc_launcher.flexilc_launcher.FlexilcLauncher
n_jobs: -1   # worker processes; -1: one per core
