# Primary config of `flexilc analyze`: the run config, with its own output directory.
defaults:
  - config
  - _self_

hydra:
  run:
    dir: outputs/analysis/${now:%Y-%m-%d_%H-%M-%S-%f}_${learner.name}
  sweep:
    dir: outputs/analysis/multirun/${now:%Y-%m-%d_%H-%M-%S-%f}

analyze:
  robustness:          # the robustness map (README, "Robustness map"): the learner, nominal model kept, on mismatched plants
    enabled: false     # off: each point costs one linearisation plus `trials` predicted trials (≈ 5 s for norm_optimal)
    params: [K, J, m]  # scenario.plant_factors keys, each scaled alone (m: every link mass; m2, J1, ... one of them)
    factors: [0.5, 0.7, 1.4, 2.0]  # × the nominal value, > 0; × 1 (the nominal plant) is always a point
    pair: []           # two params, e.g. [K, J]: also every pair of factors (a 2-D grid, factors² more points)
    trials: 10         # predicted trials per point (the verdict's K)
