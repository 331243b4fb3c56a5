"""The glider's single- and two-stage isolation models of Liu et al. (2022), Sec. 3.

Three parts: power system A (driven), battery B and wing C, with structure stiffnesses
``kA, kB, kC`` and isolator stiffnesses ``k1`` (first stage, O-ring) and ``k2`` (second
stage, C-ring). With structure stiffness (Fig. 5, Eq. 9-10) the chains are

======================  ==========================  ====================================
model                   masses                      springs (``ke = k kS / (k + kS)``)
======================  ==========================  ====================================
single stage, elastic   ``mA, mB, mC``              ``k1 + kA`` in series, ``kB``, ``kC``
two stage, elastic      ``mA, mB, mC``              ``k1 + kA``, ``k2 + kB`` in series, ``kC``
single stage, rigid     ``mA``                      ``k1``
two stage, rigid        ``mA, mB``                  ``k1``, ``k2``
======================  ==========================  ====================================

The rigid models are the classical ones of Fig. 6a, a rigid body on isolators on a rigid
foundation. The isolators may carry a loss factor and a viscous damping (the paper is
undamped); the structure is lossless.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .. import _validate as check
from .chain import Spring, SpringMassChain

__all__ = ["IsolationParameters", "PAPER_CASE"]

#: Parameters that may be zero (damping); all others must be > 0.
_DAMPING_FIELDS = frozenset({"eta1", "eta2", "c1", "c2"})


@dataclass(frozen=True)
class IsolationParameters:
    """Masses (kg), stiffnesses (N/m) and isolator damping of the lumped glider.

    Defaults are the paper's case of Sec. 3.2.1.

    Parameters
    ----------
    m_a, m_b, m_c : float
        Masses of power system, battery and wing, kg.
    k_a, k_b, k_c : float
        Structure stiffnesses of power system, battery and wing, N/m.
    k1, k2 : float
        Stiffnesses of the first- and second-stage isolators, N/m.
    eta1, eta2 : float
        Isolator loss factors (complex stiffness ``k (1 + i eta)``).
    c1, c2 : float
        Isolator viscous damping, N s/m.
    """

    m_a: float = 100.0
    m_b: float = 80.0
    m_c: float = 60.0
    k_a: float = 5e8
    k_b: float = 5e8
    k_c: float = 5e8
    k1: float = 1e7
    k2: float = 1e7
    eta1: float = 0.0
    eta2: float = 0.0
    c1: float = 0.0
    c2: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            rule = check.non_negative if f.name in _DAMPING_FIELDS else check.positive
            object.__setattr__(self, f.name, rule(f.name, value))

    def replace(self, **changes: float) -> IsolationParameters:
        """A copy with some parameters changed, e.g. ``PAPER_CASE.replace(k_c=1e8)``."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            allowed = ", ".join(f.name for f in dataclasses.fields(self))
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}: allowed are {allowed}")
        return dataclasses.replace(self, **changes)

    def _isolator(self, stage: int) -> Spring:
        if stage == 1:
            return Spring(self.k1, self.eta1, self.c1)
        return Spring(self.k2, self.eta2, self.c2)

    def single_stage(self, *, structure_stiffness: bool = True) -> SpringMassChain:
        """Single-stage isolation: Eq. (9) with structure stiffness, else Fig. 6a."""
        if not structure_stiffness:
            return SpringMassChain((self.m_a,), ((self._isolator(1),),), "single_stage_rigid")
        return SpringMassChain(
            (self.m_a, self.m_b, self.m_c),
            (
                (self._isolator(1), Spring(self.k_a)),
                (Spring(self.k_b),),
                (Spring(self.k_c),),
            ),
            "single_stage_elastic",
        )

    def two_stage(self, *, structure_stiffness: bool = True) -> SpringMassChain:
        """Two-stage isolation: Eq. (10) with structure stiffness, else Fig. 6a."""
        if not structure_stiffness:
            return SpringMassChain(
                (self.m_a, self.m_b),
                ((self._isolator(1),), (self._isolator(2),)),
                "two_stage_rigid",
            )
        return SpringMassChain(
            (self.m_a, self.m_b, self.m_c),
            (
                (self._isolator(1), Spring(self.k_a)),
                (self._isolator(2), Spring(self.k_b)),
                (Spring(self.k_c),),
            ),
            "two_stage_elastic",
        )


#: The paper's case: m = 100, 80, 60 kg; kA = kB = kC = 5e8 N/m; k1 = k2 = 1e7 N/m.
PAPER_CASE = IsolationParameters()
