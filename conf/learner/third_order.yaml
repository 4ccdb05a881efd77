# The paper's third-order law (eq. 7 with p = 3), gains of section 5; acceleration error.
defaults:
  - /schema/learner@_here_   # the learner group's keys and types (flexilc/config/options.py)
  - _self_
name: third_order
order: 3
A: [1.2, -0.15, -0.05]       # sum = 1 (eq. 9)
B: [0.5325, -0.05, 0.0175]   # = m1 * (1.065, -0.1, 0.035) with the nominal m1 = 0.5 kg
error: {q: 0.0, dq: 0.0, ddq: 1.0}
