"""guamtune: tune model predictive controllers for NASA's GUAM Lift+Cruise eVTOL.

The library computes; the ``cli`` package only parses, calls and prints.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("guamtune")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
