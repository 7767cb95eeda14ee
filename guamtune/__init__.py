"""guamtune: tune model predictive controllers for NASA's GUAM Lift+Cruise eVTOL.

The library computes; the ``cli`` package only parses, calls and prints.
"""

import os as _os

# The hot loops work on small matrices (8x8 to 400x130), where a multi-threaded BLAS only adds contention
# (measured: the MPC's model update 1.1 ms single-threaded, 10-46 ms with OpenBLAS on two threads); parallelism
# comes from running flights in separate processes.  Set before numpy is imported; an explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

from importlib.metadata import PackageNotFoundError, version as _version  # noqa: E402

try:
    __version__ = _version("guamtune")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
