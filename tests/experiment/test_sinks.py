"""Output sinks are peers built from `output.sinks`: a format written outside flexilc (the classes
below) is added by one config entry, with no edit to flexilc, and fails or aborts like the shipped ones."""

import errno
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from flexilc.errors import OutputError
from tests.helpers.cli import cli
from tests.helpers.records import run_json_writes

QUIET = ("output.rerun=false", "output.progress=never")
HERE = "tests.experiment.test_sinks"


class CsvSummary:
    """An output sink from outside flexilc: summary.csv, one row per trial and joint with max|e_q| (rad)."""

    def __init__(self, out_dir, keys):
        self.path = Path(out_dir) / "summary.csv"
        self.rows = [f"# {keys['learner']}/{keys['scenario']}", "trial,joint,max_abs_e_q"]

    def add(self, trial):
        self.rows += [f"{trial.first_trial},{j},{float(m)!r}" for j, m in enumerate(trial.max_abs("e_q")[0], 1)]

    def close(self):
        self.path.write_text("\n".join(self.rows) + "\n")
        return [self.path.name], {"csv_rows": len(self.rows) - 2}

    def abort(self):
        self.path.unlink(missing_ok=True)


class FullDisk:
    """A sink whose second trial meets a full disk."""

    def __init__(self, out_dir):
        self.path = Path(out_dir) / "full.bin"

    def add(self, trial):
        if trial.first_trial == 2:
            raise OutputError(self.path, os.strerror(errno.ENOSPC))

    def close(self):
        return [self.path.name], {}

    def abort(self):
        pass


class SizedCsv(CsvSummary):
    """CsvSummary with two parameters of its own and a size estimate that names only one of them."""

    def __init__(self, out_dir, keys, columns=3, note=""):
        super().__init__(out_dir, keys)

    @staticmethod
    def disk_bytes(trials, samples, joints, columns=3):
        return {"summary.csv": 10.0 * trials * joints * columns}


def test_the_outputs_sizes_come_from_the_configs_sinks_before_any_is_built():
    """disk_need: each enabled sink's static estimate, given the parameters of its entry it names; errors.parquet
    64 B and run.rrd 200 B a sample, joint and trial (the trials output.histories keeps); output.rerun=false
    drops run.rrd."""
    from flexilc.config.compose import compose_config
    from flexilc.experiment.sinks import check_sinks, disk_need

    extra = [f"+output.sinks.csv._target_={HERE}.SizedCsv", "+output.sinks.csv.columns=5", "+output.sinks.csv.note=hi"]
    rows = 30 * 3001 * 2
    assert disk_need(check_sinks(compose_config(extra).output), 30, 3001, 2) == {
        "errors.parquet": 64.0 * rows, "run.rrd": 200.0 * rows, "summary.csv": 10.0 * 30 * 2 * 5}
    assert disk_need(check_sinks(compose_config(["output.rerun=false", "output.histories=last"]).output), 30, 3001, 2) == {
        "errors.parquet": 64.0 * 3001 * 2}
    assert disk_need(check_sinks(compose_config(["output.histories=summary"]).output), 30, 3001, 2) == {
        "errors.parquet": 0.0, "run.rrd": 200.0 * rows}


@pytest.mark.e2e  # flexilc run through its entry point
def test_a_sink_from_outside_writes_its_csv_beside_the_parquet_files(tmp_path, capsys):
    code, err = cli(capsys, "run", "trials=3", *QUIET, f"+output.sinks.csv._target_={HERE}.CsvSummary",
                    f"hydra.run.dir={tmp_path}")
    assert code == 0, err
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["files"] == ["errors.parquet", "summary.parquet", "summary.csv"] and info["csv_rows"] == 6
    csv = pd.read_csv(tmp_path / "summary.csv", comment="#")
    summary = pd.read_parquet(tmp_path / "summary.parquet")[["trial", "joint", "max_abs_e_q"]]
    pd.testing.assert_frame_equal(csv, summary, check_dtype=False, check_exact=True)
    assert (tmp_path / "summary.csv").read_text().startswith("# third_order/nominal\n")


@pytest.mark.e2e  # flexilc run through its entry point
def test_a_sink_that_fails_mid_run_drops_every_partial_file_and_run_json_says_failed(tmp_path, capsys, monkeypatch):
    writes = run_json_writes(monkeypatch)
    code, err = cli(capsys, "run", "trials=3", *QUIET, f"+output.sinks.full._target_={HERE}.FullDisk",
                    f"+output.sinks.csv._target_={HERE}.CsvSummary", f"hydra.run.dir={tmp_path}")
    line = f"cannot write {tmp_path / 'full.bin'}: No space left on device"
    assert code == 2 and err.strip().splitlines() == [f"flexilc: error: {line}"]
    assert [w["status"] for w in writes] == ["running", "failed"] and writes[-1]["error"] == f"OutputError: {line}"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hydra", "run.json"]  # no Parquet file, no partial one


@pytest.mark.parametrize("override,named", [
    (f"+output.sinks.csv._target_={HERE}.Nowhere", f"output.sinks.csv._target_: cannot import '{HERE}.Nowhere'"),
    ("+output.sinks.csv._target_=pathlib.Path", "output.sinks.csv._target_ pathlib.Path has no add, close, abort "
                                                "(flexilc.experiment.sinks.Sink)"),
    ("+output.sinks.parquet.gzip=9", "output.sinks.parquet (flexilc.io.parquet.ParquetWriter): got an unexpected keyword "
                                     "argument 'gzip'"),
    ("output.sinks.parquet=3", "output.sinks.parquet must name a class with _target_, got 3"),
])
@pytest.mark.e2e  # flexilc run through its entry point
def test_a_sink_that_cannot_be_built_is_one_line_naming_it(tmp_path, capsys, override, named):
    code, err = cli(capsys, "run", "trials=2", *QUIET, override, f"hydra.run.dir={tmp_path}")
    assert code == 2 and err.strip().splitlines() == [f"flexilc: error: {named}"]
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["status"] == "failed" and info["error"] == named and not (tmp_path / "summary.parquet").exists()


def test_the_python_api_keeps_the_default_sinks(tmp_path, default_setup):
    """An Experiment built from Python objects has no config: save() uses conf/config.yaml's sinks,
    with its own ``rerun`` and ``histories``."""
    from flexilc import Experiment
    exp = Experiment(nominal=default_setup.nominal, loop=default_setup.loop, learner=default_setup.learner, trials=2,
                     keys=dict(default_setup.keys))
    history = exp.run()
    assert exp.save(history, tmp_path / "a", rerun=False, histories="last") == ["errors.parquet", "summary.parquet",
                                                                               "run.json"]
    assert set(pd.read_parquet(tmp_path / "a" / "errors.parquet").trial) == {2}
    assert exp.save(history, tmp_path / "b") == ["errors.parquet", "summary.parquet", "run.rrd", "run.json"]
    info = json.loads((tmp_path / "b" / "run.json").read_text())
    assert info["rrd_footer"] is True and info["trials_completed"] == 2 and info["status"] == "complete"
    np.testing.assert_array_equal(info["max_abs_e_q_last"], history.max_abs("e_q")[-1])


@pytest.mark.e2e  # flexilc run through its entry point
def test_a_run_whose_outputs_would_not_fit_the_disk_is_refused_before_its_first_trial(tmp_path, capsys, monkeypatch):
    """The default run's files, written for real, lie within the sinks' estimates (at most 1.6× above them);
    with 20 MB free its 33 MB run.rrd does not fit: one line naming both files and what to change, exit 2,
    run.json failed, no trial simulated and no file left; without run.rrd (9 MB of Parquet) the run fits."""
    from flexilc.experiment import sinks
    from flexilc.io.parquet import ERRORS_BYTES_PER_ROW
    from flexilc.io.rerun_log import RRD_BYTES_PER_SAMPLE
    from flexilc.run import driver

    code, err = cli(capsys, "run", "output.progress=never", f"hydra.run.dir={tmp_path / 'real'}")
    assert code == 0, err
    rows = 30 * 3001 * 2  # trials × samples × joints
    for name, estimate in (("errors.parquet", ERRORS_BYTES_PER_ROW * rows), ("run.rrd", RRD_BYTES_PER_SAMPLE * rows)):
        size = (tmp_path / "real" / name).stat().st_size
        assert size <= estimate <= 1.6 * size, (name, size, estimate)

    real_usage = sinks.shutil.disk_usage
    monkeypatch.setattr(sinks.shutil, "disk_usage", lambda path: real_usage(path)._replace(free=20_000_000))
    simulated = []
    real_iterate = driver.iterate_trials
    monkeypatch.setattr("flexilc.experiment.experiment.iterate_trials",
                        lambda *a, **k: (simulated.append(trial) or trial for trial in real_iterate(*a, **k)))
    out = tmp_path / "full"
    code, err = cli(capsys, "run", "output.progress=never", f"hydra.run.dir={out}")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert (f"the outputs of 30 trials would need about 0.0443 GiB in {out} (errors.parquet 0.0107 GiB, "
            "run.rrd 0.0335 GiB), 0.0186 GiB free; leave run.rrd out (output.rerun=false)") in lines[0]
    assert simulated == [] and sorted(p.name for p in out.iterdir()) == [".hydra", "run.json"]
    assert json.loads((out / "run.json").read_text())["status"] == "failed"
    code, err = cli(capsys, "run", *QUIET, f"hydra.run.dir={tmp_path / 'no_rrd'}")
    assert code == 0 and len(simulated) == 30, err
