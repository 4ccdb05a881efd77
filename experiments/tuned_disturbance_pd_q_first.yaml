# @package _global_
# Written by `flexilc tune` (100 runs, Optuna TPE, sampler seed 0; study sqlite:///outputs/tune/pd_q_first_disturbance.db).
# Objective: worst-joint max|e_q| at trial 10, seeds [0]: 0.003951 rad tuned,
# 0.004052 rad with the shipped `learner=pd_q_first scenario=disturbance`.
defaults:
  - override /learner: pd_q_first
  - override /scenario: disturbance
learner:
  B:
  - 64.26368751755626
  error:
    dq: 0.37884109208203115
  q_filter:
    cutoff_hz: 3.983465609736907
  lead: 140
  name: pd_q_first_tuned
