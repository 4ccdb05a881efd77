# Link-side PD of eq. 26 with stabilising signs (MODEL.md):
#   u = k1'(qd - q) - k2' dq - k3'(dth - dq) + v
defaults:
  - /schema/feedback@_here_   # the feedback group's keys and types (flexilc/config/options.py)
  - _self_
law: link_pd
k1: [100.0]   # per joint (one number for all); N·m/rad
k2: [10.0]   # per joint (one number for all); N·m·s/rad
k3: [200.0]   # per joint (one number for all); N·m·s/rad
signs: stabilising
gravity_compensation: false   # true adds the nominal model's gravity g(q_d(t_j)) to u, held over each step
