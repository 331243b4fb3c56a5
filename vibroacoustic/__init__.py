"""vibroacoustic: vibration and underwater noise of autonomous underwater gliders.

Layers, each importing only those before it: ``conventions`` and ``materials``;
``lumped`` (the 3-DOF isolation models); ``solve`` (direct sparse solvers); later ``mesh``,
``physics``, ``system`` and ``post``. Nothing happens at import time.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("vibroacoustic")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
