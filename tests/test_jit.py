"""flexilc.jit.HealingCache: an entry numba cannot load is one warning line, the right result and
an entry the next process loads; on a small function of its own, in child processes with their
own NUMBA_CACHE_DIR."""

import os
import pickle
import subprocess
import sys

import numba
import pytest

pytestmark = pytest.mark.e2e  # child processes, each with its own NUMBA_CACHE_DIR

KERNEL = '''
from flexilc.jit import njit_cached


@njit_cached()
def poly(x):
    return 3.0 * x * x + 1.0
'''
CALL = "import kern; print(kern.poly(2.0), sum(kern.poly.stats.cache_hits.values()))"


def call(folder) -> tuple[str, str]:
    """(stdout, stderr) of a child that calls ``poly(2.0)`` and counts its cache hits."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(folder / "cache"), "PYTHONPATH": str(folder)}
    res = subprocess.run([sys.executable, "-c", CALL], capture_output=True, text=True, timeout=120, env=env)
    assert res.returncode == 0, res.stderr
    return res.stdout.strip(), res.stderr


def foreign_index(folder):
    [index] = folder.rglob("*.nbi")  # numba's version, then another program's pickle
    index.write_bytes(pickle.dumps(numba.__version__) + pickle.dumps({"not": "an index"}))


def truncated_data(folder):
    [data] = folder.rglob("*.nbc")
    data.write_bytes(data.read_bytes()[:50])


@pytest.mark.parametrize("damage", [foreign_index, truncated_data])
def test_a_damaged_entry_is_recompiled_and_rewritten(tmp_path, damage):
    (tmp_path / "kern.py").write_text(KERNEL)
    assert call(tmp_path) == ("13.0 0", "")  # compiled and saved
    damage(tmp_path / "cache")
    out, err = call(tmp_path)
    assert out == "13.0 0"
    [line] = err.splitlines()
    assert line.startswith("flexilc: warning: the numba cache of poly is damaged ("), line
    [index] = (tmp_path / "cache").rglob("*.nbi")
    repaired = index.read_bytes()
    assert call(tmp_path) == ("13.0 1", "")  # loaded, not compiled
    assert index.read_bytes() == repaired


def test_an_entry_compiled_with_other_defaults_is_not_loaded(tmp_path):
    """A cache written before every function released the GIL (flexilc.jit.DEFAULTS = {}) is a miss: the
    function is compiled again, with nogil, saved beside it and loaded from then on."""
    (tmp_path / "kern.py").write_text(KERNEL)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(tmp_path)}
    report = "; print(kern.poly(2.0), sum(kern.poly.stats.cache_hits.values()), kern.poly.targetoptions.get('nogil'))"

    def child(before: str) -> str:
        res = subprocess.run([sys.executable, "-c", before + "import kern" + report], capture_output=True, text=True,
                             timeout=120, env=env)
        assert res.returncode == 0 and res.stderr == "", res.stderr
        return res.stdout.strip()
    old = "import flexilc.jit; flexilc.jit.DEFAULTS.clear(); "
    assert child(old) == "13.0 0 None"
    assert child(old) == "13.0 1 None"  # its own entry loads
    assert child("") == "13.0 0 True"   # not the entry compiled holding the GIL
    assert child("") == "13.0 1 True"
