# flexilc's convergent first-order design (not from the paper): PD-type error and a
# zero-phase Q-filter, designed on the nominal closed loop (pd_link) linearised at seven
# poses along the reference, so that max over frequency and pose of
# ||Q (I - B (1 + 0.2 j w) G_q(j w))||_2 = 0.76 < 1 (`flexilc analyze` recomputes the map).
# The filter stops learning above about 0.4 Hz: error content there stays (see README).
name: pd_q_first
order: 1
A: [1.0]
B: [40.0]                      # N·m per rad of ε
error: {q: 1.0, dq: 0.2, ddq: 0.0}   # ε = e_q + 0.2 s · e_dq  (rad)
q_filter: {cutoff_hz: 0.4, order: 2}  # Butterworth, applied forward and backward
lead: 0                        # samples
