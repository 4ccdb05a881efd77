# q_d(t) = q0 + (q_final - q0) s(t / t_end), s = 35τ⁴ - 84τ⁵ + 70τ⁶ - 20τ⁷, held after t_end:
# at rest with zero acceleration and jerk at both ends (C³), the paper's start, goal and duration.
defaults:
  - /schema/reference@_here_   # the reference group's keys and types (flexilc/config/options.py)
  - _self_
kind: septic
q0: [-1.57, 2.967]         # rad
q_final: [0.261, 0.8726]   # rad
t_end: 2.5                 # s
