"""Lumped 3-DOF models of single- and two-stage isolation (Liu et al. 2022, Sec. 3).

``chain`` and ``isolation``: the paper's grounded chains. ``glider``: the free chain of
the finite-element glider's parts (masses from its CAD solids, ring stiffness from the
ring study), the lumped prediction beside the glider studies.
"""

from .chain import Spring, SpringMassChain
from .glider import FreeGliderChain, LumpedGlider, lumped_glider, lumped_masses
from .isolation import PAPER_CASE, IsolationParameters

__all__ = [
    "Spring",
    "SpringMassChain",
    "IsolationParameters",
    "PAPER_CASE",
    "FreeGliderChain",
    "LumpedGlider",
    "lumped_glider",
    "lumped_masses",
]
