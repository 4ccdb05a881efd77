# flexilc's convergent first-order design (not from the paper): PD-type error with a lead
# and a zero-phase Q-filter, designed on the linearised nominal closed loop (pd_link) so
# that max over frequency and over the start/middle/end configurations of
# ||Q (I - B e^{j w lead dt} (1 + 0.1 j w) G_q(j w))||_2 is 0.78 < 1 (`flexilc analyze`
# recomputes it). The filter stops learning above 0.5 Hz: error content there stays.
name: pd_q_first
order: 1
A: [1.0]
B: [40.0]                      # N·m per rad of ε
error: {q: 1.0, dq: 0.1, ddq: 0.0}   # ε = e_q + 0.1 s · e_dq  (rad)
q_filter: {cutoff_hz: 0.5, order: 2}  # Butterworth, applied forward and backward
lead: 200                      # samples (0.2 s at dt = 1 ms)
