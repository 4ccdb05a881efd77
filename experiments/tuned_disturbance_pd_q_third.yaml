# @package _global_
# Written by `flexilc tune` (100 runs, Optuna TPE, sampler seed 0; study sqlite:///outputs/tune/pd_q_third_disturbance.db).
# Objective: worst-joint max|e_q| at trial 10, seeds [0]: 0.004087 rad tuned,
# 0.005291 rad with the shipped `learner=pd_q_third scenario=disturbance` of that time (lead 150);
# the shipped preset re-tuned since (lead 155) reaches 0.004011 rad.
defaults:
  - override /learner: pd_q_third
  - override /scenario: disturbance
learner:
  B:
  - 47.800926563394526
  - -7.997388062459266
  - -1.8823229796856777
  error:
    dq: 0.48514164844829544
  q_filter:
    cutoff_hz: 4.215832066050488
  lead: 150
  name: pd_q_third_tuned
