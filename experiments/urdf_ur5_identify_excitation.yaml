# @package _global_
# Issue 18: an excitation trial for `flexilc identify` on the UR5 of example-robot-data (pip install -e ".[urdf]"),
# the first trial a lab runs on its arm (README "Identify your arm"). Every joint zig-zags through six short
# rest-to-rest septic legs of 0.3-0.5 rad around the upright pose of experiment=urdf_ur5, the joints
# reversing at different waypoints so that no two move in proportion, each leg as quick as v_max, a_max and
# j_max allow, under the motor-side PD with gravity compensation of experiment=urdf_ur5 and no learning
# input (v = 0). What it excites, and why:
# - K: each joint's link lags its rotor by its torque over K (a few mrad at the shoulder for tens of N·m),
#   and the torque changes sign with every leg, at several poses, so each K is seen on its own;
# - J: the rotor inertia takes the motor PD's torque at every acceleration, 1-6 Hz here (the legs' content),
#   where the motor loop's response depends on J against kp and kd;
# - F1, Fm: link speeds up to 3 rad/s, but on this stiff arm (resonances 30-40 Hz) link and rotor turn
#   together (|dq - dth| < 0.05 rad/s), so friction is poorly identified (±2σ of 0.2-3.6 N·m·s/rad from two
#   trials, README): the preset asks for K and J (identify.params), as issue 18's must-show does.
# The six legs take 0.39-0.43 s, the motion 2.76 s of the 3 s trial; on the nominal model it peaks at 48, 97,
# 47, 13, 9 and 1.3 N·m, within the URDF's effort limits the drives keep (150, 150, 150, 28, 28, 28 N·m).
defaults:
  - override /plant: urdf_ur5
  - override /feedback: pd_motor
  - override /learner: norm_optimal
  - override /scenario: nominal
  - override /reference: waypoints
feedback:
  kp: [400.0, 400.0, 200.0, 60.0, 60.0, 60.0]   # N·m/rad
  kd: [40.0, 40.0, 20.0, 6.0, 6.0, 6.0]         # N·m·s/rad
  gravity_compensation: true
learner:
  linearize: once
reference:
  waypoints:                                    # rad, one pose per row; the first is experiment=urdf_ur5's start
    - [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    - [0.4, -1.27, 1.17, -1.27, -1.17, 0.4]
    - [0.0, -1.67, 1.37, -1.77, -1.47, -0.1]
    - [0.5, -1.37, 1.77, -1.37, -1.87, 0.3]
    - [0.1, -1.07, 1.47, -1.87, -1.37, -0.2]
    - [0.5, -1.47, 1.07, -1.47, -1.67, 0.3]
    - [0.2, -1.27, 1.37, -1.27, -1.27, 0.0]
  v_max: [3.0]                                  # rad/s, every joint
  a_max: [20.0]                                 # rad/s²
  j_max: [600.0]                                # rad/s³
  dwell: 0.05                                   # s
identify:
  params: [K, J]
trials: 1
