# @package _global_
# Issue 18: an excitation trial for `flexilc identify` on the paper's arm, the first trial a lab runs (README
# "Identify your arm"). The links zig-zag through nine short rest-to-rest septic legs of 0.3-0.6 rad, both
# joints reversing at each waypoint, each leg as quick as v_max, a_max and j_max allow (0.27-0.44 s), with
# the arm's own feedback (pd_link) and no learning input (v = 0: the first trial of a learn-step session).
# What it excites, and why:
# - K and J: each leg is a torque pulse with content from about 1 to 6 Hz, around the elastic joints'
#   resonances (sqrt(K/J) = 14 rad/s, 2.3 Hz, motor side; higher with the links), so the link lags its
#   rotor by an amount that depends on K and J separately, in both directions and at several poses;
# - F1 and Fm: link and rotor turn at different speeds while the spring winds up and releases, which is
#   what tells link-side from motor-side friction apart (in a slow move dq = dth and only F1 + Fm shows);
# - the masses (identify.params=[m1,m2] on request): gravity changes with the pose, which moves by
#   1.2 rad on joint 1 and 1.8 rad on joint 2, and so do the inertia couplings.
# The motion takes 3.44 s of the 4.0 s trial (sim.T); on the nominal model it peaks at 0.44 and 0.45 rad of
# tracking error, 45 and 47 N·m, link speeds 1.1 and 1.8 rad/s.
# Identify from its logs with the same experiment: `flexilc identify --data trial_1.parquet
# experiment=identify_excitation --out my_conf/plant/my_arm.yaml`.
defaults:
  - override /reference: waypoints
  - override /scenario: nominal
reference:
  waypoints:                         # rad, one pose per row; the first is the paper's start
    - [-1.57, 2.967]
    - [-1.2, 2.6]
    - [-1.5, 2.3]
    - [-1.0, 2.5]
    - [-1.3, 2.0]
    - [-0.8, 2.3]
    - [-1.1, 1.7]
    - [-0.6, 2.0]
    - [-0.9, 1.4]
    - [-0.4, 1.2]
  v_max: [3.0]                       # rad/s
  a_max: [30.0]                      # rad/s²
  j_max: [1000.0]                    # rad/s³
  dwell: 0.02                        # s
sim:
  T: 4.0                             # s: the motion takes 3.4 s, then 0.6 s to settle
trials: 1                            # `flexilc run experiment=identify_excitation` simulates it once
