# @package _global_
# Issue 17: the UR5 of example-robot-data (pip install -e ".[urdf]") with six elastic joints through four
# joint waypoints (from the upright pose out to a stretched arm, a quick 0.35 rad lift there, and back),
# each leg a rest-to-rest septic as short as the velocity, acceleration and jerk limits below allow
# (reference=waypoints, README "Your own motion"), with a 0.2 s hold at each intermediate waypoint: the
# motion takes 1.98 s of the 3 s trial. The drives keep the URDF's effort limits (plant.u_max null: 150,
# 150, 150, 28, 28, 28 N·m), and the quick lift of the stretched arm needs about 162 N·m at the shoulder
# (joint 2) on the nominal model: that limit binds. Motor-side PD with gravity compensation and the
# norm-optimal learner linearised once, as experiment=urdf_ur5.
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
  waypoints:                                    # rad, one pose per row
    - [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    - [0.6, -0.4, 0.2, -1.2, -1.57, 0.0]
    - [0.9, -0.05, 0.05, -1.0, -1.3, 0.4]
    - [0.6, -0.4, 0.2, -1.2, -1.57, 0.0]
  v_max: [3.15]                                 # rad/s, every joint (the URDF's velocity limit)
  a_max: [30.0]                                 # rad/s²
  j_max: [1500.0]                               # rad/s³
  dwell: 0.2                                    # s
trials: 10
