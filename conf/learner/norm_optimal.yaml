# Norm-optimal ILC (Amann, Owens and Rogers 1996) on the nominal model, linearised along the
# model's own run of the last input: each trial's change minimises
#   sum_t w_e·e_q(t)² + w_dv·Δv(t)²   (the predicted next error and the input change).
defaults:
  - /schema/learner@_here_   # the learner group's keys and types (flexilc/config/options.py)
  - _self_
name: norm_optimal
kind: norm_optimal
w_e: [1.0]             # 1/rad², one for every joint or one per joint
w_dv: [1.0e-8]         # 1/(N·m)², every joint or per joint; smaller learns faster and trusts the model more
linearize: every_trial # or: once (along the trial with v = 0, reused)
gain: 1.0              # relaxation of the update, (0, 1]
constraints: auto      # under plant.u_max: auto/on = the constrained update (a QP on the model), off = the drive alone saturates
q_filter: {cutoff_hz: null, order: 2}  # optional zero-phase low-pass on Δv (noise, see README)
