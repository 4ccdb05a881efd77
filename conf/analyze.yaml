# Primary config of `flexilc analyze`: the run config, with its own output directory.
defaults:
  - config
  - _self_

hydra:
  run:
    dir: outputs/analysis/${now:%Y-%m-%d_%H-%M-%S-%f}_${learner.name}
  sweep:
    dir: outputs/analysis/multirun/${now:%Y-%m-%d_%H-%M-%S-%f}
