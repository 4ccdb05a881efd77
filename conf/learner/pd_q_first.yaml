# flexilc's convergent first-order design (not from the paper): eq. 7 with a PD-type error,
# a lead and a zero-phase Q-filter. Design rule: the widest Q band and the lead that give the
# lowest max|e_q| by trial 10 on the nominal arm, among designs that `flexilc analyze` still
# calls convergent (grid: Q 1-8 Hz, lead 0-400 samples, B 20-250, dq weight 0.05-1; README).
# The lead (0.15 s) compensates the phase lag of the elastic closed loop, so a 4 Hz Q band
# (was 0.4 Hz) still converges.
defaults:
  - /schema/learner@_here_   # the learner group's keys and types (flexilc/config/options.py)
  - _self_
name: pd_q_first
order: 1
A: [1.0]
B: [40.0]                      # N·m per rad of ε
error: {q: 1.0, dq: 0.5, ddq: 0.0}   # ε = e_q + 0.5 s · e_dq  (rad)
q_filter: {cutoff_hz: 4.0, order: 2}  # Butterworth, applied forward and backward
lead: 150                      # samples (0.15 s at dt = 1 ms)
