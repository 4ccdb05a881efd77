"""A sweep's jobs in this process, as Hydra's ``run_job`` runs them, without its per-job copies and dumps.

Hydra's :func:`hydra.core.utils.run_job` takes a job's whole config and, before the task starts, sets
:class:`~hydra.core.hydra_config.HydraConfig` twice (a copy of the ``hydra`` node each time), deep-copies
the config for the task and the ``hydra`` node for the job's return, and dumps three YAML files into
``.hydra/``: about 0.1 s a job, more than a 30-trial flexilc run costs. The jobs of a sweep that share
their config-group choices differ only in a few values, so here each set of choices keeps its configs
(:class:`ChoiceSet`: the job config with its ``hydra`` node, the task's config without it, the ``hydra``
node that ``HydraConfig`` holds) and each job changes them in place; the YAML of an entry the job did not
change is the text dumped when the choices were composed (:class:`YamlSnapshot`). What :class:`JobRunner`
writes and sets is what ``run_job`` writes and sets, byte for byte (tests/sweep/test_launcher_job.py).
"""

from __future__ import annotations

import copy
import os
import pickle
from enum import Enum
from pathlib import Path

import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.types import Override
from hydra.core.utils import JobReturn, JobRuntime, JobStatus, _flush_loggers, configure_log, env_override
from hydra.types import HydraContext, TaskFunction
from omegaconf import Container, DictConfig, OmegaConf, open_dict, read_write
from omegaconf._utils import get_omega_conf_dumper

# The sweeper's classes by their module: Hydra's plugin scan executes a plugin module again (this one it
# skips, by its leading underscore), and what is pickled for a worker must be of the module's current class.
from hydra_plugins.flexilc_sweeper import flexilc_sweeper

#: The most experiments a process keeps built from its check of jobs until they run (a few kB each).
KEEP = 4096

#: What differs in the ``hydra`` node between the jobs of one set of choices: the job's overrides, folder
#: name and number, its output directory.
JOB_KEYS = ("hydra.overrides.task", "hydra.job.override_dirname", "hydra.job.id", "hydra.job.num",
            "hydra.runtime.output_dir")


def _dump(container: dict) -> str:
    """YAML of a plain ``container`` as :meth:`OmegaConf.to_yaml` writes a config's."""
    return yaml.dump(container, default_flow_style=False, allow_unicode=True, sort_keys=False,
                     Dumper=get_omega_conf_dumper())


def _plain(node):
    """A config node as :meth:`OmegaConf.to_container` (``resolve=False, enum_to_str=True``) gives it."""
    if isinstance(node, Container):
        return OmegaConf.to_container(node, resolve=False, enum_to_str=True)
    value = node._value()
    return value.name if isinstance(value, Enum) else value


def _by_first_key(paths) -> dict[str, list[str]]:
    """Dotted ``paths`` by their first key: ``{"a": ["b.c", ""]}`` for ``a.b.c`` and ``a``."""
    out: dict[str, list[str]] = {}
    for key, _, rest in (p.partition(".") for p in paths):
        out.setdefault(key, []).append(rest)
    return out


class _Entries:
    """The YAML text of each entry of the mapping ``node`` at ``path`` within the dumped config; the entries
    on the dotted ``split`` paths are themselves :class:`_Entries`, where their entries make up their text."""

    def __init__(self, node: DictConfig, split, path: tuple[str, ...]):
        self.node, self.path = node, path
        self.line = f"{'  ' * (len(path) - 1)}{path[-1]}:\n" if path else ""  # the line that opens it
        self.parts = {key: self._entry(key) for key in node}
        self.subs: dict[str, _Entries] = {}
        for key, rests in _by_first_key(split).items():
            child = node._get_node(key)
            if all(rests) and isinstance(child, DictConfig) and len(child):
                sub = _Entries(child, rests, path + (key,))
                if self.parts[key] == sub.line + "".join(sub.parts.values()):
                    self.subs[key] = sub

    def _entry(self, key: str) -> str:
        doc = {key: _plain(self.node._get_node(key))}
        for outer in reversed(self.path):
            doc = {outer: doc}
        return _dump(doc).split("\n", len(self.path))[-1]

    def text(self, changed) -> str | None:
        """The text with the entries on the dotted ``changed`` paths dumped again (None: it cannot be
        told from its entries)."""
        parts = dict(self.parts)
        for key, rests in _by_first_key(changed).items():
            if key not in parts:
                return None
            sub = self.subs.get(key)
            text = sub.text(rests) if sub is not None and all(rests) else None
            parts[key] = self._entry(key) if text is None else sub.line + text
            if parts[key].endswith("\n...\n"):  # an entry that ends its own document
                return None
        return "".join(parts.values())


class YamlSnapshot:
    """``OmegaConf.to_yaml(node)`` of a config that jobs change in place, dumped again only where a job changed it.

    A block mapping's YAML is its entries' texts one after the other, so the text of each entry is kept
    as dumped from the values given, and :meth:`text` dumps again only the entries a job changed; an
    entry on one of the dotted ``split`` paths (``hydra.job.num``) is kept entry by entry itself, so that
    only the changed leaf is dumped again. Where the entries' texts do not make up the whole (checked on
    the values given, at every level), the whole is dumped (the config, or the entry that does not split).
    """

    def __init__(self, node: DictConfig, split=()):
        self.node = node
        self._entries: _Entries | None = _Entries(node, split, ())
        if "".join(self._entries.parts.values()) != OmegaConf.to_yaml(node):
            self._entries = None

    def text(self, changed) -> str:
        """The YAML of the config as it is now, where only the entries on the dotted ``changed`` paths
        may differ from the values it was made with."""
        text = None if self._entries is None else self._entries.text(changed)
        return OmegaConf.to_yaml(self.node) if text is None else text


class ChoiceSet:
    """The configs of the jobs that share one set of config-group choices, changed in place job by job.

    ``composed`` is the job config of those choices (``hydra`` node included). Kept with it: the task's
    copy without the ``hydra`` node, each job's values applied to both (the sweeper's
    :class:`~hydra_plugins.flexilc_sweeper.flexilc_sweeper.JobConfigs`); the ``hydra`` node as
    :meth:`HydraConfig.set_config` holds it (a copy whose parent is the job config, so that its
    interpolations resolve against the job's values); the YAML of the task config and of that node.
    """

    def __init__(self, composed: DictConfig):
        task = copy.deepcopy(composed)
        with open_dict(task):
            del task["hydra"]
        OmegaConf.set_readonly(composed.hydra, True)  # as HydraConfig.set_config leaves it
        self.view = OmegaConf.masked_copy(composed, "hydra")
        self.view.hydra._set_parent(composed)
        self.config, self.task = flexilc_sweeper.JobConfigs(composed), flexilc_sweeper.JobConfigs(task)
        self.config_yaml, self.hydra_yaml = YamlSnapshot(task), YamlSnapshot(self.view, split=JOB_KEYS)
        self.dirname = composed.hydra.job.config.override_dirname
        self._sweep_dir: str | None = None

    @property
    def sweep_dir(self) -> str:
        """``hydra.sweep.dir`` of these choices, resolved as a job's run reads it."""
        if self._sweep_dir is None:
            instance = HydraConfig.instance()
            orig_hydra_cfg, instance.cfg = instance.cfg, self.view
            try:
                self._sweep_dir = str(self.view.hydra.sweep.dir)
            finally:
                instance.cfg = orig_hydra_cfg
        return self._sweep_dir

    def job(self, idx: int, values: list[Override], app: list[Override]) -> tuple[DictConfig, DictConfig]:
        """Job ``idx``'s config and its task's config: its plain ``values`` applied, and its ``hydra``
        node as composing ``app`` (its overrides but the ``hydra.*`` ones) sets it (ConfigLoaderImpl)."""
        cfg, task = self.config.job(values), self.task.job(values)
        dirname = _overrides_dirname(app, self.dirname)
        for node in (cfg.hydra, self.view.hydra):
            with read_write(node), open_dict(node):
                node.overrides.task = [o.input_line for o in app]
                node.job.override_dirname = dirname
                node.job.id = idx
                node.job.num = idx
        return cfg, task

    def set_output_dir(self, output_dir: str) -> None:
        """``hydra.runtime.output_dir`` of the job, as run_job sets it."""
        for node in (self.config.cfg.hydra, self.view.hydra):
            with read_write(node.runtime), open_dict(node.runtime):
                node.runtime.output_dir = os.path.abspath(output_dir)


def _overrides_dirname(overrides: list[Override], dirname) -> str:
    """Hydra's ``hydra.job.override_dirname`` of ``overrides`` with the ``override_dirname`` settings ``dirname``."""
    from hydra._internal.config_loader_impl import get_overrides_dirname

    return get_overrides_dirname(overrides=overrides, kv_sep=dirname.kv_sep, item_sep=dirname.item_sep,
                                 exclude_keys=dirname.exclude_keys)


class JobRunner:
    """The jobs of one sweep (its master ``config``), run in this process as Hydra's ``run_job`` runs them.

    One :class:`ChoiceSet` per distinct set of choices, composed on its first job. The returned
    :class:`JobReturn` holds the job's overrides, status, return value (or exception), task name and
    working directory; its ``cfg`` and ``hydra_cfg`` are None (they are the next job's config objects;
    the job's ``.hydra/`` holds them), which spares a copy of each per job.
    """

    def __init__(self, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig):
        self.hydra_context, self.task_function = hydra_context, task_function
        self.composer = flexilc_sweeper.JobComposer(hydra_context.config_loader, config)
        self._sets: dict[tuple, ChoiceSet] = {}
        self._pickled: dict[tuple, bytes] = {}  # sets composed elsewhere, unpickled when a job first needs one
        self._checks: dict = {}  # what flexilc's check of a job computes once (check_job's cache)

    def choice_set(self, choices: tuple[str, ...]) -> ChoiceSet:
        """The :class:`ChoiceSet` of ``choices``, composed on first use."""
        if choices not in self._sets:
            pickled = self._pickled.pop(choices, None)
            self._sets[choices] = ChoiceSet(self.composer.compose(choices)) if pickled is None else pickle.loads(pickled)
        return self._sets[choices]

    def add(self, sets: dict[tuple, bytes]) -> None:
        """Take the ``sets`` (choices: pickled :class:`ChoiceSet`) the launching process composed for this sweep;
        each is unpickled when a job first needs it (about 30 ms a set, so a worker spends it on its own jobs' sets)."""
        self._pickled.update(sets)

    def _job(self, idx: int, overrides: list[str]) -> tuple[ChoiceSet, DictConfig, DictConfig, list[Override]]:
        parsed, choices, values = self.composer.split(overrides)
        cs = self.choice_set(choices)
        cfg, task = cs.job(idx, values, [o for o in parsed if not o.is_hydra_override()])
        return cs, cfg, task, values

    def check(self, idx: int, overrides: list[str]) -> tuple[bool, dict[str, float]]:
        """flexilc's check of job ``idx``, raising its ConfigError: the job's experiment built and kept for
        its run in this process (:func:`flexilc.cli.run_job.build_job`; True), or beyond :data:`KEEP` kept
        jobs, :func:`flexilc.cli.run_job.check_job` (False); with the job's outputs' sizes ({file name: bytes}).
        Only the task's config is made (its run makes the job's ``hydra`` node); the sweep directory is that
        of the job's choices."""
        from flexilc.cli.run_job import build_job, check_job, sweep_jobs

        _, choices, values = self.composer.split(overrides)
        cs = self.choice_set(choices)
        task = cs.task.job(values)
        if len(sweep_jobs(cs.sweep_dir).built) >= KEEP:
            return False, check_job(task, self._checks)
        return True, build_job(task, cs.sweep_dir, idx)

    def run(self, idx: int, overrides: list[str]) -> JobReturn:
        """Run job ``idx`` with ``overrides``: what :func:`hydra.core.utils.run_job` does for the basic
        launcher's job (``hydra.sweep.dir``/``hydra.sweep.subdir``), from the job's :class:`ChoiceSet`."""
        from hydra import version

        cs, cfg, task_cfg, values = self._job(idx, overrides)
        callbacks = self.hydra_context.callbacks
        instance = HydraConfig.instance()
        old_cwd, orig_hydra_cfg, chdir = os.getcwd(), instance.cfg, None
        instance.cfg = cs.view
        try:
            output_dir = os.path.join(str(OmegaConf.select(cfg, "hydra.sweep.dir")),
                                      str(OmegaConf.select(cfg, "hydra.sweep.subdir")))
            cs.set_output_dir(output_dir)
            ret = JobReturn(overrides=OmegaConf.to_container(cfg.hydra.overrides.task), cfg=task_cfg,
                            hydra_cfg=cs.view)
            Path(output_dir).mkdir(parents=True, exist_ok=True)
            chdir = cs.view.hydra.job.chdir
            if chdir is None:
                chdir = not version.base_at_least("1.2")  # run_job's default, without its deprecation warning
            if chdir:
                os.chdir(output_dir)
            ret.working_dir = output_dir if chdir else os.getcwd()
            configure_log(cfg.hydra.job_logging, cfg.hydra.verbose)
            if cfg.hydra.output_subdir is not None:
                snapshot = Path(cfg.hydra.runtime.output_dir) / Path(cfg.hydra.output_subdir)
                snapshot.mkdir(parents=True, exist_ok=True)
                texts = {"config.yaml": cs.config_yaml.text(o.key_or_group for o in values),
                         "hydra.yaml": cs.hydra_yaml.text(JOB_KEYS),
                         "overrides.yaml": OmegaConf.to_yaml(cfg.hydra.overrides.task)}
                for name, text in texts.items():
                    with open(snapshot / name, "w", encoding="utf-8") as file:
                        file.write(text)
            with env_override(cs.view.hydra.job.env_set):
                callbacks.on_job_start(config=cfg, task_function=self.task_function)
                try:
                    ret.return_value = self.task_function(task_cfg)
                    ret.status = JobStatus.COMPLETED
                except Exception as e:
                    ret.return_value = e
                    ret.status = JobStatus.FAILED
            ret.task_name = JobRuntime.instance().get("name")
            _flush_loggers()
            callbacks.on_job_end(config=cfg, job_return=ret)
            ret.cfg = ret.hydra_cfg = None
            return ret
        finally:
            instance.cfg = orig_hydra_cfg
            if chdir:
                os.chdir(old_cwd)
