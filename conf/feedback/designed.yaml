# Motor-side PD of eq. 3 with gravity compensation, u = Kp (qd - th) + Kd (dqd - dth) + g(qd) + v, its
# gains designed on the nominal model (flexilc/analysis/feedback_design.py): at the start pose each joint's
# closed loop, the other joints held, gets a pole pair at bandwidth_hz with damping ratio `damping`.
# A feedback for an arm the paper's gains were not made for (README, "A feedback for your arm").
defaults:
  - /schema/feedback@_here_   # the feedback group's keys and types (flexilc/config/options.py)
  - _self_
law: designed
bandwidth_hz: 2.0   # Hz, natural frequency of each joint's placed pole pair (> 0)
damping: 0.7        # damping ratio of that pair (> 0; >= 1: two real poles)
gravity_compensation: true   # adds the nominal model's gravity g(q_d(t_j)) to u, held over each step
