# @package _global_
# Paper section 6.2, error in the initial setting: pd_q_third, flexilc's convergent design (PD-type error, lead, zero-phase Q-filter).
defaults:
  - override /scenario: initial_error
  - override /learner: pd_q_third
