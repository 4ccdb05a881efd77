# Steepest-descent ILC (Owens 2016): Δv = β·Gᵀ W_e e_q, Gᵀ by the adjoint (backward) pass of the
# nominal model linearised along its own run of the last input.
defaults:
  - /schema/learner@_here_   # the learner group's keys and types (flexilc/config/options.py)
  - _self_
name: gradient
kind: gradient
w_e: [1.0]             # 1/rad², one for every joint or one per joint
beta: null             # step; null = exact line search on the model
linearize: every_trial # or: once
gain: 1.0
constraints: auto      # under plant.u_max: auto/on = v clipped to the predicted torque room, off = the drive alone saturates
q_filter: {cutoff_hz: null, order: 2}
