"""flexilc.config.options: one structured config per shipped option, the tables and group schemas built
from them, and the shipped YAMLs composed on those schemas."""

import dataclasses
import inspect
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from flexilc.config import options
from flexilc.config.build import resolve
from flexilc.config.compose import CONFIG_DIR, compose_config

TABLES = {"plant": options.PLANTS, "feedback": options.FEEDBACK_LAWS, "learner": options.LEARNERS,
          "reference": options.REFERENCES}
#: Each group's options, with what the build passes besides their keys
OPTIONS = [(o, ()) for o in options.PLANTS.values()] + [(o, ("n", "T")) for o in options.REFERENCES.values()] + [
    (o, ("n", "plant", "q_start")) for o in options.FEEDBACK_LAWS.values()] + [(o, ("model",)) for o in options.LEARNERS.values()]


@pytest.mark.parametrize("option,context", OPTIONS, ids=[o.__name__ for o, _ in OPTIONS])
def test_an_options_keys_are_its_targets_parameters(option, context):
    """Each key of a shipped option is a parameter of what it builds, and each parameter a key (by name: the
    build passes them as keywords)."""
    params = [k for k in inspect.signature(resolve(option.target, option.__name__)).parameters if k not in context]
    assert sorted(option.keys()) == sorted(params) and len(set(option.keys())) == len(params)


@pytest.mark.parametrize("group", TABLES)
def test_the_tables_hold_the_options_the_yamls_choose(group):
    """Each table is built from the option classes, by the value of the name key in each; every shipped
    YAML of the group chooses one of them (or leaves the default, the first)."""
    table = TABLES[group]
    select = next(iter(table.values())).select
    assert all(cls.option_name() == name and issubclass(cls, options.Option) for name, cls in table.items())
    chosen = {yaml.safe_load(p.read_text()).get(select, next(iter(table))) for p in (Path(CONFIG_DIR) / group).glob("*.yaml")}
    assert chosen <= set(table) and len(chosen) >= 2


@pytest.mark.parametrize("group", ["plant", "feedback", "learner", "reference"])
def test_every_shipped_yaml_composes_on_its_group_schema(group):
    """Each YAML's defaults list puts the group schema under it: its node is typed, with every shipped
    option's keys (so a key of another option reaches the builder, not a composition error)."""
    schema = options.GROUP_SCHEMAS[group]
    for path in sorted((Path(CONFIG_DIR) / group).glob("*.yaml")):
        node = compose_config([f"{group}={path.stem}"])[group]
        assert OmegaConf.get_type(node) is schema, path.name
        assert list(node) == [f.name for f in dataclasses.fields(schema)]


def test_a_group_schema_holds_every_options_keys_once():
    learner = [f.name for f in dataclasses.fields(options.GROUP_SCHEMAS["learner"])]
    assert learner[:2] == ["name", "kind"] and learner[-2:] == ["_target_", "params"]
    for cls in options.LEARNERS.values():
        assert set(cls.keys()) <= set(learner)
    assert len(learner) == len(set(learner))
    assert options.GROUP_SCHEMAS["plant"]().model == "two_link"  # the name key's default: the first option's


def test_options_that_disagree_on_a_shared_key_are_refused():
    class Group(options.Option):  # not a shipped group: its options join no table
        select = "model"

    @dataclass
    class A(Group):
        model: str = "a"
        K: float = 1.0

    @dataclass
    class B(Group):
        model: str = "b"
        K: float = 2.0

    with pytest.raises(TypeError, match="B.K differs from the same key of another plant option"):
        options.group_schema("plant", [A, B])
    assert [f.name for f in dataclasses.fields(options.group_schema("plant", [A]))] == ["model", "K"]
