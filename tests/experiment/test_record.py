"""run.json has one writer: `running` when the run starts, then the final status once, with
everything known (the wall time included); only a failure after that writes it once more."""

import json

import pytest

from tests.helpers.cli import cli
from tests.helpers.records import run_json_writes

pytestmark = pytest.mark.e2e  # flexilc run through its entry point

QUIET = ("output.rerun=false", "output.progress=never")


def on_disk(run_dir) -> dict:
    """run.json as written, without the versions and commit the writer adds."""
    info = json.loads((run_dir / "run.json").read_text())
    assert info.pop("versions")["numpy"]
    info.pop("git_commit")
    return info


def test_a_complete_run_writes_run_json_twice(tmp_path, capsys, monkeypatch):
    writes = run_json_writes(monkeypatch)
    code, err = cli(capsys, "run", "trials=2", *QUIET, f"hydra.run.dir={tmp_path}")
    assert code == 0, err
    assert [w["status"] for w in writes] == ["running", "complete"]
    running, final = writes
    assert running["pid"] > 0 and "wall_time_s" not in running and running["learner"] == "third_order"
    assert final["wall_time_s"] > 0 and final["signal"] is None and "pid" not in final
    assert final["trials_completed"] == 2 and final["files"] == ["errors.parquet", "summary.parquet"]
    assert final["job"] == running["job"] == {"num": None, "overrides": ["trials=2", *QUIET]}
    assert on_disk(tmp_path) == final


def test_a_diverged_run_writes_run_json_twice(tmp_path, capsys, monkeypatch):
    writes = run_json_writes(monkeypatch)
    code, err = cli(capsys, "run", "feedback=paper_literal", "trials=2", *QUIET, f"hydra.run.dir={tmp_path}")
    assert code == 3, err
    assert [w["status"] for w in writes] == ["running", "diverged"]
    final = writes[-1]
    assert final["diverged_trial"] == 1 and 0 < final["diverged_t"] < 3 and final["trials_completed"] == 0
    assert final["wall_time_s"] > 0 and on_disk(tmp_path) == final
    assert f"trial 1 diverged at t = {final['diverged_t']:.4f} s: {final['diverged_reason']}" in err


def test_a_failed_final_write_writes_run_json_once_more_as_failed(tmp_path, capsys, monkeypatch):
    writes = run_json_writes(monkeypatch, fail_at=2)
    code, err = cli(capsys, "run", "trials=2", *QUIET, f"hydra.run.dir={tmp_path}")
    line = f"flexilc: error: cannot write {tmp_path / 'run.json'}: No space left on device"
    assert code == 2 and err.strip().splitlines() == [line]
    assert [w["status"] for w in writes] == ["running", "complete", "failed"]
    final = on_disk(tmp_path)
    assert final == writes[-1] and final["error"] == f"OutputError: {line.removeprefix('flexilc: error: ')}"
