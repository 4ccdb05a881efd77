# Section 6.3: true m2 is 20 % larger (the learner keeps its nominal gains), plus the
# initial error and white measurement noise on the signals the learner uses.
# The paper gives no noise level; these are flexilc's choice (about 0.1 % of the
# reference's peak angle, rate and acceleration).
name: disturbance
delta: [0.002]   # rad, every joint (or one entry per joint)
plant_factors: {m2: 1.2}
noise:
  q: 1.0e-3     # rad
  dq: 1.3e-3    # rad/s
  ddq: 1.7e-3   # rad/s²
