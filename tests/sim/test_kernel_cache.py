"""A damaged numba cache (flexilc.jit; the kernels built around a plant and a reference among them) costs
one warning line and a recompile, not every later run: real `flexilc run` processes on a copy of the
kernel cache (NUMBA_CACHE_DIR; the shared cache is only read)."""

import inspect
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from numba.core.caching import _CacheLocator
from numba.core.registry import CPUDispatcher as Dispatcher

from flexilc.io.parquet import read_summary
from flexilc.reference.base import sampler
from flexilc.sim.kernel import trial_kernel
from tests.helpers.experiments import setup_for

pytestmark = pytest.mark.e2e  # flexilc run in child processes, each with its cache

RUN = ("trials=2", "output.rerun=false", "--quiet")


@pytest.fixture(scope="module")
def good_run():
    """max|e_q| per (trial, joint) of the default 2-trial run, in this process; and the dispatchers
    it loaded (or compiled) from this process's cache: the trial kernel, the plant's and the reference's."""
    exp = setup_for("trials=2")
    history = exp.run()
    plant, reference = exp.loop.plant, exp.loop.reference
    return history.max_abs("e_q").ravel(), {"rk4_trial": trial_kernel(plant, reference), "accel": type(plant).accel,
                                             "sample": sampler(type(reference))}


def copy_cache(dispatchers: dict, dest):
    """The cache files of ``dispatchers`` copied to ``dest`` laid out as NUMBA_CACHE_DIR wants them, with
    those of every other compiled function of flexilc's modules loaded here (the feasibility check's, the
    Q-filter's, ...), so the child process loads all it needs and compiles nothing but what a test damages."""
    folders = {}
    for module in [m for name, m in list(sys.modules.items()) if name.startswith("flexilc.")]:
        for value in vars(module).values():
            if isinstance(value, Dispatcher) and value._cache.cache_path:
                folders[value._cache.cache_path] = inspect.getsourcefile(value.py_func)
    for dispatcher in dispatchers.values():
        folders[dispatcher.stats.cache_path] = inspect.getsourcefile(dispatcher.py_func)
    for folder, source in folders.items():
        shutil.copytree(folder, dest / _CacheLocator.get_suitable_cache_subpath(source), dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("*.pyc"))


def flexilc_run(cache, out, debug=False) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "NUMBA_DEBUG_CACHE": "1" if debug else "0"}
    return subprocess.run(["flexilc", "run", *RUN, f"hydra.run.dir={out}"], capture_output=True, text=True,
                          timeout=300, env=env)


def truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])  # as a crash or a full disk mid-write leaves it


def garbage(path):
    path.write_bytes(np.random.default_rng(0).bytes(300))  # not numba's


# a kernel a factory built around the reference's evaluate (flexilc.jit.cached_njit; the trial kernel is one
# too, but recompiling it costs 10 s) and a module's own (njit_cached)
@pytest.mark.parametrize(("kernel", "damage"), [("sample", truncate), ("accel", garbage)])
def test_a_damaged_index_is_one_warning_a_correct_run_and_a_repaired_cache(tmp_path, good_run, kernel, damage):
    expected, dispatchers = good_run
    cache = tmp_path / "cache"
    copy_cache(dispatchers, cache)
    name = dispatchers[kernel].py_func.__qualname__
    [index] = cache.rglob(os.path.basename(dispatchers[kernel]._cache._cache_file._index_path))
    damage(index)

    res = flexilc_run(cache, tmp_path / "damaged")
    assert res.returncode == 0, res.stderr
    [line] = res.stderr.splitlines()
    assert line.startswith(f"flexilc: warning: the numba cache of {name} is damaged (") and str(index) in line, line
    np.testing.assert_array_equal(read_summary(tmp_path / "damaged").sort_values(["trial", "joint"]).max_abs_e_q,
                                  expected)

    repaired = index.read_bytes()
    res = flexilc_run(cache, tmp_path / "next", debug=True)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert f"[cache] index loaded from '{index}'" in res.stdout and "saved" not in res.stdout, res.stdout
    assert index.read_bytes() == repaired
