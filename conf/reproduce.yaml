# `flexilc reproduce`: the paper's section 6 as flexilc runs it.
# Learner families: each is compared first order against third order on the same axes.
families:
  paper: [first_order, third_order]      # the laws as printed (acceleration error)
  flexilc: [pd_q_first, pd_q_third]      # flexilc's convergent design, both orders
# Shown beside the families (figures, the all-learner convergence plot, the best-learner
# section of the report), but not judged against the paper's first-vs-third claims.
also_shown:
  model_based: [gradient, norm_optimal]  # flexilc's model-based learners (nominal model)
scenarios: [nominal, initial_error, disturbance]
shown_trials: [1, 2, 5, 10, 20, 30]      # trials drawn in the e_q(t) figures
threshold_rad: 0.08                      # "recovered": max over joints of max|e_q| <= this
tail_window_s: [2.5, 3.0]                # where the reference kink sits (for the time split)
