# `flexilc tune pd_q_third_disturbance`: pd_q_third's three gains B_1..B_3 (A stays the paper's,
# sum 1, eq. 9), error weight, Q band and lead on the disturbance scenario, against max|e_q| at trial 10.
run: [learner=pd_q_third, scenario=disturbance]
params:
  learner.B.0: {low: 5.0, high: 300.0, log: true}        # N·m per rad of ε, on ε_k
  learner.B.1: {low: -60.0, high: 60.0}                  # on ε_{k-1}
  learner.B.2: {low: -60.0, high: 60.0}                  # on ε_{k-2}
  learner.error.dq: {low: 0.05, high: 2.0, log: true}
  learner.q_filter.cutoff_hz: {low: 1.0, high: 12.0}
  learner.lead: {low: 0, high: 400, integer: true, step: 10}
trial: 10
seeds: [0]
diverged: 10.0
budget: 100
preset: tuned_disturbance_pd_q_third
