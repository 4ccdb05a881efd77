"""A collected sweep's tables, made by hand: what ``flexilc collect`` writes, without running a sweep."""

import pandas as pd

#: The swept keys of :func:`sweep_tables`' jobs.
SWEPT = ["learner", "learner.B"]


def sweep_tables():
    """jobs.parquet and summary.parquet of a 3-job sweep whose last job never started."""
    jobs = pd.DataFrame({"job": [0, 1, 2], "status": ["complete", "diverged", "not started"],
                         "dir": ["0_a", "1_b", None], "trials_completed": [3, 2, None],
                         "final_max_abs_e_q": [0.004, 2.5, None], "learner": ["pd_q_first", "gradient", "gradient"],
                         "scenario": ["nominal"] * 3, "seed": [0] * 3, "learner.B": [40.0, 1.0, 2.0]})
    rows = [(0, k, j, 10.0 ** -k * j, 0.5 * 10.0 ** -k) for k in (1, 2, 3) for j in (1, 2)]
    rows += [(1, k, j, 0.5 * k + j, 0.1 * k) for k in (1, 2) for j in (1, 2)]
    summary = pd.DataFrame(rows, columns=["job", "trial", "joint", "max_abs_e_q", "rms_e_q"])
    return jobs, summary
