# Section 6.2: q(0) = qd(0) + delta in every trial (the paper's "q1(0) = q2(0) = 0.002").
name: initial_error
delta: [0.002]   # rad, every joint (or one entry per joint)
