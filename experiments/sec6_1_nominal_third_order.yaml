# @package _global_
# Paper section 6.1, the plant is known: third_order, the paper's law as printed (acceleration error).
defaults:
  - override /scenario: nominal
  - override /learner: third_order
