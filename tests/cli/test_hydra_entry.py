"""flexilc.cli.hydra_entry: the run mode comes from the command line, as Hydra's get_mode would find it."""

from pathlib import Path

import flexilc.conf
import yaml

from flexilc.cli.hydra_entry import _mode_from_the_command_line

ROOT = Path(flexilc.conf.__file__).resolve().parent


def hydra_nodes(path: Path):
    """The mappings of ``path`` that are (part of) the hydra node: a top-level ``hydra:`` key, or the whole file
    of a hydra/ group option."""
    data = yaml.safe_load(path.read_text()) or {}
    if "hydra" in path.relative_to(ROOT).parts[:-1]:
        yield data
    if isinstance(data, dict) and isinstance(data.get("hydra"), dict):
        yield data["hydra"]


def test_no_config_sets_the_hydra_mode():
    """What lets the start-up skip Hydra's get_mode composition: no file of conf/ or experiments/ sets it."""
    files = sorted({*ROOT.rglob("*.yaml"), *(ROOT / "experiment").glob("*.yaml")})  # rglob stays out of the link
    assert len(files) > 20 and any("experiment" in f.parts for f in files)
    nodes = [node for f in files for node in hydra_nodes(f)]
    assert nodes  # conf/config.yaml's hydra node and conf/hydra/launcher/*.yaml are read
    assert all("mode" not in node for node in nodes)


def test_get_mode_is_skipped_unless_an_override_sets_the_mode():
    from hydra._internal.hydra import Hydra

    original = Hydra.get_mode
    with _mode_from_the_command_line(["-m", "seed=1,2"]):
        assert Hydra.get_mode(None, "config", []) is None
    assert Hydra.get_mode is original
    with _mode_from_the_command_line(["hydra.mode=MULTIRUN"]):
        assert Hydra.get_mode is original
