# Third-order twin of pd_q_first: the paper's A (sum = 1, eq. 9), the same error channel and
# Q-filter, and B_i = 40·A_i = (48, -6, -2), i.e. v_{k+1} = Q[sum_i A_i (v + 40 ε)_{k+1-i}]
# with the same total gain sum(B) = 40. Design rule as pd_q_first, with issue 7's bound
# (max|e_q| <= 5e-3 rad at trial 10, both joints, every scenario; tests/test_presets.py) as a
# constraint. The lead was re-tuned (150 -> 155 samples) for the second-order-sections Q-filter,
# whose edges left scenario=disturbance at 0.00529 rad with lead 150 (README). The paper's own B
# shape (1.065, -0.1, 0.035) scaled to sum 20-50 reached only 0.013-0.05 rad by trial 10 (README).
defaults:
  - /schema/learner@_here_   # the learner group's keys and types (flexilc/config/options.py)
  - _self_
name: pd_q_third
order: 3
A: [1.2, -0.15, -0.05]
B: [48.0, -6.0, -2.0]          # = 40 * A
error: {q: 1.0, dq: 0.5, ddq: 0.0}
q_filter: {cutoff_hz: 4.0, order: 2}
lead: 155                      # samples (0.155 s at dt = 1 ms); pd_q_first keeps 150
