"""A write that fails (here: a file-size limit, RLIMIT_FSIZE, which fails a write with EFBIG as a
full disk does with ENOSPC) is one line naming the file and the OS's reason, exit 2, no traceback
and no Rerun log lines; a run's run.json says `failed` and no partial file is left behind."""

import json
import re
import resource
import signal
import subprocess
import sys

import pytest

from flexilc.errors import OutputError
from flexilc.io.atomic import PARTIAL_SUFFIX, os_reason, writing

REASON = "File too large"  # os.strerror(EFBIG)


def limited(limit_bytes: int):
    """preexec_fn: no file of the child may grow beyond ``limit_bytes``; SIGXFSZ ignored, so the
    write fails with EFBIG (Python ignores it too, but only once it runs)."""
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    return preexec


def flexilc(*args, limit: int | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(["flexilc", *map(str, args)], capture_output=True, text=True, timeout=120,
                          preexec_fn=limited(limit) if limit else None)


def assert_one_line(res: subprocess.CompletedProcess, pattern: str) -> str:
    """Exit 2 and stderr exactly one line matching ``pattern``; returns the line."""
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1, res.stderr
    assert re.fullmatch(pattern, lines[0]), lines[0]
    return lines[0]


def partials(folder) -> list:
    return sorted(p.name for p in folder.rglob(f"*{PARTIAL_SUFFIX}"))


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A complete one-job sweep, written without a limit (it also brings the kernel cache up to date,
    so the limited runs below only read it)."""
    out = tmp_path_factory.mktemp("sweep")
    res = flexilc("run", "-m", "trials=2", "output.rerun=false", f"hydra.sweep.dir={out}")
    assert res.returncode == 0, res.stderr
    return out


@pytest.mark.parametrize(("overrides", "file", "limit"), [
    (["trials=5"], "run.rrd", 2_000_000),  # about 1 MB of recording per trial: trial 2 crosses the limit
    (["trials=20", "output.rerun=false"], "errors.parquet", 1_000_000),  # 16 trials (3.5 MB) in the first row group
])
@pytest.mark.e2e  # flexilc run in a child process under a file-size limit
def test_a_run_whose_file_hits_the_limit_is_one_line_and_failed(tmp_path, sweep, overrides, file, limit):
    out = tmp_path / "run"
    res = flexilc("run", *overrides, f"hydra.run.dir={out}", limit=limit)
    line = assert_one_line(res, f"flexilc: error: cannot write {re.escape(str(out / file))}: {REASON}")
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed"
    assert info["error"] == f"OutputError: {line.removeprefix('flexilc: error: ')}"
    assert not (out / file).exists() and partials(out) == []


@pytest.mark.e2e  # the commands in child processes under a file-size limit
@pytest.mark.parametrize(("case", "limit", "file"), [
    ("figures", 1000, r"[^/ ]+\.png"),
    ("collect", 1000, r"[^/ ]+\.parquet"),
    ("recording", 20_000, r"sweep\.rrd"),  # the tables fit; Rerun's file sink would hang here (Rerun 0.41)
    ("learn-step", 1000, r"v1\.parquet"),
])
def test_figures_collect_and_learn_step_name_the_file_they_could_not_write(tmp_path, sweep, case, limit, file):
    out = tmp_path / "out"
    args = {"figures": ["figures", next(sweep.glob("0_*")), "--out", out],
            "collect": ["collect", sweep, "--out", out],
            "recording": ["collect", sweep, "--out", out, "--no-figures"],
            "learn-step": ["learn-step", "--state", tmp_path / "state", "--out", out / "v1.parquet"]}[case]
    res = flexilc(*args, limit=limit)
    assert_one_line(res, f"flexilc: error: cannot write {re.escape(str(out))}/{file}: {REASON}")
    assert partials(out) == []


def test_run_json_names_itself(tmp_path):
    code = ("import sys; from flexilc.errors import OutputError; from flexilc.experiment.record import write_run_info\n"
            "try: write_run_info(sys.argv[1], {'status': 'running', 'note': 'x' * 5000})\n"
            "except OutputError as exc: print(exc)")
    res = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, timeout=120,
                         preexec_fn=limited(1000))
    assert res.stdout.strip() == f"cannot write {tmp_path / 'run.json'}: {REASON}", res.stderr
    assert partials(tmp_path) == [] and not (tmp_path / "run.json").exists()


def test_a_library_error_is_named_by_the_os_words():
    """pyarrow wraps the OS's reason; the line gives the OS's words for the errno."""
    with pytest.raises(OutputError) as caught, writing("/x/errors.parquet"):
        raise OSError(27, "Error writing bytes to file. Detail: [errno 27] File too large")
    assert str(caught.value) == f"cannot write /x/errors.parquet: {REASON}"
    assert os_reason(OSError(28, "No space left on device")) == "No space left on device"
