# @package _global_
# Paper section 6.2, error in the initial setting: first_order, the paper's law as printed (acceleration error).
defaults:
  - override /scenario: initial_error
  - override /learner: first_order
