"""The README's sweep queries, run as written on a real collected sweep: pandas and DuckDB agree."""

import re
from pathlib import Path

import numpy as np
import pytest

from tests.helpers.cli import cli_result

pytestmark = pytest.mark.e2e  # a real sweep and flexilc collect through their entry point

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_sweep_queries_agree(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    res = cli_result(capsys, "run", "-m", "learner=first_order,pd_q_first", "seed=0,1", "scenario=disturbance",
                     "trials=10", "output.rerun=false", "output.histories=summary", f"hydra.sweep.dir={sweep}")
    assert res.returncode == 0, res.stderr
    assert cli_result(capsys, "collect", sweep, "--no-figures").returncode == 0
    section = README.read_text().split("## Sweeps at scale", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert "outputs/multirun/<sweep>" in code
    namespace: dict = {}
    exec(compile(code.replace("outputs/multirun/<sweep>", str(sweep)), "README.md", "exec"), namespace)  # noqa: S102
    assert "complete" in capsys.readouterr().out  # the status counts were printed
    at10, sql = namespace["at10"], namespace["at10_sql"].set_index("learner").e
    assert list(at10.index) == list(sql.index) == ["first_order", "pd_q_first"]
    np.testing.assert_allclose(at10.to_numpy(), sql.to_numpy(), rtol=1e-12)
    assert at10["pd_q_first"] < at10["first_order"]  # the convergent design is lower at trial 10
