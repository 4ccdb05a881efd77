"""What ``flexilc analyze`` (and :meth:`flexilc.Experiment.analyze`) returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def worst_ratio(norm_e_q: np.ndarray, how: str) -> dict:
    """The monotonic bound of a learner that has no one-trial norm: the worst one-trial ratio of
    predicted error norms.

    Parameters
    ----------
    norm_e_q : ndarray, shape (K,)
        ‖e_q,k‖₂ predicted for trials k = 1…K, rad.
    how : str
        How they were predicted, for the ``method`` text.

    Returns
    -------
    dict
        ``value`` max over k < K of ‖e_q,k+1‖₂ / ‖e_q,k‖₂ (NaN for K < 2), ``method`` and ``trials`` = K.
        The value depends on K: it is a maximum over the K − 1 ratios, so more trials can only
        raise it (towards 1, as the error settles at its floor).
    """
    ratios = norm_e_q[1:] / norm_e_q[:-1]
    return {"value": float(ratios.max()) if ratios.size else float("nan"),
            "method": f"max over k < K of ‖e_q,k+1‖₂ / ‖e_q,k‖₂ {how}; K = trials", "trials": int(len(norm_e_q))}


@dataclass(frozen=True)
class AnalysisResult:
    """The convergence analysis of one learner on the nominal plant.

    Attributes
    ----------
    learner : str
        Learner name.
    order : int
        Its order p.
    verdict : str
        ``converges monotonically``, ``converges asymptotically with transient growth`` or ``does not converge``.
    reason : str
        Why, with the numbers.
    monotonic_bound : dict
        ``value`` and ``method`` of the bound on one-trial growth; ``trials`` (K) when it is the
        worst one-trial ratio over K predicted trials (:func:`worst_ratio`), which depends on K.
    trials : dict
        Predicted and simulated error norms per trial (rad) and the simulated run's status.
    timings_s : dict
        Wall time of each step, s.
    eq8_sum : dict or None
        The paper's eq. 8 sums (eq. 7 law only).
    spectral_radius : dict
        ``value`` (None unless eq. 7) and ``method``.
    frequency_map : dict or None
        Per-configuration bands where the frequency factor is ≥ 1 (eq. 7 law only).
    omega : ndarray, shape (F,), optional
        Frequencies of the frequency map, rad/s.
    factors : dict of str to ndarray (F,), optional
        Convergence factor at each frequency, per configuration.
    feasibility : dict, optional
        The motor torque the reference needs on the nominal model against the drives' limits
        (:func:`flexilc.analysis.feasibility.feasibility`).
    feedback_check : dict, optional
        Whether the feedback alone holds the nominal arm on the reference
        (:func:`flexilc.analysis.feedback_check.feedback_check`).
    robustness : dict, optional
        The robustness map over plant-parameter factors (:func:`flexilc.analysis.robustness.robustness_map`).
    """

    learner: str
    order: int
    verdict: str
    reason: str
    monotonic_bound: dict
    trials: dict
    timings_s: dict
    eq8_sum: dict | None = None
    spectral_radius: dict = field(default_factory=lambda: {"value": None, "method": "defined for the eq. 7 law only"})
    frequency_map: dict | None = None
    omega: np.ndarray | None = None
    factors: dict | None = None
    feasibility: dict | None = None
    feedback_check: dict | None = None
    robustness: dict | None = None

    @property
    def bound_text(self) -> str:
        """The monotonic bound and what it is, e.g. ``‖M_1‖₂ = 1.586`` or ``0.9935 (worst one-trial ratio
        of predicted ‖e_q‖₂, trials 1–30; more trials can only raise it)``."""
        value, K = self.monotonic_bound["value"], self.monotonic_bound.get("trials")
        if K is None:
            return f"‖M_1‖₂ = {value:.4g}"
        return f"{value:.4g} (worst one-trial ratio of predicted ‖e_q‖₂, trials 1–{K}; more trials can only raise it)"

    @property
    def predicted_norm(self) -> np.ndarray:
        """‖e_q,k‖₂ predicted by the linear model for k = 1…K, rad."""
        return np.asarray(self.trials["predicted_norm_e_q"])

    @property
    def simulated_norm(self) -> np.ndarray:
        """‖e_q,k‖₂ of the nonlinear simulation on the nominal plant, rad."""
        return np.asarray(self.trials["simulated_norm_e_q"])

    def to_json(self, figures: list[str] | tuple = ()) -> dict:
        """The content of ``analysis.json`` (the per-frequency arrays stay out: they are the figure)."""
        keys = ("learner", "order", "verdict", "reason", "eq8_sum", "spectral_radius", "monotonic_bound",
                "frequency_map", "trials", "timings_s", "feasibility", "feedback_check", "robustness")
        return _jsonable({**{k: getattr(self, k) for k in keys}, "figures": list(figures)})
