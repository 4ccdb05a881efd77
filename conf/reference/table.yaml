# q_d(t) from a file: reference=table reference.path=my_move.parquet (or .csv), long layout
# t (s, from 0, reaching sim.T), joint (1 … n), q (rad), optional dq, ddq (their first and last rows are
# the end conditions); a quintic spline through the samples gives q_d, dq_d, ddq_d (C⁴).
defaults:
  - /schema/reference@_here_   # the reference group's keys and types (flexilc/config/options.py)
  - _self_
kind: table
path: null                 # required: the file
