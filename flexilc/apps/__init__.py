"""Applications built on the core: reproduce's report, tune, learn-step, collect and the benchmarks.
Each consumes the core (:mod:`flexilc.run`) and the file formats (:mod:`flexilc.io`); the command
line (:mod:`flexilc.cli`) calls them."""
