"""The claims of the paper's section 6, measured on saved runs, as a Markdown report.

Every number comes from the runs' Parquet files (and, for eq. 8, from the learner gains in
each run's saved config); nothing here simulates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexilc.analysis.eq8 import eq8_sums
from flexilc.experiment.experiment import Experiment
from flexilc.experiment.saved import SavedRun

HOLDS, FAILS, CONDITIONAL = "holds", "does not hold", "holds only under stated conditions"

#: The scenarios of the claims 6.1, 6.2 and 6.3, in the order of the claims table.
CLAIM_SCENARIOS = ("nominal", "initial_error", "disturbance")


@dataclass
class Claim:
    claim: str
    measured: str
    verdict: str


def max_err(run: SavedRun) -> np.ndarray:
    """max over joints of max_t |e_q| per trial, rad, shape (K,)."""
    return run.summary.groupby("trial").max_abs_e_q.max().sort_index().to_numpy()


def trials_to(run: SavedRun, threshold: float) -> int | None:
    """First trial whose max|e_q| (worst joint) is ≤ threshold, or None."""
    hit = np.nonzero(max_err(run) <= threshold)[0]
    return int(hit[0]) + 1 if len(hit) else None


def _fmt_k(k: int | None, K: int) -> str:
    return f"{k}" if k is not None else f"not in {K}"


def _at(run: SavedRun, ks=(1, 10, 30)) -> str:
    e = max_err(run)
    return ", ".join(f"k={k}: {e[k - 1]:.4f}" for k in ks if k <= len(e))


def where_error_sits(run: SavedRun, window: tuple[float, float]) -> str:
    """Time of the largest |e_q| of the last trial and the share of its squared error in ``window``."""
    df = run.e_q
    last = df[df.trial == df.trial.max()]
    parts = []
    for joint, g in last.groupby("joint"):
        t_max = float(g.t.iloc[int(np.argmax(np.abs(g.e_q.to_numpy())))])
        sq = g.e_q.to_numpy() ** 2
        share = sq[(g.t >= window[0]).to_numpy() & (g.t <= window[1]).to_numpy()].sum() / sq.sum()
        parts.append(f"joint {joint}: peak at t = {t_max:.2f} s, {100 * share:.0f} % of Σe² in "
                     f"[{window[0]:g}, {window[1]:g}] s")
    return "; ".join(parts)


START_S, KINK_HALF_WIDTH_S = 0.1, 0.05


def _cause(t: float, kink_s: float, delta: list[float]) -> str:
    """What forces an error peak at time ``t`` (s) of the paper's reference, with initial error ``delta`` (rad)."""
    step = "the reference starts with a step in acceleration that the elastic arm at rest cannot follow at once"
    if t <= START_S:
        if any(delta):
            return f"the start: no input changes x(0), so the initial error δ = {list(delta)} rad stays, and {step}"
        return f"the start: {step}"
    if abs(t - kink_s) <= KINK_HALF_WIDTH_S:
        return f"the reference kink at t = {kink_s:g} s (a jump of about 1e-3 rad in position that no input can follow)"
    return "error content the learner has not (yet) learned"


def _rank(name: str, order: Sequence[str]) -> tuple[int, str]:
    """Position of ``name`` in ``order``; names not there come after, by name."""
    return (order.index(name), "") if name in order else (len(order), name)


def claims_order(runs: list[SavedRun], learners: Sequence[str]) -> list[SavedRun]:
    """``runs`` by scenario (the claims table's: nominal, initial_error, disturbance), then by learner
    in the order of ``learners``; runs of the same pair keep their path order."""
    return sorted(runs, key=lambda r: (_rank(r.scenario, CLAIM_SCENARIOS), _rank(r.learner, learners), str(r.path)))


def best_learner_lines(runs: list[SavedRun], kink_s: float) -> list[str]:
    """Per scenario, in the order of ``runs``: the learner with the lowest last-trial max|e_q|, where
    that error sits, and why."""
    lines = []
    for scenario in dict.fromkeys(r.scenario for r in runs):
        group = [r for r in runs if r.scenario == scenario and len(max_err(r))]
        best = min(group, key=lambda r: max_err(r)[-1])
        e, delta = max_err(best), list(best.config().scenario.delta)
        df = best.e_q
        last = df[df.trial == df.trial.max()]
        parts = []
        for joint, g in last.groupby("joint"):
            i = int(np.argmax(np.abs(g.e_q.to_numpy())))
            t = float(g.t.iloc[i])
            parts.append(f"joint {joint}: {abs(g.e_q.iloc[i]):.2g} rad at t = {t:.3f} s, forced by {_cause(t, kink_s, delta)}")
        lines.append(f"- `{scenario}`: `{best.learner}`, max|e_q| = {e[-1]:.3g} rad at trial {len(e)}; " + "; ".join(parts))
    return lines


def family_claims(family: str, runs: dict[tuple[str, str], SavedRun], pair: list[str], threshold: float) -> list[Claim]:
    first, third = pair

    def get(learner: str, scenario: str) -> SavedRun | None:
        return runs.get((learner, scenario))

    claims = []
    # 6.1: smaller tracking error with the third-order law
    f, t = get(first, "nominal"), get(third, "nominal")
    if f and t:
        ef, et = max_err(f), max_err(t)
        K = min(len(ef), len(et))
        same = abs(et[K - 1] - ef[K - 1]) <= 1e-3 * ef[K - 1]
        smaller = et[K - 1] < ef[K - 1] and not same
        converging = ef[K - 1] < ef[0] and et[K - 1] < et[0]
        verdict = (HOLDS if smaller and converging else
                   CONDITIONAL if smaller else FAILS)
        note = ("" if not converging else
                "; both end at the same error: the fixed point of eq. 7 depends on ΣA_i and ΣB_i, not on how "
                "the gains are split over the past trials" if same else "")
        claims.append(Claim(f"[{family}] 6.1 smaller tracking error with the third-order law",
                            f"max|e_q| (rad), {first}: {_at(f)}; {third}: {_at(t)}"
                            + ("" if converging else "; the error grows with the trials") + note, verdict))
    # 6.2: recovery from the initial-state error in 10 iterations against 14
    f, t = get(first, "initial_error"), get(third, "initial_error")
    fn, tn = get(first, "nominal"), get(third, "nominal")
    if f and t:
        kf, kt = trials_to(f, threshold), trials_to(t, threshold)
        K = len(max_err(f))
        effect = ""
        if fn and tn:
            d = max(np.abs(max_err(f) - max_err(fn)).max(), np.abs(max_err(t) - max_err(tn)).max())
            effect = f"; largest change of max|e_q| caused by δ = 0.002 rad: {d:.2g} rad"
        if kf is None and kt is None:
            verdict = FAILS
        elif kt is not None and (kf is None or kt < kf):
            verdict = HOLDS if (kt <= 10 and (kf is None or kf >= 14)) else CONDITIONAL
        else:
            verdict = FAILS
        claims.append(Claim(f"[{family}] 6.2 recovery from the initial error in 10 iterations (third) against 14 (first)",
                            f"trials to max|e_q| ≤ {threshold:g} rad: {first} {_fmt_k(kf, K)}, "
                            f"{third} {_fmt_k(kt, K)}{effect}", verdict))
    # 6.3: robust to disturbance (m2 +20 %), noise and initial error; third order faster
    f, t = get(first, "disturbance"), get(third, "disturbance")
    if f and t and fn and tn:
        ratios = [max_err(r)[-1] / max_err(n)[-1] for r, n in ((f, fn), (t, tn))]
        converging = all(max_err(r)[-1] < max_err(r)[0] for r in (f, t))
        kf, kt = trials_to(f, threshold), trials_to(t, threshold)
        K = len(max_err(f))
        robust = converging and max(ratios) < 1.1
        verdict = HOLDS if robust and kt is not None and (kf is None or kt < kf) else CONDITIONAL if robust else FAILS
        claims.append(Claim(f"[{family}] 6.3 robust to m2 +20 %, noise and initial error; third order faster",
                            f"last-trial max|e_q| disturbance / nominal: {first} {ratios[0]:.3f}, {third} {ratios[1]:.3f}; "
                            f"trials to ≤ {threshold:g} rad: {first} {_fmt_k(kf, K)}, {third} {_fmt_k(kt, K)}"
                            + ("" if converging else "; the error grows with the trials"), verdict))
    return claims


def eq8_claim(runs: list[SavedRun], learners: list[str]) -> Claim:
    parts, holds = [], []
    seen = set()
    for run in runs:
        if run.learner in learners and run.learner not in seen:
            seen.add(run.learner)
            setup = Experiment.from_config(run.config())
            s = eq8_sums(setup.nominal, setup.learner)
            holds.append(s["holds"])
            parts.append(f"{run.learner}: S = {s['value']:.3g} (rotor-acceleration channel {s['rotor_channel_value']:.3g})")
    return Claim("eq. 8 satisfied by the chosen gains (S1 + S2 + S3 < 1, learner's error channel)",
                 "; ".join(parts), HOLDS if holds and all(holds) else FAILS)


def _cell(text: str) -> str:
    """Text safe inside a Markdown table cell."""
    return text.replace("|", "\\|")


@dataclass
class Report:
    """What report.md says of a set of runs (:func:`judge`): the runs in the order of its per-run sections, the
    claims and the lines of the sections that read the runs' tables."""
    runs: list[SavedRun]
    claims: list[Claim]
    sections: list[str]


def judge(runs: list[SavedRun], families: dict[str, list[str]], threshold: float, window: tuple[float, float],
          also_shown: dict[str, list[str]] | None = None) -> Report:
    """The claims of ``families`` on ``runs`` and the sections on the best learner per scenario and where each
    run's remaining error sits; every table the report needs is read here.

    The per-run sections list the runs by scenario, then by learner: the ``families`` in the order of
    the claims table, then the ``also_shown`` learners, then any other learner by name.
    """
    learners = [m for group in (families, also_shown or {}) for members in group.values() for m in members]
    runs = claims_order(runs, learners)
    index = {(r.learner, r.scenario): r for r in runs}
    claims = []
    for family, pair in families.items():
        claims += family_claims(family, index, pair, threshold)
    claims.append(eq8_claim(runs, families.get("paper", [])))
    sections = ["## The best learner per scenario, and what its remaining error is", ""]
    sections += best_learner_lines(runs, window[0])
    sections += ["", "## Where the remaining error sits (last trial)", ""]
    sections += [f"- `{r.learner}` / `{r.scenario}`: {where_error_sits(r, window)}" for r in runs]
    return Report(runs, claims, sections)


def write_report(out_dir: Path, report: Report, figures: list[str], wall_s: float | None = None) -> Path:
    """Write report.md of ``report`` into ``out_dir``, with links to the ``figures`` (file names in
    ``out_dir``/figures) and the wall time ``wall_s`` (s) it took; returns its path."""
    lines = ["# flexilc reproduce: the paper's section 6", ""]
    if wall_s is not None:
        lines += [f"Wall time: {wall_s:.1f} s for {len(report.runs)} runs, figures and this report.", ""]
    lines += ["| claim of the paper | measured in this run | verdict |", "| --- | --- | --- |"]
    lines += [f"| {_cell(c.claim)} | {_cell(c.measured)} | **{c.verdict}** |" for c in report.claims]
    lines += ["", *report.sections]
    lines += ["", "## Figures", ""]
    for f in figures:
        if f.endswith(".png"):
            lines.append(f"- [{f}](figures/{f}) ([pdf](figures/{f[:-4]}.pdf))")
    lines += ["", "## Runs", ""]
    lines += [f"- `{r.learner}` / `{r.scenario}`: `{r.path}` ({r.info['status']})" for r in report.runs]
    path = Path(out_dir) / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
