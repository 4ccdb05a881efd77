# @package _global_
# Paper section 6.3, m2 +20 %, measurement noise and initial error: gradient, flexilc's model-based learner on the nominal model (not from the paper).
defaults:
  - override /scenario: disturbance
  - override /learner: gradient
