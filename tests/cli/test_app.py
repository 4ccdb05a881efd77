"""`flexilc --help` and `flexilc run --help` as a terminal shows them: paragraphs rewrapped to the width
(COLUMNS), never broken mid-sentence where a docstring's source line ended, no line past the width."""

import os
import re
import subprocess

import pytest

pytestmark = pytest.mark.e2e  # the help of the console script in a child process


def help_text(*args, columns):
    res = subprocess.run(["flexilc", *args], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, COLUMNS=str(columns), NO_COLOR="1", TERM="dumb"))
    assert res.returncode == 0, res.stderr
    return res.stdout


@pytest.mark.parametrize("columns", [80, 120])
def test_the_command_list_is_wrapped_by_width_alone(columns):
    lines = help_text("--help", columns=columns).splitlines()
    assert max(len(line) for line in lines) <= columns
    start = next(i for i, line in enumerate(lines) if "Commands" in line)
    panel = [line.strip("│").rstrip() for line in lines[start + 1:] if line.startswith("│")]
    column = re.search(r"^ run +", panel[0]).end()  # where each command's text starts
    width = columns - 3 - column  # inside the borders and the one-space padding (column counts one)
    entries = 0
    for line, following in zip(panel, panel[1:], strict=False):
        if following[:column].strip():  # the next line starts another command
            entries += 1
            continue
        # a continuation line: the wrap was forced by the width, not by a line end in the source
        assert len(line) - column + 1 + len(following[column:].split()[0]) > width, (line, following)
    assert entries >= 8


@pytest.mark.parametrize("columns", [80, 120])
def test_hydras_help_keeps_to_the_width_with_every_preset_listed(columns):
    text = help_text("run", "--help", columns=columns)
    assert max(len(line) for line in text.splitlines()) <= columns
    groups = text.split("== Configuration groups ==")[1].split("== Config ==")[0]
    presets = re.search(r"experiment: (.*?)\nfeedback:", groups, re.S).group(1)
    names = [name.strip() for name in presets.split(",")]
    assert "sec6_1_nominal_pd_q_first" in names and "urdf_ur5" in names and all(" " not in n for n in names)
