"""Memory stays flat with the number of trials: trials stream to disk as they finish."""

import subprocess
import sys

import pytest

pytestmark = pytest.mark.e2e  # the peak memory of flexilc in a child process

PEAK = """
import resource, subprocess, sys
res = subprocess.run(["flexilc", "run", *sys.argv[1:]], capture_output=True, text=True)
assert res.returncode == 0, res.stderr
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def peak_kib(*args) -> int:
    res = subprocess.run([sys.executable, "-c", PEAK, *args], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    return int(res.stdout.split()[-1])


@pytest.mark.slow  # CI time: see pyproject's slow marker
def test_peak_memory_of_300_trials_is_within_a_quarter_of_30(tmp_path):
    few = peak_kib("learner=pd_q_first", "trials=30", f"hydra.run.dir={tmp_path / 'a'}")
    many = peak_kib("learner=pd_q_first", "trials=300", f"hydra.run.dir={tmp_path / 'b'}")
    print(f"peak RSS: 30 trials {few / 1024:.0f} MiB, 300 trials {many / 1024:.0f} MiB, ratio {many / few:.3f}")
    assert many <= 1.25 * few
