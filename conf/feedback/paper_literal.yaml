# Eq. 26 exactly as printed: u = k1'(q - qd) - k2' dq + k3'(dth - dq) + v.
# Its closed loop is unstable (a real pole near +20 1/s): runs with it end as `diverged`.
law: link_pd
k1: [100.0, 100.0]
k2: [10.0, 10.0]
k3: [200.0, 200.0]
signs: printed
