# n-link planar arm with elastic joints (flexilc/plant/planar.py). With these values (the paper's,
# point masses at the link tips, n = 2) it is the model of two_link_paper; set n and per-link lists
# for a longer arm, e.g. plant.n=3 'plant.m=[0.5,0.5,0.3]' 'plant.L=[1.0,0.8,0.5]'.
defaults:
  - /schema/plant@_here_   # the plant group's keys and types (flexilc/config/options.py)
  - _self_
model: planar_chain
n: 2
m: [0.5, 0.5]      # kg, link masses (one number for all links, or one per link)
L: [1.0, 0.8]      # m, link lengths
lc: null           # m, centre of mass along each link; null = at the tip (L)
I: [0.0]           # kg·m², link inertia about its centre of mass
g: 9.8             # m/s², along -y; q1 from the horizontal
J: [5.0]           # kg·m², rotor inertias
K: [1000.0]        # N·m/rad, joint stiffness
F1: [0.0]          # N·m·s/rad, link-side viscous friction
Fm: [0.0]          # N·m·s/rad, motor-side viscous friction
u_max: null        # N·m, drive torque limits, clip(u, -u_max, u_max) (one for all joints, or one per joint); null = none
