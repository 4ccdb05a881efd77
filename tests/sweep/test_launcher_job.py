"""hydra/launcher=flexilc's job runner (hydra_plugins/flexilc_launcher/_job.py) against Hydra's own ``run_job``:
the same ``.hydra/`` files byte for byte, the same configs handed to the task, the same JobReturn; and the
launcher's workers: a bad job stops the sweep before any starts, a signal ends every job as interrupted."""

import json
import os
import signal
import time

import pytest
from hydra._internal.callbacks import Callbacks
from hydra._internal.hydra import Hydra
from hydra._internal.utils import create_config_search_path
from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobStatus, run_job
from hydra.types import HydraContext, RunMode
from omegaconf import OmegaConf, open_dict

from flexilc.config.compose import CONFIG_DIR
from flexilc.config.schema import register
from hydra_plugins.flexilc_launcher._job import JobRunner, YamlSnapshot
from tests.helpers.cli import cli, start
from tests.helpers.runs import status, wait_for

#: Jobs of one sweep: repeated and new sets of choices, plain values at the top and nested, a list, a
#: string long enough to be folded, a hydra.* value, an addition, an environment variable for the job.
JOBS = [["learner=first_order", "seed=0"], ["learner=pd_q_third", "seed=1"], ["learner=first_order", "seed=2"],
        ["learner=pd_q_first", "learner.B=[[30]]", "seed=3"], ["learner=first_order", "learner.B=[0.4]", "seed=4"],
        ["learner=first_order", "trials=3", "sim.T=1.0", "output.histories=summary"],
        ["learner=first_order", "learner.name=" + "a name long enough to be folded by the emitter " * 3],
        ["learner=pd_q_first", "+hydra.job.env_set.FLEXILC_TEST_ENV=1", "seed=5"],
        ["learner=pd_q_third", "hydra.job.chdir=true", "seed=6"], ["learner=pd_q_third", "seed=7"]]
SNAPSHOT = (".hydra/config.yaml", ".hydra/hydra.yaml", ".hydra/overrides.yaml")


@pytest.fixture
def hydra_sweep(tmp_path):
    """A sweep's master config, Hydra context and config loader, as ``flexilc run -m`` has them; Hydra's
    process state as it was afterwards."""
    state = Singleton.get_state()
    register()
    hydra = Hydra.create_main_hydra2(task_name="flexilc", config_search_path=create_config_search_path(str(CONFIG_DIR)))
    overrides = [f"hydra.sweep.dir={tmp_path / 'sweep'}", "hydra.mode=MULTIRUN"]  # as `flexilc run -m` has them
    master = hydra.compose_config(config_name="config", overrides=overrides, run_mode=RunMode.MULTIRUN,
                                  with_log_configuration=False)
    HydraConfig.instance().set_config(master)
    yield master, HydraContext(config_loader=hydra.config_loader, callbacks=Callbacks(master)), hydra.config_loader
    Singleton.set_state(state)


def seen(cfg):
    """What a task reads: its config, the hydra node (as set for the job), the directory it runs in."""
    hydra = HydraConfig.get()
    if os.environ.get("FLEXILC_TEST_ENV") is not None:
        assert hydra.job.env_set.FLEXILC_TEST_ENV == "1"
    return OmegaConf.to_yaml(cfg), OmegaConf.to_yaml(hydra), hydra.runtime.output_dir, hydra.job.num, os.getcwd()


def test_each_job_is_what_hydras_run_job_makes_of_it(hydra_sweep, tmp_path):
    """The basic launcher's way (compose the job, Hydra's run_job) and the runner's, job after job in one
    sweep: the same files, task configs and returns; a task's exception is the job's, as in run_job."""
    master, context, loader = hydra_sweep
    runner = JobRunner(context, seen, master)
    for num, overrides in enumerate(JOBS):
        cfg = loader.load_sweep_config(master, overrides)
        with open_dict(cfg):
            cfg.hydra.job.id = cfg.hydra.job.num = num
        theirs = run_job(hydra_context=context, task_function=seen, config=cfg, job_dir_key="hydra.sweep.dir",
                         job_subdir_key="hydra.sweep.subdir")
        folder = next((tmp_path / "sweep").glob(f"{num}_*"))
        files = {name: (folder / name).read_bytes() for name in SNAPSHOT}
        for name in SNAPSHOT:
            (folder / name).unlink()
        mine = runner.run(num, overrides)
        assert {name: (folder / name).read_bytes() for name in SNAPSHOT} == files, overrides
        assert (mine.status, mine.return_value, mine.overrides, mine.task_name, mine.working_dir) == (
            theirs.status, theirs.return_value, theirs.overrides, theirs.task_name, theirs.working_dir)
        assert theirs.status == JobStatus.COMPLETED and "FLEXILC_TEST_ENV" not in os.environ
    assert os.getcwd() != str(folder)  # hydra.job.chdir=true went back

    def fails(cfg):
        raise ValueError("the task's own")
    failed = JobRunner(context, fails, master).run(len(JOBS), JOBS[0])
    assert failed.status == JobStatus.FAILED and str(failed._return_value) == "the task's own"


def test_a_snapshot_dumps_again_what_changed_and_is_the_whole_dump():
    """Changed leaves (nested, long, unicode, lists, a whole group) give OmegaConf's dump of the whole."""
    cfg = OmegaConf.create({"a": {"b": {"c": 1, "d": "x"}, "e": [1, 2]}, "f": "é" * 50, "g": {}, "h": None,
                            "i": "${a.b.c}"})
    snapshot = YamlSnapshot(cfg, split=("a.b.c", "a.e", "i"))
    for key, value in [("a.b.c", 2), ("a.e", [3, {"k": "v"}]), ("f", "long words " * 20), ("i", "${f}"),
                       ("a.b.c", "ü" * 100), ("a", {"b": {"c": 0}, "e": []}), ("g", {"new": 1})]:
        OmegaConf.update(cfg, key, value, merge=False)
        assert snapshot.text([key]) == OmegaConf.to_yaml(cfg), key
        snapshot = YamlSnapshot(cfg, split=("a.b.c", "a.e", "i"))


QUIET = ["output.rerun=false", "output.histories=summary", "output.progress=never"]


@pytest.mark.e2e  # a sweep through the launcher's worker processes
def test_a_job_only_the_build_refuses_stops_the_sweep_on_the_workers_before_any_starts(tmp_path):
    proc = start("-m", "hydra/launcher=flexilc", "hydra.launcher.n_jobs=2", "trials=1,2,0,3", *QUIET,
                 f"hydra.sweep.dir={tmp_path}")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2 and err.strip().splitlines() == [
        "flexilc: error: job 2 (trials=0 output.rerun=False output.histories=summary output.progress=never): "
        "trials must be ≥ 1, got 0"]
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]


@pytest.mark.e2e  # a sweep through the flexilc command, in this process
def test_the_check_builds_each_job_once_and_its_run_builds_nothing_again(tmp_path, capsys, monkeypatch):
    """In the launching process (n_jobs=1): one build per job, made by the check (before any job has started)
    and kept for the run."""
    from flexilc.experiment.experiment import Experiment
    started, real = [], Experiment.from_config.__func__

    def from_config(cls, cfg, cache=None):
        started.append(len(list(tmp_path.glob("*/run.json"))))  # the jobs started when this build is made
        return real(cls, cfg, cache)
    monkeypatch.setattr(Experiment, "from_config", classmethod(from_config))
    code, err = cli(capsys, "run", "-m", "hydra/launcher=flexilc", "hydra.launcher.n_jobs=1", "learner=first_order",
                    "seed=0,1,2", "trials=2", *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert code == 0 and "3 jobs: 3 complete" in err, err
    assert started == [0, 0, 0]


@pytest.mark.e2e  # sweeps through the launcher's worker processes
@pytest.mark.parametrize("bad", [["learner=first_order", "learner.ordr=1,2"], ["seed=0,1,x"]])
def test_a_bad_key_or_value_stops_the_sweep_on_the_workers_with_the_basic_launchers_line(tmp_path, capsys, bad):
    """A composition error raised on a worker keeps its cause, which flexilc's one-line error reads."""
    code, err = cli(capsys, "run", "-m", *bad, "trials=1", *QUIET, f"hydra.sweep.dir={tmp_path / 'basic'}")
    proc = start("-m", "hydra/launcher=flexilc", "hydra.launcher.n_jobs=2", *bad, "trials=1", *QUIET,
                 f"hydra.sweep.dir={tmp_path / 'flexilc'}")
    _, mine = proc.communicate(timeout=300)
    assert (proc.returncode, mine) == (code, err) and code == 2 and len(err.strip().splitlines()) == 1
    assert not [p for p in (tmp_path / "flexilc").iterdir() if p.is_dir()]


@pytest.mark.e2e  # a sweep through the launcher's worker processes, signalled
def test_sigterm_ends_a_sweep_on_the_workers_with_every_job_interrupted_or_done(tmp_path):
    """Four long jobs on two workers: SIGTERM to the launching process reaches the workers, whose jobs end
    after their current trial and whose later jobs stop before their first; the sweep exits 130."""
    proc = start("-m", "hydra/launcher=flexilc", "hydra.launcher.n_jobs=2", "learner=pd_q_first", "trials=2000",
                 "seed=0,1,2,3", *QUIET, f"hydra.sweep.dir={tmp_path}")
    wait_for(lambda: sum(status(p) == "running" for p in tmp_path.glob("*_*")) == 2)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    infos = [json.loads((p / "run.json").read_text()) for p in sorted(tmp_path.glob("*_*"))]
    assert len(infos) == 4 and {i["status"] for i in infos} == {"interrupted"}
    assert sorted(i["trials_completed"] > 0 for i in infos) == [False, False, True, True]
    assert {i["signal"] for i in infos} == {"SIGTERM"}



def stat(pid: int) -> list[str] | None:
    """The fields of /proc/<pid>/stat after the command name (state, parent, …); None for no such process."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    return [int(e) for e in os.listdir("/proc") if e.isdigit() and (stat(int(e)) or [None, None])[1] == str(pid)]


@pytest.mark.e2e  # a sweep through the launcher's worker processes, one of them killed
def test_a_killed_worker_ends_the_sweep_with_one_line_and_no_process_left(tmp_path):
    proc = start("-m", "hydra/launcher=flexilc", "hydra.launcher.n_jobs=2", "learner=pd_q_first", "trials=2000",
                 "seed=0,1,2,3", *QUIET, f"hydra.sweep.dir={tmp_path}")
    wait_for(lambda: sum(status(p) == "running" for p in tmp_path.glob("*_*")) == 2)
    workers = [w for server in children(proc.pid) for w in children(server)]  # the fork server's children
    assert len(workers) == 2
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2 and "flexilc: error: hydra/launcher=flexilc: a worker ended (exit code -9) while on job" in err
    assert all(stat(w) is None or stat(w)[0] == "Z" for w in workers)  # the other one killed too


def test_the_workers_preload_rerun_only_for_a_sweep_that_may_write_recordings(hydra_sweep):
    from omegaconf import read_write

    from hydra_plugins.flexilc_launcher.flexilc_launcher import writes_rerun
    master, context, _ = hydra_sweep
    runner = JobRunner(context, seen, master)
    assert master.output.rerun is True and writes_rerun(master, runner, [["seed=0"]])  # conf/config.yaml's default
    with read_write(master):
        master.output.rerun = False
    assert not writes_rerun(master, runner, [["seed=0"], ["learner=pd_q_first", "output.rerun=false"]])
    assert writes_rerun(master, runner, [["seed=0"], ["learner=pd_q_first", "output.rerun=true"]])

