"""`flexilc run` with a bad reference table or waypoint list: exit 2 and one line on stderr."""

import numpy as np
import pytest

from tests.helpers.cli import cli_result
from tests.helpers.motion import write_table

pytestmark = pytest.mark.e2e  # flexilc run through its entry point


def test_a_table_with_a_repeated_time_and_a_single_waypoint_exit_2_with_one_line(capsys, tmp_path):
    t = np.array([0.0, 0.5, 0.5, 1.0, 2.0, 3.0, 4.0])
    path = write_table(tmp_path / "move.csv", t, np.zeros((t.size, 2)))
    cases = [(["reference=table", f"reference.path={path}"],
              f"{path}: column 't', row 4: time does not increase (0.5 s then 0.5 s)"),
             (["reference=waypoints", "reference.waypoints=[[0.0,0.0]]"],
              "reference.waypoints needs at least 2 poses (start and goal), got 1")]
    for i, (overrides, message) in enumerate(cases):
        res = cli_result(capsys, "run", *overrides, "output.rerun=false", f"hydra.run.dir={tmp_path / str(i)}")
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and message in lines[0], res.stderr
        assert not (tmp_path / str(i) / "errors.parquet").exists()
