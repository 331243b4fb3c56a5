"""The lumped 3-DOF prediction beside the finite-element glider (Figs. 15 and 17).

The model is :mod:`vibroacoustic.lumped.glider`; this module only gives the glider studies
its names.
"""

from vibroacoustic.lumped.glider import (
    RING_DIRECTION,
    STATIC_HZ,
    FreeGliderChain,
    LumpedGlider,
    lumped_glider,
)

__all__ = ["STATIC_HZ", "RING_DIRECTION", "FreeGliderChain", "LumpedGlider", "lumped_glider"]
