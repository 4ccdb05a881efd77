# First-order comparator (the paper's ref. [9]); MODEL.md's fair reading: the same total
# learning gain sum(B) as the third-order law. Acceleration error, no filter, no lead.
defaults:
  - /schema/learner@_here_   # the learner group's keys and types (flexilc/config/options.py)
  - _self_
name: first_order
order: 1
A: [1.0]
B: [0.5]             # = m1 * 1.0 with the nominal m1 = 0.5 kg
error: {q: 0.0, dq: 0.0, ddq: 1.0}
