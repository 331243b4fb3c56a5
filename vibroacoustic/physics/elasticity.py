r"""Weak forms of linear elastodynamics, split so that materials enter as scalars.

For an isotropic solid with Lamé parameters ``lambda`` and ``mu`` the stiffness form is

.. math::

    a(u, v) = \lambda \int (\nabla\cdot u)(\nabla\cdot v)\,dV
            + \mu \int 2\,\varepsilon(u):\varepsilon(v)\,dV
            = \lambda\, a_\lambda(u, v) + \mu\, a_\mu(u, v),

and the consistent mass form is ``m(u, v) = rho \int u . v dV``. Assembling
``a_lambda``, ``a_mu`` and the unit-density mass per subdomain once lets every material
(Young's modulus, Poisson ratio, loss factor, density) change as a scalar factor, with no
re-assembly: the rubber-hardness and loss-factor sweeps rely on it.

Nearly incompressible rubber (``nu = 0.49``, ``lambda / mu ~ 50``) in thin bonded layers
locks in pure displacement form: the bulk term then dominates, and P2 needs many elements
through the thickness. The mixed (Taylor-Hood P2/P1) form introduces the pressure-like
field ``p = lambda div u``:

.. math::

    \mu\, a_\mu(u, v) + \int p\, \nabla\cdot v\, dV = f(v),\qquad
    \int q\, \nabla\cdot u\, dV - \frac{1}{\lambda} \int p\, q\, dV = 0,

which is inf-sup stable and locking-free for any ``nu < 0.5``, and again affine in the
material scalars ``mu`` and ``1 / lambda``. Under
``exp(+i omega t)`` the harmonic operator is ``K - omega^2 M`` with ``K`` complex where
the moduli are (``E (1 + i eta)``).
"""

from __future__ import annotations

import numpy as np
from skfem import BilinearForm, LinearForm
from skfem.helpers import ddot, div, dot, sym_grad

__all__ = [
    "divergence_form",
    "shear_form",
    "mass_form",
    "surface_traction",
    "body_force",
    "pressure_divergence_form",
    "pressure_mass_form",
]


@BilinearForm
def divergence_form(u, v, w):
    """``a_lambda(u, v) = int div u div v dV`` (multiplies ``lambda``)."""
    return div(u) * div(v)


@BilinearForm
def shear_form(u, v, w):
    """``a_mu(u, v) = int 2 eps(u) : eps(v) dV`` (multiplies ``mu``)."""
    return 2.0 * ddot(sym_grad(u), sym_grad(v))


@BilinearForm
def mass_form(u, v, w):
    """``int u . v dV`` (multiplies the density ``rho``)."""
    return dot(u, v)


@BilinearForm
def pressure_divergence_form(u, q, w):
    """``b(u, q) = int q div u dV``: trial P2 displacement, test P1 pressure."""
    return q * div(u)


@BilinearForm
def pressure_mass_form(p, q, w):
    """``int p q dV`` on the pressure space (multiplies ``-1 / lambda``)."""
    return p * q


def _constant_vector_load(vector: np.ndarray) -> LinearForm:
    """``int f . v`` for a constant vector ``f``, on whatever basis it is assembled."""
    f = np.asarray(vector, dtype=float).reshape(3)

    @LinearForm
    def form(v, w):
        return f[0] * v[0] + f[1] * v[1] + f[2] * v[2]

    return form


def surface_traction(traction: np.ndarray) -> LinearForm:
    """``int t . v dS`` for a constant traction vector ``t`` (Pa), on a facet basis."""
    return _constant_vector_load(traction)


def body_force(force_density: np.ndarray) -> LinearForm:
    """``int b . v dV`` for a constant body force density ``b`` (N/m^3)."""
    return _constant_vector_load(force_density)
