"""Lumped 3-DOF models of single- and two-stage isolation (Liu et al. 2022, Sec. 3)."""

from .chain import Spring, SpringMassChain
from .isolation import PAPER_CASE, IsolationParameters

__all__ = ["Spring", "SpringMassChain", "IsolationParameters", "PAPER_CASE"]
