# @package _global_
# Paper section 6.1, nominal plant: gradient, flexilc's model-based learner on the nominal model (not from the paper).
defaults:
  - override /scenario: nominal
  - override /learner: gradient
