# @package _global_
# Paper section 6.1, the plant is known: first_order, the paper's law as printed (acceleration error).
defaults:
  - override /scenario: nominal
  - override /learner: first_order
