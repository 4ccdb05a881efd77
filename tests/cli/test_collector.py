"""The collector while flexilc runs: fewer young collections during a command, none over the heap at its exit."""

import gc
import subprocess
import sys

import pytest

from flexilc.cli.collector import GC_THRESHOLD, fewer_collections


def test_a_command_runs_with_the_higher_threshold_and_leaves_the_old_one_even_when_it_fails():
    before = gc.get_threshold()
    with pytest.raises(RuntimeError), fewer_collections():
        assert gc.get_threshold() == (GC_THRESHOLD, *before[1:])
        raise RuntimeError("a failed command")
    assert gc.get_threshold() == before


@pytest.mark.e2e  # the flexilc command in a child process
def test_the_command_freezes_the_heap_at_exit():
    """The interpreter's last collections skip what a command made: gc.freeze at exit, after the other handlers
    registered before it, in a process that called the command twice (as the tests do)."""
    code = ("import atexit, gc, sys; atexit.register(lambda: print('frozen', gc.get_freeze_count() > 0)); "
            "from flexilc.cli.app import main\n"
            "for _ in range(2):\n"
            "    sys.argv = ['flexilc', 'run', '--help']\n"
            "    try:\n        main()\n    except SystemExit:\n        pass\n"
            "print('frozen', gc.get_freeze_count() > 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[-3:] == ["frozen False", "frozen True", ""]  # not while it runs; at exit
