"""Running a set of trials: the scenario, the one driver loop, the histories it returns and the
memory budget checked before anything large is allocated."""
