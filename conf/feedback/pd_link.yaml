# Link-side PD of eq. 26 with stabilising signs (MODEL.md):
#   u = k1'(qd - q) - k2' dq - k3'(dth - dq) + v
law: link_pd
k1: [100.0, 100.0]   # N·m/rad
k2: [10.0, 10.0]     # N·m·s/rad
k3: [200.0, 200.0]   # N·m·s/rad
signs: stabilising
