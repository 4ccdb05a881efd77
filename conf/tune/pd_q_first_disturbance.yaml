# `flexilc tune pd_q_first_disturbance`: pd_q_first's gain, error weight, Q band and lead on the
# disturbance scenario (m2 +20 %, noise, initial error), against max|e_q| at trial 10.
run: [learner=pd_q_first, scenario=disturbance]
params:
  learner.B.0: {low: 5.0, high: 300.0, log: true}        # N·m per rad of ε
  learner.error.dq: {low: 0.05, high: 2.0, log: true}    # s, ε = e_q + dq · e_dq
  learner.q_filter.cutoff_hz: {low: 1.0, high: 12.0}     # Hz
  learner.lead: {low: 0, high: 400, integer: true, step: 10}  # samples
trial: 10
seeds: [0]
diverged: 10.0      # rad: a diverged run scores worse than any finished one
budget: 100         # runs
preset: tuned_disturbance_pd_q_first
