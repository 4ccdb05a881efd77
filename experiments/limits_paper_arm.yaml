# @package _global_
# Issue 17: the paper's arm with drives limited to 30 N·m per joint, the constrained norm-optimal
# learner (a QP on the linearised model keeps the commanded torque within the limits at every
# sample), nominal plant, 10 trials. Compare learner.constraints=off (the drive alone saturates)
# and plant.u_max=null (no limit): README, "Learning within the limits".
defaults:
  - override /scenario: nominal
  - override /learner: norm_optimal
plant:
  u_max: [30.0, 30.0]      # N·m per joint
learner:
  constraints: auto        # on, since the plant has limits
trials: 10
