"""``flexilc``: the command line.

``run`` and ``analyze`` hand their arguments to real Hydra (see
:mod:`flexilc.cli.hydra_entry`); the other commands read saved runs or print figures.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import typer
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from flexilc.allocator import keep_freed_memory
from flexilc.cli.collector import fewer_collections, freeze_at_exit
from flexilc.cli.hydra_entry import EXIT_DIVERGED, EXIT_USAGE, one_line, run_hydra
from flexilc.errors import ConfigError, DivergenceError, OutputError

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode="markdown",  # rewraps help paragraphs
                  help="Iterative learning control experiments on elastic-joint robot arms.")

HYDRA_ARGS = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []}


@app.command(context_settings=HYDRA_ARGS)
def run(ctx: typer.Context, quiet: bool = typer.Option(False, "--quiet", help="One closing line.")) -> None:
    """Run one experiment, or a sweep with -m; the arguments are Hydra overrides (key=value), and
    `flexilc run --help` lists them.

    E.g. `flexilc run scenario=disturbance learner=third_order`. A run ends with up to four lines:
    max|e_q| from trial 1 to the last, whether it fell or grew, and the commands that look at the
    run; `--quiet` prints one line."""
    from flexilc.cli.run_job import RunTask, refuse_used_run_dir
    refuse_used_run_dir(list(ctx.args))
    run_hydra(RunTask(quiet=quiet), list(ctx.args))


@app.command(context_settings=HYDRA_ARGS)
def analyze(ctx: typer.Context) -> None:
    """Will this learner converge on this plant, and why; takes the same overrides as `run`.

    Eq. 8, the lifted trial map, the frequency map and a verdict, written to analysis.json."""
    from flexilc.cli.analyze_job import analyze_task
    run_hydra(analyze_task, list(ctx.args), config_name="analyze")


@app.command()
def bench(repeats: int = typer.Option(50, min=5, help="Timed trials per kernel."),
          sweep: bool = typer.Option(False, "--sweep", help="Time a 4 x SEEDS-job sweep instead (the basic, flexilc "
                                     "and joblib launchers, one after the other)."),
          seeds: int = typer.Option(32, min=1, help="Seeds per learner of --sweep (128 jobs by default)."),
          batch_seeds: int = typer.Option(128, min=0, help="Runs of the batch figures (0: leave them out)."),
          tune_budget: int = typer.Option(100, min=0, help="Runs of the timed `flexilc tune` study (0: leave it out)."),
          overrides: list[str] = typer.Argument(None, help="Config overrides, e.g. sim.dt=0.0005")) -> None:
    """Time the simulation and print one JSON object (with --sweep: time a sweep).

    The median ms per default trial (`trial_ms`), next to a C twin, and the trial time of the
    n-link planar chain for n = 2 and 3 (`planar_chain_trial_ms`) and of the UR5 preset
    (`urdf_ur5_trial_ms`, with the urdf extra); what a 30-trial run costs against its kernel
    (`run_kernel_ratio`, `run_to_kernel_ratio`), 128 builds that differ in the seed
    (`build_128_seeds_s`), BATCH_SEEDS runs as one flexilc.Batch against one after another (`batch_ratio`),
    a `flexilc run trials=1` process (`startup_run_s`) and a `flexilc tune` study of TUNE_BUDGET runs
    (`tune_s`, with the tune extra). With --sweep: a sweep's wall time with the basic, the flexilc and the
    joblib launcher, per job, whether the flexilc launcher's summaries equal the basic launcher's, and the
    kernel compile cost. Either way `machine`: the cores and the
    1-minute load average at the start and at the end."""
    from flexilc.apps.bench import machine
    load = os.getloadavg()[0]
    if sweep:
        from flexilc.apps.bench_sweep import sweep_bench
        print(json.dumps(sweep_bench(seeds) | {"machine": machine(load)}))
        return
    from flexilc.apps.bench import bench as run_bench
    from flexilc.apps.bench import run_cost, startup, trial_ms, tune_cost
    from flexilc.experiment.experiment import Experiment
    try:
        setup = Experiment.from_overrides("learner=first_order", *(overrides or []))
        chains = {"n=2": Experiment.from_overrides("plant=planar_chain", *(overrides or [])),
                  "n=3": Experiment.from_overrides("experiment=planar_chain3", *(overrides or []))}
    except (ConfigError, HydraException, OmegaConfBaseException) as exc:
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    result = run_bench(setup.nominal, repeats=repeats)
    result["planar_chain_trial_ms"] = {n: trial_ms(exp.nominal, max(5, repeats // 5)) for n, exp in chains.items()}
    try:  # the UR5 preset needs the urdf extra; a bench override it cannot take skips it, with the reason
        result["urdf_ur5_trial_ms"] = trial_ms(Experiment.from_overrides("experiment=urdf_ur5", *(overrides or [])).nominal,
                                               max(5, repeats // 5))
    except (ConfigError, DivergenceError, HydraException, OmegaConfBaseException) as exc:
        result["urdf_ur5_trial_ms"], result["urdf_ur5_skipped"] = None, one_line(exc)
    try:
        result.update(run_cost(overrides or [], repeats=max(3, repeats // 7)))
    except (ConfigError, HydraException, OmegaConfBaseException) as exc:  # an override pd_q_first/disturbance cannot take
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    if batch_seeds:
        from flexilc.apps.bench_batch import batch_cost
        result.update(batch_cost(overrides or [], seeds=batch_seeds, repeats=max(1, repeats // 25)))
    result.update(startup(max(1, repeats // 17)))
    if tune_budget:
        result.update(tune_cost(tune_budget))
    print(json.dumps(result | {"machine": machine(load)}))


@app.command("figures")
def figures_cmd(path: Path = typer.Argument(..., help="A run directory or a sweep directory."),
                out: Path = typer.Option(None, help="Where to write the figures (default: PATH/figures).")) -> None:
    """Render the comparison figures from saved Parquet alone (nothing is simulated)."""
    from flexilc.cli.reproduce import figures
    out_dir, files = figures(path, out)
    print(f"flexilc: {len(files)} figure files -> {out_dir}")


@app.command("collect")
def collect_cmd(sweep: Path = typer.Argument(..., help="A sweep directory (flexilc run -m)."),
                histories: bool = typer.Option(False, "--histories", help="Also merge the jobs' errors.parquet."),
                out: Path = typer.Option(None, help="Where to write (default: SWEEP/collected)."),
                figures: bool = typer.Option(True, "--figures/--no-figures", help="Render the sweep figures.")) -> None:
    """Merge every job of a sweep into one Parquet dataset and render the sweep figures.

    The dataset holds the jobs, the per-trial summaries and, on request, the histories, with the
    swept overrides as columns."""
    from flexilc.apps.collect import collect, final_error_lines, incomplete_line, status_counts
    result = collect(sweep, histories=histories, out_dir=out, figures=figures)
    for job in result.jobs:
        if job.status != "complete":
            print(incomplete_line(job), file=sys.stderr)
    for line in final_error_lines(result.jobs, result.swept):
        print(line)
    rows = ", ".join(f"{name} ({n} rows)" for name, n in result.files.items())
    swept = ", ".join(result.swept) or "none"
    recording = f", {result.recording.name} (`flexilc view {sweep}` compares the jobs)" if result.recording else ""
    print(f"flexilc: {len(result.jobs)} jobs ({status_counts(result.jobs)}), swept: {swept} -> "
          f"{result.out_dir}: {rows}, {len(result.figures)} figure files{recording}")


@app.command("tune")
def tune_cmd(study: str = typer.Argument(..., help="A study in conf/tune, e.g. pd_q_first_disturbance."),
             budget: int = typer.Option(None, min=1, help="Runs in the study (default: the study's budget)."),
             storage: str = typer.Option(None, help="Optuna storage URL (default: the journal outputs/tune/STUDY.log)."),
             out: Path = typer.Option(None, help="Where to write the preset (default: experiments/)."),
             progress_mode: str = typer.Option("auto", "--progress", help="auto, always or never.")) -> None:
    """Tune a learner's parameters on a scenario (Optuna; resumable) and write the best as a preset."""
    from flexilc.apps.tune import load_spec, tune
    from flexilc.cli.progress import progress
    spec = load_spec(study)
    total = budget or spec.budget
    with progress(total, study, progress_mode, unit="run") as bar:
        def on_run(k, value, best):
            bar.n = min(k, total)
            bar.set_postfix_str(f"best {best:.4g} rad")
        try:
            result = tune(study, budget=budget, storage=storage, preset_dir=out, on_run=on_run)
        except KeyboardInterrupt:
            print(f"flexilc: interrupted: the finished runs are kept in the study; run `flexilc tune {study}` "
                  "again to resume", file=sys.stderr)
            raise SystemExit(130) from None
    print(f"flexilc: {study}: {result.runs} runs ({result.new_runs} now, {result.diverged} diverged); best "
          f"{result.best_value:.4g} rad against {result.baseline:.4g} rad shipped, with {' '.join(result.best_overrides)}"
          f" -> {result.preset}")


@app.command("reproduce")
def reproduce_cmd(out: Path = typer.Option(None, help="Output dir (default: outputs/reproduce/<date_time>)."),
                  overrides: list[str] = typer.Argument(
                      None, help="Extra overrides for every run, e.g. output.rerun=false")) -> None:
    """Rerun the paper's section 6 and write figures and report.md with a verdict on each claim.

    Every sec6_* preset of experiments/ is run as one sweep."""
    from flexilc.cli.reproduce import reproduce
    out_dir = out or Path("outputs") / "reproduce" / time.strftime("%Y-%m-%d_%H-%M-%S")
    path, claims, wall = reproduce(out_dir, list(overrides or []))
    for c in claims:
        print(f"- {c.claim}: {c.verdict}\n    {c.measured}")
    print(f"flexilc: report -> {path} ({wall:.1f} s)")


@app.command("learn-step")
def learn_step_cmd(data: Path = typer.Option(None, help="The log of the trial the state issued its last input for: "
                                             ".parquet, .csv or a ROS 2 bag directory; omit on a new state to get v_1 = 0."),
                   state: Path = typer.Option(..., help="The session's state directory (the first call makes it)."),
                   out: Path = typer.Option(..., help="Where to write the next input v (.parquet or .csv); its record "
                                            "beside it, the same name with .json."),
                   new: bool = typer.Option(False, "--new", help="Start a session with --data as trial 1 (the state "
                                            "must not exist yet)."),
                   out_bag: Path = typer.Option(None, help="Also write the next input as a ROS 2 bag (MCAP) directory, "
                                                "on measured.topics.input."),
                   overrides: list[str] = typer.Argument(None, help="Config overrides: learner, reference, sim.dt, ...")) -> None:
    """One learning step for a real arm: read the measured trial, write the next learning input."""
    from omegaconf import OmegaConf

    from flexilc.apps.learn_step import learn_step, record_path, session_config
    from flexilc.experiment.experiment import Experiment
    try:
        exp = Experiment.from_config(session_config(state, overrides or []))
    except (HydraException, OmegaConfBaseException) as exc:
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    cfg = exp.config
    if exp.feedback_check.get("warning"):  # the feedback alone does not hold the arm: before any trial is run on it
        print(f"flexilc: warning: {exp.feedback_check['warning']}", file=sys.stderr)
    record = learn_step(exp, state, data, out, OmegaConf.to_container(cfg.measured, resolve=True), new=new,
                        out_bag=out_bag, overrides=overrides or [])
    made = f"new state {state} (made)" if record["created"] else f"state {state}"
    bag = f" and {out_bag}" if out_bag is not None else ""
    if record["measured_trial"] is None:
        print(f"flexilc: {made}: trial 1 input (v = 0) -> {out}{bag}, record {record_path(out)}")
    else:
        m = ", ".join(f"{x:.4g}" for x in record["summary"]["max_abs_e_q"])
        derived = f" (derived from q: {', '.join(record['derived'])})" if record["derived"] else ""
        print(f"flexilc: {made}: trial {record['measured_trial']} measured, max|e_q| = [{m}] rad{derived}; "
              f"trial {record['next_trial']} input -> {out}{bag}, record {record_path(out)}")
        limits = record.get("limits")
        if limits and limits["rule"] == "clip":
            print(f"flexilc: warning: {limits['why']}" if limits["clipped"] is None else
                  f"flexilc: the next input is clipped to the torque limits at {limits['clipped']} samples × joints",
                  file=sys.stderr if limits["clipped"] is None else sys.stdout)


@app.command("identify", context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
def identify_cmd(ctx: typer.Context,
                 data: list[Path] = typer.Option(None, help="A measured trial in learn-step's layout (.parquet, .csv or "
                                                 "a ROS 2 bag); repeat it, or give several files after it."),
                 out: Path = typer.Option(None, help="Write the estimates as a plant preset (.yaml; put it in "
                                          "DIR/plant/ and run with plant=NAME 'hydra.searchpath=[file://DIR]')."),
                 ) -> None:
    """Estimate the plant's parameters (identify.params: K, J, F1, Fm) from measured trials, by least squares of
    the simulated closed loop against the logs; the other arguments are config overrides, as for `run`."""
    from flexilc.apps.identify import identify_logs, report_lines, split_data, usage
    from flexilc.experiment.experiment import Experiment
    logs, overrides = split_data(data, list(ctx.args))
    try:
        exp = Experiment.from_overrides(*overrides)
    except (HydraException, OmegaConfBaseException) as exc:
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    estimate, preset = identify_logs(exp, logs, out)
    print(f"flexilc: identify: {len(estimate.params)} parameters from {len(logs)} trial{'s' if len(logs) != 1 else ''}:")
    print("\n".join(report_lines(estimate, exp.config.identify.flag_interval)))
    if preset is not None:
        print(f"flexilc: plant preset -> {preset}; use it: {usage(preset)}")


@app.command()
def view(paths: list[Path] = typer.Argument(..., help="Run directories, sweep directories or .rrd files."),
         web: bool = typer.Option(False, "--web", help="Serve the web viewer on 127.0.0.1 instead of a native window."),
         screenshot: Path = typer.Option(None, help="Render in headless Chromium to this PNG and exit."),
         tab: str = typer.Option("errors", help="Tab to open: errors, inputs, tracking, rates, step.")) -> None:
    """Open the Rerun viewer on one or more runs' timelines (a sweep: one recording per job, and
    the comparison of every job once `flexilc collect` has run; --screenshot renders the first)."""
    from flexilc.cli.view import open_viewer
    open_viewer(paths, web=web, screenshot=screenshot, tab=tab)


def main() -> None:
    """Console-script entry point."""
    os.environ.setdefault("MPLBACKEND", "Agg")  # figures are files here; the library itself picks no backend
    freeze_at_exit()
    keep_freed_memory()  # a run's arrays reuse the memory the last one freed (flexilc.allocator)
    try:
        with fewer_collections():
            app()
    except DivergenceError as exc:
        print(f"flexilc: diverged: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_DIVERGED) from None
    except (ConfigError, OutputError) as exc:  # a bad value; a write that failed (full disk, file-size limit)
        print(f"flexilc: error: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    except OSError as exc:  # an unwritable, impossible or occupied path
        where = f" {exc.filename}" if exc.filename else ""
        print(f"flexilc: error: cannot use{where}: {exc.strerror or exc}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
