"""``flexilc``: the command line.

``run`` and ``analyze`` hand their arguments to real Hydra (see
:mod:`flexilc.cli.hydra_entry`); the other commands read saved runs or print figures.
"""

from __future__ import annotations

import json
import sys

import typer

from flexilc.cli.hydra_entry import EXIT_USAGE, one_line, run_hydra
from flexilc.errors import ConfigError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Iterative learning control experiments on elastic-joint robot arms.")

HYDRA_ARGS = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []}


@app.command(context_settings=HYDRA_ARGS)
def run(ctx: typer.Context) -> None:
    """Run one experiment, or a sweep with -m. Arguments are Hydra overrides,
    e.g. `flexilc run scenario=disturbance learner=third_order` (`flexilc run --help` for Hydra's help)."""
    from flexilc.cli.run_job import run_task
    run_hydra(run_task, list(ctx.args))


@app.command(context_settings=HYDRA_ARGS)
def analyze(ctx: typer.Context) -> None:
    """Will this learner converge on this plant, and why: eq. 8, the lifted trial map, the
    frequency map and a verdict. Takes the same overrides as `run`; writes analysis.json."""
    from flexilc.cli.analyze_job import analyze_task
    args = list(ctx.args)
    if not any(a.startswith("hydra.run.dir=") for a in args):
        args.append("hydra.run.dir=outputs/analysis/${now:%Y-%m-%d_%H-%M-%S}_${learner.name}")
    run_hydra(analyze_task, args)


@app.command()
def bench(repeats: int = typer.Option(50, min=5, help="Timed trials per kernel."),
          overrides: list[str] = typer.Argument(None, help="Config overrides, e.g. sim.dt=0.0005")) -> None:
    """Print one JSON object: median ms per default trial (`trial_ms`), next to a C twin."""
    from flexilc.bench import bench as run_bench
    from flexilc.config.build import build_run
    from flexilc.config.compose import compose_config
    try:
        setup = build_run(compose_config(["learner=first_order", *(overrides or [])]))
    except Exception as exc:  # composition and value errors alike are user input here
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    print(json.dumps(run_bench(setup.nominal, repeats=repeats)))


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except ConfigError as exc:
        print(f"flexilc: error: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
