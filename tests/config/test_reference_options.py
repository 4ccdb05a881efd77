"""The reference group's options (``reference.kind``: cosine, septic, table, waypoints) built through the
real config files: the default stays the paper's, each shipped YAML builds, bad values are one error."""

import dataclasses

import numpy as np
import pytest
from omegaconf import OmegaConf

from flexilc.config import options
from flexilc.config.build import build_reference, check_run
from flexilc.config.compose import compose_config
from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from flexilc.reference import CosineReference
from flexilc.reference.piecewise import PiecewisePolynomial
from tests.helpers.motion import septic_table


def test_the_default_and_a_saved_config_without_a_kind_are_the_papers_cosine():
    cfg = compose_config([])
    assert cfg.reference.kind == "cosine" and OmegaConf.get_type(cfg.reference) is options.GROUP_SCHEMAS["reference"]
    saved = OmegaConf.create(OmegaConf.to_container(cfg))
    del saved.reference["kind"]  # a run saved before reference.kind existed
    for c in (cfg, saved):
        ref = Experiment.from_config(c).loop.reference
        assert isinstance(ref, CosineReference) and ref == CosineReference()


@pytest.mark.parametrize("choice", ["paper", "septic", "table", "waypoints"])
def test_each_shipped_reference_builds_without_a_warning(choice, tmp_path):
    extra = [f"reference.path={septic_table(tmp_path / 'm.parquet', 1e-2)}"] if choice == "table" else []
    exp = Experiment.from_overrides(f"reference={choice}", *extra)
    want = CosineReference if choice == "paper" else PiecewisePolynomial
    assert isinstance(exp.loop.reference, want) and exp.warnings == ()
    q, dq, _ = exp.loop.reference.sample(exp.loop.grid.t)
    np.testing.assert_allclose(q[0], [-1.57, 2.967], atol=1e-12)
    np.testing.assert_allclose(q[-1], [0.261, 0.8726], atol=1e-6)
    assert abs(dq[-1]).max() < 1e-6


def test_a_key_of_another_kind_is_named_in_a_warning():
    """As for the learners: the urdf_ur5 preset's cosine keys under reference=septic."""
    warnings = Experiment.from_overrides("reference=septic", "reference.omega=2", "reference.amplitude=null").warnings
    assert warnings == ("reference.kind=septic ignores reference.amplitude, reference.omega (it reads q0, q_final, t_end)",)


@pytest.mark.parametrize("overrides,message", [
    (["reference.kind=spline"], "reference.kind: unknown kind 'spline' (known: cosine, septic, table, waypoints)"),
    (["reference=table"], "reference.path is required by reference.kind=table (a .parquet or .csv file)"),
    (["reference=table", "reference.path=/no/such.csv"], "/no/such.csv: no such file"),
    (["reference=waypoints", "reference.waypoints=[[90,0],[89.5,0]]"],
     "reference.waypoints, joint 1: |q| = 90 beyond sim.q_bound = 20 rad (degrees instead of rad?)"),
    (["reference=waypoints", "reference.waypoints=[[0,0]]"],
     "reference.waypoints needs at least 2 poses (start and goal), got 1"),
    (["reference=waypoints", "reference.a_max=[-1]"], "reference.a_max, joint 1: -1 is not a limit > 0"),
    (["reference=waypoints", "reference.v_max=[0.1]"], "reference.waypoints: the motion takes 51.03 s within the limits, "
                                                        "beyond sim.T = 3 s (raise sim.T or the limits)"),
    (["experiment=planar_chain3", "reference=waypoints"],
     "reference.waypoints[0] must be a pose of 3 angles (rad), one per joint, got [-1.57, 2.967]"),
    (["reference=septic", "reference.q_final=[90,0]"], "reference.q_final, joint 1: |q| = 90 beyond sim.q_bound"),
    (["reference=septic", "reference.t_end=0"], "reference.t_end must be > 0, got 0.0"),
])
def test_a_bad_reference_is_one_error_and_the_sweeps_check_says_the_same(overrides, message):
    cfg = compose_config(overrides)
    with pytest.raises(ConfigError) as built:
        Experiment.from_config(cfg)
    with pytest.raises(ConfigError) as checked:
        check_run(cfg, {})
    assert str(built.value) == str(checked.value) and message in str(built.value), str(built.value)


def test_the_options_angle_and_motion_keys_are_their_keys():
    for option in options.REFERENCES.values():
        assert set(option.angle_keys) <= set(option.keys()) and option.motion_key in option.keys()
        group = {f.name for f in dataclasses.fields(options.GROUP_SCHEMAS["reference"])}
        assert {f.name for f in dataclasses.fields(option)} <= group


def test_the_ur5_waypoint_presets_samples_respect_every_limit():
    """Must-show 4's first part, on the preset's own reference (no arm needed to build it): at the 1 ms samples
    |dq| ≤ v_max, |ddq| ≤ a_max and |Δddq / Δt| ≤ j_max on all six joints, and the velocity and acceleration
    bounds are reached (to 1 %) by some joint: the legs are as short as the limits allow (the jerk peaks at 662
    of 1500 rad/s³)."""
    cfg = compose_config(["experiment=urdf_ur5_waypoints"])
    reference, warning = build_reference(cfg.reference, 6, cfg.sim.T)
    assert warning is None and len(cfg.reference.waypoints) >= 3 and reference.t_end <= cfg.sim.T
    t = np.arange(0.0, cfg.sim.T + 1e-9, cfg.sim.dt)
    q, dq, ddq = reference.sample(t)
    jerk = np.diff(ddq, axis=0) / cfg.sim.dt
    for signal, key in ((dq, "v_max"), (ddq, "a_max"), (jerk, "j_max")):
        limit = np.broadcast_to(np.asarray(cfg.reference[key], dtype=float), (6,))
        peak = np.max(np.abs(signal), axis=0)
        assert np.all(peak <= limit * (1 + 1e-9)) and (key == "j_max" or np.max(peak / limit) > 0.99), key
    np.testing.assert_allclose(q[-1], cfg.reference.waypoints[-1], atol=1e-12)
