# The UR5 of example-robot-data (pip install -e ".[urdf]"), read with Pinocchio, with every joint made
# elastic. Kinematics, masses, inertias and gravity (-z, 9.81 m/s²) come from the URDF; the stiffness
# and rotor inertia below are assumed values of harmonic-drive size, not the real UR5's.
defaults:
  - /schema/plant@_here_   # the plant group's keys and types (flexilc/config/options.py)
  - _self_
model: urdf
robot: ur5          # an example-robot-data name; or path: my_arm.urdf
joints: null        # joint names to keep, null = all six; others are locked at q_locked
q_locked: null      # rad, one per joint of the URDF; null = 0
J: [0.5, 0.5, 0.3, 0.05, 0.05, 0.05]           # kg·m², rotor inertias (reflected through the gear)
K: [20000.0, 20000.0, 10000.0, 3000.0, 3000.0, 3000.0]  # N·m/rad, joint stiffness
F1: [0.0]           # N·m·s/rad
Fm: [0.0]           # N·m·s/rad
u_max: null         # N·m, drive torque limits per kept joint; null = the URDF's effort limits (UR5: 150, 150, 150, 28, 28, 28); [.inf] = none (inf on the command line)
