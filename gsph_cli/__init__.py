"""gsph: Godunov SPH (Connolly & Iannucci) for shocks and impact in fluids and solids."""

import functools
import os

# Numba's threading layer here is GNU OpenMP. Its default keeps idle threads spinning for
# about 3 ms at every barrier: when another process holds a core, the spinning thread
# starves the one that has work, and each of the dozen parallel regions of a step waits a
# scheduler slice (2 threads measured 14x slower than 1). Fully passive waiting costs a
# wake-up per region instead, measured at 70 us on this 2-vCPU VM (the idle vCPU is put to
# sleep), 10-15% of a 77k-particle step. A short spin (30,000 iterations, ~0.3 ms by
# libgomp's own estimate) bridges the Python between two regions of a step: measured 59-61
# ms a step against 66-76 ms passive, and with a busy process on the other core no slower
# than passive within noise (111-123 ms either way). libgomp reads both when Numba starts
# its threads, so they are set here, before any module of the package imports Numba.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("GOMP_SPINCOUNT", "30000")
# NumPy's OpenBLAS starts a thread per core at its first threaded call, and those threads
# busy-wait between calls, taking the cores from Numba's: one np.dot per step in the run
# loop made a 2-thread impact run 2-3x slower (5.4 s -> 11-17 s for 465 steps). The
# package's numerics do not use BLAS; the loop calls none, and this keeps any from
# spawning threads (read when NumPy loads, so only if gsph is imported first).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# Numba's cache stamps a compiled function with its own file only; this stamps the package's
# functions with every module of the package they import (jit_cache), before any is compiled.
from gsph_cli.jit_cache import install as _install_jit_cache
from gsph_cli.jit_cache import package_digest as _package_digest

_ROOT = os.path.dirname(os.path.abspath(__file__))
_install_jit_cache(_ROOT)

__version__ = "0.1.0"


@functools.cache
def source_id() -> str:
    """The hash of the package's Python sources, recorded with each run beside __version__
    (which every revision of the code shares): which code made a run's files."""
    return _package_digest(_ROOT)
