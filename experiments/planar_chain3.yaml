# @package _global_
# A three-link planar elastic arm (not from the paper): links of 1.0, 0.8 and 0.5 m with tip masses
# 0.5, 0.5 and 0.3 kg, the paper's rotors and springs and link PD, a move that ends at rest at
# q_final. The learner is pd_q_first, unchanged: its gains, designed on the two-link arm, also
# converge here (checked with 30 trials; compare learner=norm_optimal).
defaults:
  - override /plant: planar_chain
  - override /learner: pd_q_first
  - override /scenario: nominal
plant:
  n: 3
  m: [0.5, 0.5, 0.3]       # kg
  L: [1.0, 0.8, 0.5]       # m
reference:
  q0: [-1.57, 2.2, -0.6]   # rad
  q_final: [0.26, 0.87, 0.5]
  amplitude: null          # the move ends exactly at q_final
  omega: 1.2566            # rad/s, = pi / t_end
  t_end: 2.5
