# @package _global_
# Paper section 6.3, m2 +20 %, measurement noise and initial error: pd_q_first, flexilc's convergent design (PD-type error, lead, zero-phase Q-filter).
defaults:
  - override /scenario: disturbance
  - override /learner: pd_q_first
