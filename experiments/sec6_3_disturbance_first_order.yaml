# @package _global_
# Paper section 6.3, m2 +20 %, measurement noise and initial error: first_order, the paper's law as printed (acceleration error).
defaults:
  - override /scenario: disturbance
  - override /learner: first_order
