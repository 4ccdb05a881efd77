"""The C allocator keeps what a run frees for the next one (flexilc.allocator), in a child process each: the
setting lasts for the process."""

import subprocess
import sys

import pytest

from flexilc.allocator import _libc

#: A 1.4 MB array (under NumPy's 4 MB huge-page size, so every page faults alone) written five times over, each
#: time fresh after the last was freed; prints the page faults of the five.
REUSE = """
import resource, sys
import numpy as np
from flexilc.allocator import keep_freed_memory
if sys.argv[1] == "keep":
    assert keep_freed_memory()
def written():
    a = np.empty((30, 3001, 2))
    a.fill(1.0)
    del a
written()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(5):
    written()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def faults(mode: str) -> int:
    return int(subprocess.run([sys.executable, "-c", REUSE, mode], capture_output=True, text=True, check=True).stdout)


@pytest.mark.skipif(not hasattr(_libc(), "mallopt"), reason="glibc's mallopt: the C library here is another")
def test_a_freed_array_of_the_same_size_is_reused_instead_of_faulted_in_again():
    fresh, kept = faults("default"), faults("keep")
    assert fresh > 30 * 3001 * 2 * 8 // 4096 // 2  # glibc's own thresholds: mapped afresh each time, faulted in
    assert kept * 20 < fresh
