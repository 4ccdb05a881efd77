# Two-link elastic-joint arm of the paper's example (eq. 25, MODEL.md).
defaults:
  - /schema/plant@_here_   # the plant group's keys and types (flexilc/config/options.py)
  - _self_
model: two_link
m1: 0.5            # kg, point mass at the tip of link 1
m2: 0.5            # kg, point mass at the tip of link 2
L1: 1.0            # m
L2: 0.8            # m
g: 9.8             # m/s², along -y; q1 from the horizontal
J: [5.0, 5.0]      # kg·m², rotor inertias (the paper's R)
K: [1000.0, 1000.0]  # N·m/rad, joint stiffness
F1: [0.0, 0.0]     # N·m·s/rad, link-side viscous friction
Fm: [0.0, 0.0]     # N·m·s/rad, motor-side viscous friction
u_max: null        # N·m, drive torque limits, clip(u, -u_max, u_max) (one for all joints, or one per joint); null = none
