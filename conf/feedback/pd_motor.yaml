# Motor-side PD of section 2, eq. 3: u = Kp (qd - th) + Kd (dqd - dth) + v.
# The paper gives no gains. flexilc's choice: the motor loop J s^2 + Kd s + (Kp + K) has
# natural frequency sqrt((500 + 1000) / 5) = 17.3 rad/s and damping ratio 0.58; no gravity
# compensation, so the learner has to supply the gravity torque (see README).
defaults:
  - /schema/feedback@_here_   # the feedback group's keys and types (flexilc/config/options.py)
  - _self_
law: motor_pd
kp: [500.0]   # per joint (one number for all); N·m/rad
kd: [100.0]   # per joint (one number for all); N·m·s/rad
gravity_compensation: false   # true adds the nominal model's gravity g(q_d(t_j)) to u, held over each step
