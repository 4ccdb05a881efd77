# Eq. 26 exactly as printed: u = k1'(q - qd) - k2' dq + k3'(dth - dq) + v.
# Its closed loop is unstable: linearised at the start pose its unstable poles are real +3.47 and
# +3.59 and complex +20.58 ± 40.67j and +20.91 ± 56.66j 1/s. Runs with it end as `diverged`.
defaults:
  - /schema/feedback@_here_   # the feedback group's keys and types (flexilc/config/options.py)
  - _self_
law: link_pd
k1: [100.0]
k2: [10.0]
k3: [200.0]
signs: printed
gravity_compensation: false   # true adds the nominal model's gravity g(q_d(t_j)) to u, held over each step
