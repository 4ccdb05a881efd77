# Rest-to-rest septic legs through joint waypoints, each leg as short as the per-joint limits allow
# (C³: at rest with zero acceleration and jerk at every waypoint). This example is the paper's arm:
# start, an intermediate pose, the paper's goal; the motion takes 2.75 s.
defaults:
  - /schema/reference@_here_   # the reference group's keys and types (flexilc/config/options.py)
  - _self_
kind: waypoints
waypoints:                 # rad, one pose per row (≥ 2), the first is q_d(0)
  - [-1.57, 2.967]
  - [-0.6, 1.5]
  - [0.261, 0.8726]
v_max: [2.0]               # rad/s, one number for every joint or one per joint
a_max: [6.0]               # rad/s²
j_max: [40.0]              # rad/s³
dwell: 0.1                 # s, hold at each intermediate waypoint
