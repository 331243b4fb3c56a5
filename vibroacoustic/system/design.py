r"""A structure's operator with some parts' stiffness in terms of their own: designs by
their moduli without re-assembly.

:meth:`StructuralModel.operator <vibroacoustic.system.structure.StructuralModel.operator>`
sums every constant-material part's stiffness into one matrix, so another modulus of one
ring is another matrix. :meth:`StructuralModel.design_operator
<vibroacoustic.system.structure.StructuralModel.design_operator>` keeps each *designable*
part apart: its displacement stiffness ``mu K_mu (+ lambda K_lambda)`` as one term, and, for a
mixed (u-p) part, its pressure block ``-M_p / lambda`` as another, each with the coefficient
of its material (``1``, or ``g(omega)`` and ``1 / g(omega)`` of a viscoelastic one).

Multiplying a part's complex Young's modulus by a factor ``s`` (another hardness, another
loss factor: ``s = E_2 (1 + i eta_2) / (E_1 (1 + i eta_1))``, Poisson's ratio and the
viscoelastic model's shape kept) multiplies ``mu`` and ``lambda`` by ``s``, so

.. math::

    A(\omega; s) = A_{rest}(\omega) + s\, c_K(\omega) K_r + s^{-1} c_P(\omega) P_r ,

the same matrices for every design and only the term scales changing
(:meth:`DesignOperator.term_scales`): what a parametric reduced model over designs needs.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .affine import AffineOperator

__all__ = ["DesignOperator"]


@dataclass(frozen=True)
class DesignOperator:
    """``A(omega)`` of a reference design, with each designable part's terms indexed.

    Attributes
    ----------
    operator : AffineOperator
        ``A(omega)`` at the reference materials (every factor 1).
    modulus_terms : dict
        Designable part to the index of its displacement-stiffness term (scales as ``s``).
    pressure_terms : dict
        Designable mixed part to the index of its pressure term (scales as ``1 / s``).
    """

    operator: AffineOperator
    modulus_terms: Mapping[str, int]
    pressure_terms: Mapping[str, int]

    def term_scales(self, factors: Mapping[str, complex]) -> np.ndarray:
        """The multiplier of every term for modulus ``factors`` (part -> ``s``, complex,
        nonzero; parts not named keep 1), shape ``(terms,)``.

        Raises
        ------
        ValueError
            For a part that is not designable, or a factor that is zero or not a number.
        """
        scales = np.ones(len(self.operator.matrices), dtype=complex)
        for name, factor in factors.items():
            if name not in self.modulus_terms:
                raise ValueError(f"factors[{name!r}] is not allowed: the designable parts are "
                                 f"{sorted(self.modulus_terms)}")
            if (isinstance(factor, bool) or not isinstance(factor, numbers.Number)
                    or not np.isfinite(complex(factor)) or complex(factor) == 0):
                raise ValueError(f"factors[{name!r}]={factor!r} is not allowed: must be a "
                                 "finite nonzero number (the modulus ratio)")
            s = complex(factor)
            scales[self.modulus_terms[name]] *= s
            if name in self.pressure_terms:
                scales[self.pressure_terms[name]] /= s
        return scales

    def term_exponents(self, parts: Sequence[str]) -> np.ndarray:
        """The exponent of each part's modulus factor in each term's scale, shape
        ``(len(parts), terms)``: 1 on its stiffness term, -1 on its pressure term (the
        ``term_exponents`` of :func:`~vibroacoustic.solve.reduced.design_sweep`)."""
        exponents = np.zeros((len(parts), len(self.operator.matrices)))
        for j, name in enumerate(parts):
            if name not in self.modulus_terms:
                raise ValueError(f"parts[{j}]={name!r} is not allowed: the designable parts "
                                 f"are {sorted(self.modulus_terms)}")
            exponents[j, self.modulus_terms[name]] = 1.0
            if name in self.pressure_terms:
                exponents[j, self.pressure_terms[name]] = -1.0
        return exponents

    def at(self, factors: Mapping[str, complex]) -> AffineOperator:
        """``A(omega; s)``: the operator of the design with modulus ``factors``."""
        return self.operator.with_term_scales(self.term_scales(factors))
