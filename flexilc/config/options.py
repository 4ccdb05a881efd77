"""The shipped options of the plug-in groups, one structured config each, and the tables built from them.

Four config groups take plug-ins: ``plant``, ``feedback``, ``learner`` and ``reference``. A shipped
option is one dataclass below (its keys, with their types, defaults and units) whose ``target`` names,
as a ``_target_`` does, the class or function :func:`flexilc.config.build.instantiate` calls with them,
and one YAML in conf/<group>/ whose defaults list puts the group's schema under it. It is chosen by its
name key (``plant.model``, ``feedback.law``, ``learner.kind``, ``reference.kind``). A plug-in is a YAML of
its own that names its class with ``_target_``; its keys are that class's arguments.

A group's schema (:data:`GROUP_SCHEMAS`) holds the keys of every shipped option of the group: it is
built from the options, not kept by hand. So a key of another option of the group reaches the builder,
which judges it as before (``plant.m1`` under ``model: urdf`` is refused as no parameter of that plant,
``learner.B`` under ``kind: norm_optimal`` is a warning that the learner ignores it, and
``learner.kind=gradient`` over ``learner=third_order`` switches the law and names the keys it ignores),
while a key no option has (``learner.ordr``) or a wrong type fails at composition.

This module imports nothing of the numerical core, so the command line starts without it.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar


class Option:
    """Base of a shipped option. ``target``: the dotted path of what it builds; ``select``: the group's
    name key, whose default in the option's dataclass is the option's name; ``group_keys``: keys every
    option of the group has that the build reads itself (they are not passed to the target)."""

    target: ClassVar[str]
    select: ClassVar[str | None] = None
    group_keys: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def option_name(cls) -> str:
        """The option's value of the name key (``two_link``, ``link_pd``, ``norm_optimal``)."""
        return next(f.default for f in dataclasses.fields(cls) if f.name == cls.select)

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The keys the option passes to its target, in order: every field but the name key and ``group_keys``."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.name != cls.select and f.name not in cls.group_keys)


# ---------------------------------------------------------------------------------------------- plant

@dataclass
class PlantOption(Option):
    """A shipped arm, chosen by ``plant.model``. A key left null takes the arm's own default. Every arm has
    elastic joints: rotor inertias J (kg·m²), stiffnesses K (N·m/rad), link- and motor-side friction F1, Fm
    (N·m·s/rad), each per joint (one number for every joint, or one per joint), and drives whose torque
    limits are ``u_max`` (N·m, > 0, ``inf`` for none, per joint as the others; null: no limit, except for
    ``model: urdf``, whose null is the URDF's effort limits). The drive applies clip(u, −u_max, u_max)."""

    select = "model"
    J: list[float] | None = None
    K: list[float] | None = None
    F1: list[float] | None = None
    Fm: list[float] | None = None
    u_max: list[float] | None = None


@dataclass
class TwoLinkPlant(PlantOption):
    """``model: two_link``, the paper's arm of eq. 25 (:class:`flexilc.plant.TwoLinkElastic`): tip masses
    m1, m2 (kg), link lengths L1, L2 (m), gravity g (m/s²)."""

    target = "flexilc.plant.two_link.TwoLinkElastic"
    model: str = "two_link"
    m1: float | None = None
    m2: float | None = None
    L1: float | None = None
    L2: float | None = None
    g: float | None = None


@dataclass
class PlanarChainPlant(PlantOption):
    """``model: planar_chain``, an n-link planar elastic arm (:func:`flexilc.plant.planar.planar_chain`):
    per-link masses m (kg), lengths L (m), centres of mass lc (m) and inertias I (kg·m²), gravity g."""

    target = "flexilc.plant.planar.planar_chain"
    model: str = "planar_chain"
    n: int | None = None
    m: list[float] | None = None
    L: list[float] | None = None
    g: float | None = None
    lc: list[float] | None = None
    I: list[float] | None = None  # noqa: E741


@dataclass
class UrdfPlant(PlantOption):
    """``model: urdf``, a serial chain from a URDF via Pinocchio (:func:`flexilc.plant.urdf.urdf_chain`):
    ``robot`` (an example-robot-data name) or ``path``, the ``joints`` kept (names; the others locked at
    ``q_locked``, rad); J, K, F1, Fm per kept joint."""

    target = "flexilc.plant.urdf.urdf_chain"
    model: str = "urdf"
    robot: str | None = None
    path: str | None = None
    joints: list[str] | None = None
    q_locked: list[float] | None = None


# ------------------------------------------------------------------------------------------- feedback

@dataclass
class FeedbackOption(Option):
    """A shipped feedback law u_1 of eq. 2, chosen by ``feedback.law``; gains per joint, SI units.
    ``gravity_compensation: true`` adds the nominal model's g(q_d(t_j)) to u, held over each step (the
    build's, not the law's: every feedback option, a plug-in too, may set it)."""

    select = "law"
    group_keys = ("gravity_compensation",)
    gravity_compensation: bool = False


@dataclass
class LinkPDFeedback(FeedbackOption):
    """``law: link_pd``, eq. 26 (:func:`flexilc.sim.feedback.link_pd`): k1 (N·m/rad), k2, k3 (N·m·s/rad),
    ``signs``: ``stabilising`` or ``printed`` (eq. 26 as typeset, unstable)."""

    target = "flexilc.sim.feedback.link_pd"
    law: str = "link_pd"
    k1: list[float] | None = None
    k2: list[float] | None = None
    k3: list[float] | None = None
    signs: str = "stabilising"


@dataclass
class MotorPDFeedback(FeedbackOption):
    """``law: motor_pd``, eq. 3 (:func:`flexilc.sim.feedback.motor_pd`): kp (N·m/rad), kd (N·m·s/rad)."""

    target = "flexilc.sim.feedback.motor_pd"
    law: str = "motor_pd"
    kp: list[float] | None = None
    kd: list[float] | None = None


@dataclass
class DesignedFeedback(FeedbackOption):
    """``law: designed`` (:func:`flexilc.analysis.feedback_design.designed`): eq. 3's motor-side PD with gains
    placed on the nominal arm linearised at the start pose, each joint's closed-loop pair at ``bandwidth_hz``
    (Hz, > 0) with damping ratio ``damping`` (> 0)."""

    target = "flexilc.analysis.feedback_design.designed"
    law: str = "designed"
    bandwidth_hz: float | None = None
    damping: float | None = None


# -------------------------------------------------------------------------------------------- learner

@dataclass
class ErrorConfig:
    """Weights of the learning error ε = q·e_q + dq·e_dq + ddq·e_ddq."""
    q: float = 0.0
    dq: float = 0.0
    ddq: float = 1.0


@dataclass
class QFilterConfig:
    """Zero-phase Butterworth Q-filter in second-order sections (order 1 … 12 per pass); ``cutoff_hz: null`` switches it off."""
    cutoff_hz: float | None = None
    order: int = 2


@dataclass
class LearnerOption(Option):
    """A shipped learning law, chosen by ``learner.kind``; ``name`` is the run's learner key (results,
    folder names). Its target also gets the nominal closed loop as ``model``."""

    select = "kind"
    group_keys = ("name",)
    name: str = "learner"


@dataclass
class HigherOrderLearner(LearnerOption):
    """``kind: higher_order``, eq. 7 (:func:`flexilc.config.build.higher_order`): ``order`` p, ``A`` and
    ``B`` (p entries, each a number for every joint or one per joint), the ``error`` channel, a Q-filter
    on v, a ``lead`` in samples and ``constraints`` (``auto``/``on``: under torque limits the driver clips v
    so the predicted torque stays within them; ``off``: the drive alone saturates; flexilc.learners.limits)."""

    target = "flexilc.config.build.higher_order"
    kind: str = "higher_order"
    order: int = 1
    A: list[Any] = field(default_factory=lambda: [1.0])
    B: list[Any] = field(default_factory=lambda: [0.5])
    error: ErrorConfig = field(default_factory=ErrorConfig)
    q_filter: QFilterConfig = field(default_factory=QFilterConfig)
    lead: int = 0
    constraints: str = "auto"


@dataclass
class NormOptimalLearner(LearnerOption):
    """``kind: norm_optimal`` (:func:`flexilc.config.build.norm_optimal`): a Q-filter on the input change,
    ``w_e`` (1/rad² per joint), ``w_dv`` (1/(N·m)² per joint), ``linearize`` (``every_trial`` or
    ``once``), ``gain`` in (0, 1], ``constraints`` (``auto``: on when the plant has ``u_max``; ``on``; ``off``):
    the constrained update, a QP on the linearised model (flexilc.learners.constrained)."""

    target = "flexilc.config.build.norm_optimal"
    kind: str = "norm_optimal"
    q_filter: QFilterConfig = field(default_factory=QFilterConfig)
    w_e: list[float] = field(default_factory=lambda: [1.0])
    w_dv: list[float] = field(default_factory=lambda: [1e-8])
    linearize: str = "every_trial"
    gain: float = 1.0
    constraints: str = "auto"


@dataclass
class GradientLearner(LearnerOption):
    """``kind: gradient`` (:func:`flexilc.config.build.gradient`): as norm_optimal, with the step ``beta``
    (null: exact line search) instead of ``w_dv``; ``constraints`` as for higher_order (the driver's clip)."""

    target = "flexilc.config.build.gradient"
    kind: str = "gradient"
    q_filter: QFilterConfig = field(default_factory=QFilterConfig)
    w_e: list[float] = field(default_factory=lambda: [1.0])
    beta: float | None = None
    linearize: str = "every_trial"
    gain: float = 1.0
    constraints: str = "auto"


@dataclass
class LearnerPlugin:
    """The learner group's keys for a class of your own named on top of a shipped option
    (``learner._target_=my_pkg.MyLaw +learner.params.gain=3``): it gets ``params`` only."""

    _target_: str | None = None
    params: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------------------ reference

@dataclass
class ReferenceOption(Option):
    """A shipped desired link trajectory q_d(t), chosen by ``reference.kind`` (default ``cosine``, the
    paper's). ``angle_keys``: its keys that are angles, each checked against ``sim.q_bound`` ("degrees
    instead of rad?"); ``motion_key``: the key named when q_d(t) between them goes beyond the bound. The
    table and waypoint references end where their motion ends (``t_end`` is the cosine's and septic's key)."""

    select = "kind"
    angle_keys: ClassVar[tuple[str, ...]] = ()
    motion_key: ClassVar[str] = "kind"


@dataclass
class CosineReferenceOption(ReferenceOption):
    """``kind: cosine``, the paper's move (:class:`flexilc.reference.cosine.CosineReference`): q_d(t) = q0 +
    amplitude (1 − cos ωt) up to t_end, then q_final; ``amplitude: null`` makes the move end exactly at
    q_final, amplitude = (q_final − q0) / (1 − cos ω t_end). Angles rad per joint, ω rad/s, t_end s."""

    target = "flexilc.reference.cosine.CosineReference"
    angle_keys = ("q0", "q_final")
    motion_key = "amplitude"
    kind: str = "cosine"
    q0: list[float] = field(default_factory=lambda: [-1.57, 2.967])
    amplitude: list[float] | None = field(default_factory=lambda: [0.916, -1.047])
    omega: float = 1.26
    t_end: float = 2.5
    q_final: list[float] = field(default_factory=lambda: [0.261, 0.8726])


@dataclass
class SepticReferenceOption(ReferenceOption):
    """``kind: septic`` (:func:`flexilc.reference.septic.septic`): from q0 to q_final (rad per joint) in
    t_end (s) along 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, τ = t / t_end, at rest with zero jerk at both ends, then held;
    the paper's start, goal and duration by default."""

    target = "flexilc.reference.septic.septic"
    angle_keys = ("q0", "q_final")
    motion_key = "t_end"
    kind: str = "septic"
    q0: list[float] = field(default_factory=lambda: [-1.57, 2.967])
    q_final: list[float] = field(default_factory=lambda: [0.261, 0.8726])
    t_end: float = 2.5


@dataclass
class TableReferenceOption(ReferenceOption):
    """``kind: table`` (:func:`flexilc.io.reference_table.table`): q_d(t) from the Parquet or CSV file
    ``path`` (long layout t, joint, q, optional dq, ddq), through a quintic spline; it must reach sim.T."""

    target = "flexilc.io.reference_table.table"
    motion_key = "path"
    kind: str = "table"
    path: str | None = None


@dataclass
class WaypointsReferenceOption(ReferenceOption):
    """``kind: waypoints`` (:func:`flexilc.reference.septic.waypoints`): rest-to-rest septic legs through
    the ``waypoints`` (poses, rad per joint, ≥ 2), each as short as the limits ``v_max`` (rad/s), ``a_max``
    (rad/s²), ``j_max`` (rad/s³) allow (one number for every joint or one per joint), with a hold of
    ``dwell`` (s) at each intermediate waypoint; the motion must end within sim.T."""

    target = "flexilc.reference.septic.waypoints"
    angle_keys = ("waypoints",)
    motion_key = "waypoints"
    kind: str = "waypoints"
    waypoints: list[Any] | None = None  # poses, each a list of numbers (checked by the target)
    v_max: list[float] | None = None
    a_max: list[float] | None = None
    j_max: list[float] | None = None
    dwell: float = 0.0


# ------------------------------------------------------------------------------------- the tables

def shipped(base: type) -> dict[str, type]:
    """The shipped options of a group, by name: the dataclasses deriving from ``base``."""
    return {cls.option_name(): cls for cls in base.__subclasses__()}


PLANTS = shipped(PlantOption)
FEEDBACK_LAWS = shipped(FeedbackOption)
LEARNERS = shipped(LearnerOption)
REFERENCES = shipped(ReferenceOption)


def group_schema(name: str, options, *extra: type) -> type:
    """One dataclass with the fields of every class of ``options`` and ``extra``, in order of first
    appearance; the name key's default is the first option's (the group's default), any other field the
    options share must agree in type and default (else TypeError). It is made a name of this module, so a
    config holding it pickles (a launcher's worker returns its job's config to the launching process)."""
    fields: dict[str, tuple] = {}
    for cls in (*options, *extra):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            spec = (hints[f.name], f)
            if f.name not in fields:
                fields[f.name] = spec
            elif f.name != getattr(cls, "select", None) and _value(spec) != _value(fields[f.name]):
                raise TypeError(f"{cls.__name__}.{f.name} differs from the same key of another {name} option")
    schema = dataclasses.make_dataclass(name, [(key, hint, field(default=f.default, default_factory=f.default_factory))
                                               for key, (hint, f) in fields.items()])
    schema.__module__ = __name__  # make_dataclass's module argument is Python 3.12's
    globals()[name] = schema
    return schema


def _value(spec: tuple) -> tuple:
    """A field's type and default value (a default factory's by what it makes)."""
    hint, f = spec
    return hint, f.default if f.default_factory is dataclasses.MISSING else f.default_factory()


#: The composition schema of each plug-in group (the schema conf/<group>/*.yaml put under their keys).
GROUP_SCHEMAS: dict[str, type] = {
    "plant": group_schema("PlantGroup", PLANTS.values()),
    "feedback": group_schema("FeedbackGroup", FEEDBACK_LAWS.values()),
    "learner": group_schema("LearnerGroup", LEARNERS.values(), LearnerPlugin),
    "reference": group_schema("ReferenceGroup", REFERENCES.values()),
}
