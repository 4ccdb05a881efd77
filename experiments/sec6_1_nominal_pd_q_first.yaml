# @package _global_
# Paper section 6.1, the plant is known: pd_q_first, flexilc's convergent design (PD-type error, lead, zero-phase Q-filter).
defaults:
  - override /scenario: nominal
  - override /learner: pd_q_first
