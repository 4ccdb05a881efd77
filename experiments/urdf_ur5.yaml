# @package _global_
# The UR5 of example-robot-data with six elastic joints (pip install -e ".[urdf]"): motor-side PD
# with gravity compensation from the nominal model, a 0.5-0.8 rad move of every joint in 2.5 s,
# and the norm-optimal learner on the model linearised once along trial 1. The link PD gains of
# the paper's arm and pd_q_first's gains do not carry over: pd_q_first diverges on the wrists.
defaults:
  - override /plant: urdf_ur5
  - override /feedback: pd_motor
  - override /learner: norm_optimal
  - override /scenario: nominal
feedback:
  kp: [400.0, 400.0, 200.0, 60.0, 60.0, 60.0]   # N·m/rad
  kd: [40.0, 40.0, 20.0, 6.0, 6.0, 6.0]         # N·m·s/rad
  gravity_compensation: true
learner:
  linearize: once
reference:
  q0: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]     # rad
  q_final: [0.8, -1.07, 0.97, -1.07, -1.07, 0.8]
  amplitude: null
  omega: 1.2566
  t_end: 2.5
trials: 10
