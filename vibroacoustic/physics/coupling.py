r"""Wet-surface coupling of structure displacement ``u`` and fluid pressure ``p`` (Eq. 21).

On the wet surface ``Gamma`` with normal ``n`` from the structure into the fluid:

* the fluid pushes on the structure with the traction ``-p n``; moved to the left-hand
  side of the structural equation this is ``+K_as p`` with

  .. math:: (K_{as})_{ij} = \int_\Gamma N^p_j\, (n\cdot N^u_i)\, dS
            \quad\text{(structure rows, pressure columns)};

* the normal acceleration of the wall drives the fluid: ``d_{n_f} p = -rho a.n_f =
  rho (u'' . n)`` on the fluid side (``n_f = -n``), which in the density-scaled Helmholtz
  form of :mod:`vibroacoustic.physics.acoustics` reads ``... - rho \int u''.n q dS = 0``,
  the block ``M_as u''`` with

  .. math:: M_{as} = -\rho\, K_{as}^T .

Under ``exp(+i omega t)`` the blocks enter ``A(omega)`` as ``K_as`` (coefficient 1) and
``M_as`` (coefficient ``-omega^2``). The system is unsymmetric; it is solved as it is.
"""

from __future__ import annotations

import numpy as np
from skfem import BilinearForm, LinearForm
from skfem.helpers import dot

__all__ = ["wet_surface_coupling_form", "pressure_traction_form"]


@BilinearForm
def wet_surface_coupling_form(p, v, w):
    """``int_Gamma p (n . v) dS``: trial pressure (scalar), test displacement (vector).
    Assemble as ``form.assemble(pressure_facet_basis, displacement_facet_basis)``."""
    return p * dot(w.n, v)


@LinearForm(dtype=np.complex128)
def pressure_traction_form(v, w):
    """``-int p (n . v) dS`` with ``w.pressure`` the applied pressure and ``n`` the
    outward normal of the structure: a pressure load on a structural surface."""
    return -w.pressure * dot(w.n, v)
