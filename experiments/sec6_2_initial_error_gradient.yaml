# @package _global_
# Paper section 6.2, initial-state error δ = (0.002, 0.002) rad: gradient, flexilc's model-based learner on the nominal model (not from the paper).
defaults:
  - override /scenario: initial_error
  - override /learner: gradient
