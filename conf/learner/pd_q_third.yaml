# Third-order twin of pd_q_first: the paper's A (sum = 1, eq. 9) and the paper's B
# shape (1.065, -0.1, 0.035), scaled to the same total gain sum(B) = 40 as pd_q_first,
# with the same error channel and Q-filter. A fair comparison of the two orders where
# learning works.
name: pd_q_third
order: 3
A: [1.2, -0.15, -0.05]
B: [42.6, -4.0, 1.4]           # = 40 * (1.065, -0.1, 0.035)
error: {q: 1.0, dq: 0.2, ddq: 0.0}
q_filter: {cutoff_hz: 0.4, order: 2}
lead: 0
