"""flexilc.io.reference_table: ``reference=table`` from a real file, through the config, into the kernel."""

import numpy as np
import pandas as pd
import pytest

from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from flexilc.io.reference_table import table
from tests.helpers.motion import septic_move, septic_table, write_table


@pytest.fixture(scope="module")
def septic_1ms(tmp_path_factory):
    """The septic move sampled at 1 ms over the default horizon, as Parquet (q only)."""
    return septic_table(tmp_path_factory.mktemp("table") / "septic_1ms.parquet", 1e-3)


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_the_kernels_reference_from_a_1ms_table_is_the_analytic_move(tmp_path, suffix):
    """Must-show 3: the loop's reference, sampled by its compiled evaluate at the grid's times, agrees with the
    septic move to 1e-9 rad, 1e-6 rad/s, 1e-4 rad/s² (Parquet and CSV alike)."""
    path = septic_table(tmp_path / f"septic{suffix}", 1e-3)
    loop = Experiment.from_overrides("reference=table", f"reference.path={path}").loop
    for got, want, bound in zip(loop.reference.sample(loop.grid.t), septic_move(loop.grid.t), (1e-9, 1e-6, 1e-4),
                                strict=False):
        assert np.max(np.abs(got - want)) < bound
    assert loop.reference.t_end == pytest.approx(3.0)


def test_ten_trials_on_the_table_are_the_ten_trials_on_the_analytic_move(septic_1ms):
    """The same run (pd_q_first, 10 trials) with reference=table and reference=septic: e_q within 1e-7 rad."""
    runs = [Experiment.from_overrides(*ref, "learner=pd_q_first", "trials=10").run()
            for ref in (["reference=table", f"reference.path={septic_1ms}"], ["reference=septic"])]
    assert runs[0].errors.shape == runs[1].errors.shape == (10, 3, 3001, 2)
    assert np.max(np.abs(runs[0].errors[:, 0] - runs[1].errors[:, 0])) < 1e-7
    assert np.max(np.abs(runs[1].errors[-1, 0])) < 0.5 * np.max(np.abs(runs[1].errors[0, 0]))  # it learns


def test_given_end_rates_are_the_splines_end_conditions(tmp_path):
    """dq, ddq columns: the first and last rows become the spline's end values (a move not at rest there)."""
    t = np.linspace(0.0, 3.0, 301)
    q = np.stack([0.1 * t**2, np.sin(t)], axis=1)
    dq, ddq = np.stack([0.2 * t, np.cos(t)], axis=1), np.stack([0.2 + 0 * t, -np.sin(t)], axis=1)
    ref = table(str(write_table(tmp_path / "m.csv", t, q, dq=dq, ddq=ddq)), 2, 3.0)
    _, dq_s, ddq_s = ref.sample(np.array([0.0]))
    np.testing.assert_allclose(dq_s[0], dq[0], atol=1e-9)
    np.testing.assert_allclose(ddq_s[0], ddq[0], atol=1e-7)


def bad_table(tmp_path, **change):
    """A 2-joint CSV table over [0, 3] s at 10 ms with changes to its columns: a function of the column, a
    new column, or None to drop it."""
    t = np.round(np.arange(0.0, 3.0 + 1e-9, 0.01), 10)
    frame = {"t": np.repeat(t, 2), "joint": np.tile([1, 2], t.size), "q": np.zeros(2 * t.size)}
    for key, edit in change.items():
        frame[key] = edit(frame[key].copy()) if callable(edit) else edit
        if edit is None:
            del frame[key]
    path = tmp_path / "bad.csv"
    pd.DataFrame(frame).to_csv(path, index=False)
    return path


def _set(i, value):
    def edit(a):
        a[i] = value
        return a
    return edit


BAD = {  # change to the table -> the one line's words
    "back_in_time": (dict(t=_set(4, 0.0)), r"column 't', row 4: time does not increase \(0.01 s then 0 s\)"),
    "repeated_t": (dict(t=_set(4, 0.01)), r"column 't', row 4: time does not increase \(0.01 s then 0.01 s\)"),
    "nan": (dict(q=_set(7, np.nan)), r"column 'q', row 7: NaN or empty, not a finite number"),
    "missing_joint": (dict(joint=lambda a: np.where(a == 2, 1, a)), r"column 'joint': joint 2 has no samples"),
    "numbered_from_0": (dict(joint=lambda a: a - 1), r"column 'joint', row 0: joint 0 does not exist on a 2-joint arm"),
    "short_horizon": (dict(t=lambda a: a * 0.5), r"column 't': the table ends at 1.5 s, before the horizon sim.T = 3 s"),
    "dq_alone": (dict(dq=np.zeros(602)), r"column 'dq' without column 'ddq'"),
    "no_q": (dict(q=None), r"column 'q' is missing"),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_table_is_one_error_naming_the_file_column_and_row(tmp_path, case):
    change, message = BAD[case]
    path = bad_table(tmp_path, **change)
    with pytest.raises(ConfigError, match=message) as err:
        table(str(path), 2, 3.0)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_no_path_is_one_error():
    with pytest.raises(ConfigError, match=r"reference.path is required by reference.kind=table"):
        table(None, 2, 3.0)
