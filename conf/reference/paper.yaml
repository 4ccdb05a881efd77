# q_d(t) = q0 + amplitude (1 - cos(omega t)) for t <= t_end, q_final after (paper, from its ref. [9]).
defaults:
  - /schema/reference@_here_   # the reference group's keys and types (flexilc/config/options.py)
  - _self_
q0: [-1.57, 2.967]         # rad
amplitude: [0.916, -1.047] # rad
omega: 1.26                # rad/s  (omega * t_end = 3.15, not pi: the reference has a kink at t_end)
t_end: 2.5                 # s
q_final: [0.261, 0.8726]   # rad
