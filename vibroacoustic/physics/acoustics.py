r"""Weak forms of time-harmonic acoustics: Helmholtz, a spherical PML, Bayliss-Turkel ABCs.

Time convention ``exp(+i omega t)``; outgoing waves ``exp(-i k r) / r``. In the fluid the
pressure amplitude obeys ``Delta p + k^2 p = 0``. Multiplied by the density ``rho`` (so the
coupling block of Eq. (21) carries ``rho``, see :mod:`vibroacoustic.physics.coupling`), the
weak form on the fluid ``Omega`` with outward normal ``n_f`` is

.. math::

    \int_\Omega \nabla p\cdot\nabla q\,dV - \frac{\omega^2}{c^2}\int_\Omega p\,q\,dV
    = \oint_{\partial\Omega} \partial_{n_f} p\; q\,dS .

Boundaries:

* rigid wall: ``d p / d n = 0``, nothing to assemble;
* prescribed normal velocity ``v_n`` along ``n_s = -n_f`` (from the structure into the
  fluid): momentum ``rho i omega v = -grad p`` gives ``d_{n_f} p = i omega rho v_n``, a
  load ``i omega rho \int v_n q dS`` (:data:`boundary_source_form` times ``rho``);
* Bayliss-Turkel absorbing boundary on a sphere of radius ``R`` (Bayliss, Gunzburger &
  Turkel, SIAM J. Appl. Math. 42 (1982) 430). Its second-order operator
  ``(d_r + ik + 3/r)(d_r + ik + 1/r) p = 0``, with ``d_r^2 p`` eliminated through the
  Helmholtz equation, is ``d_r p = -(ik + 1/R) p + Delta_S p / (2R (1 + ikR))``
  (``Delta_S``: Laplace-Beltrami on the unit sphere, ``= R^2 Delta_Gamma``), i.e. the
  boundary terms

  .. math::

      i\omega \frac{1}{c}\oint p q\,dS + \frac{1}{R}\oint p q\,dS
      + \frac{R}{2(1 + i\omega R/c)} \oint \nabla_\Gamma p\cdot\nabla_\Gamma q\,dS .

  First order keeps the first two; the plane-wave condition (order 0, ``d_n p = -ik p``)
  keeps only the first, exact for a plane wave leaving along the normal. BGT1 annihilates the ``1/r`` term of the multipole
  expansion (exact for a monopole), BGT2 also the ``1/r^2`` term (exact for the dipole
  too), see :func:`bayliss_turkel_residual`.

Spherical PML (complex radial stretch; Collino & Monk, SIAM J. Sci. Comput. 19 (1998) 2061)
for ``r > R``, centre ``x_0``: ``r~ = r + \int_R^r (s - 1) dr'``, with

.. math::

    s(r) = 1 - i\frac{\sigma(r)}{\omega},\qquad
    \tilde s(r) = \frac{\tilde r}{r} = 1 - i\frac{\tau(r)}{\omega},\qquad
    \tau(r) = \frac{1}{r}\int_R^r \sigma\,dr',

so ``exp(-ik r~) = exp(-ik r) exp(-\int sigma dr / c)``: the layer attenuates every
frequency by the same ``absorption = \int_R^{R+L} sigma dr / c`` nepers. Its weak form is

.. math::

    \int \Big[\frac{\tilde s^2}{s} \partial_r p\,\partial_r q + s\,\nabla_t p\cdot\nabla_t q
    \Big] dV - \frac{\omega^2}{c^2}\int s\,\tilde s^2\, p q\,dV .

The flipped sign (``s = 1 + i sigma / omega``, right for ``exp(-i omega t)``) makes the layer
amplify; :class:`PMLProfile` takes ``convention`` so the tests can show it.

Low frequency. The stretch maps the layer onto ``|r~|`` up to ``absorption c / omega``: at
``kR << 1`` the layer compresses the near field (``1/r~``, ``1/r~^2``) over a range far
larger than ``R`` instead of absorbing a wave, and a few P2 layers resolve that badly
(measured: pulsating sphere a = 0.1 m in water, 100 Hz, 4 layers: -0.6 to -6 dB). Two
remedies, both affine: a complex frequency shift, ``s = 1 - i sigma / (omega - i omega_s)``
(Kuzuoglu & Mittra 1996; below ``omega_s`` the stretch becomes real, no compression), and a
Bayliss-Turkel condition in the stretched coordinate at the outer wall (exact for the
monopole and dipole that reach it). With ``omega_s = 2 c / R`` the same mesh gives
0.002 dB for the monopole at 100 Hz; every ``1 / omega`` in the stretch is then
``1 / (omega - i omega_s)``.

Affine split (the frequency sweep needs ``A(omega) = sum_j f_j(omega) A_j``). The
tangential and mass terms are polynomials in ``1 / omega`` whatever ``sigma(r)`` is:
``s`` gives 2 matrices, ``s s~^2`` gives 4 (``1, sigma + 2 tau, 2 sigma tau + tau^2,
sigma tau^2``). Only ``1 / s`` in the radial term is not; with ``sigma`` constant,
``sigma_j``, in each of ``N`` sub-layers, ``s~^2 / s = omega / (omega - i sigma_j)
(1 - i tau / omega)^2`` gives 3 matrices per sub-layer. The profile is
``sigma(r) = sigma_max ((r - R) / L)^m`` (``m = 2`` default, ``sigma_max = (m + 1)
absorption c / L``) averaged over each sub-layer, which keeps ``\int sigma`` at every
sub-layer boundary exact; ``tau`` is the exact integral of the piecewise-constant
``sigma``, so the stretch is a genuine (continuous ``r~``) coordinate change, still
reflectionless before discretisation. The stretch is evaluated at the element-wise linear
interpolant ``r_h`` of the nodal radii (see ``DESIGN.md``: the true radius of a
quadrature point on flat-faced thin layers gave -5.6 dB at 100 Hz).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import overload

import numpy as np
from skfem import BilinearForm, LinearForm
from skfem.helpers import dot, grad

from .. import _validate as check

__all__ = [
    "helmholtz_stiffness_form",
    "helmholtz_mass_form",
    "radial_stiffness_form",
    "tangential_stiffness_form",
    "weighted_mass_form",
    "boundary_mass_form",
    "surface_gradient_form",
    "boundary_source_form",
    "pml_stretch",
    "PMLProfile",
    "bayliss_turkel_residual",
]


@BilinearForm
def helmholtz_stiffness_form(p, q, w):
    """``int grad p . grad q dV`` (coefficient 1)."""
    return dot(grad(p), grad(q))


@BilinearForm
def helmholtz_mass_form(p, q, w):
    """``int p q dV`` (times ``1 / c^2`` and ``-omega^2``)."""
    return p * q


@BilinearForm
def radial_stiffness_form(p, q, w):
    """``int weight (rhat . grad p)(rhat . grad q) dV``; ``w.weight`` and the unit radial
    vector ``w.rhat`` (3, elements, points) given at the quadrature points."""
    e = w.rhat
    return w.weight * dot(e, grad(p)) * dot(e, grad(q))


@BilinearForm
def tangential_stiffness_form(p, q, w):
    """``int weight (grad_t p . grad_t q) dV``, ``grad_t = (I - rhat rhat^T) grad``."""
    e = w.rhat
    gp, gq = grad(p), grad(q)
    return w.weight * (dot(gp, gq) - dot(e, gp) * dot(e, gq))


@BilinearForm
def weighted_mass_form(p, q, w):
    """``int weight p q dV``."""
    return w.weight * p * q


@BilinearForm
def boundary_mass_form(p, q, w):
    """``oint p q dS`` on a facet basis."""
    return p * q


@BilinearForm
def surface_gradient_form(p, q, w):
    """``oint grad_Gamma p . grad_Gamma q dS``, ``grad_Gamma = (I - n n^T) grad``."""
    gp, gq = grad(p), grad(q)
    return dot(gp, gq) - dot(w.n, gp) * dot(w.n, gq)


@LinearForm(dtype=np.complex128)
def boundary_source_form(q, w):
    """``oint v_n q dS`` with ``w.vn`` the normal velocity along ``n_s`` (times
    ``i omega rho``)."""
    return w.vn * q


def pml_stretch(sigma: np.ndarray | float, omega: float, convention: str = "exp(+iwt)",
                frequency_shift: float = 0.0) -> np.ndarray:
    """``s = 1 - i sigma / (omega - i omega_s)`` (``exp(+i omega t)``); the conjugate
    signs for ``convention="exp(-iwt)"``."""
    alpha = _alpha(convention)
    return 1.0 + alpha * np.asarray(sigma) / (omega + alpha * frequency_shift)


def _alpha(convention: str) -> complex:
    if convention == "exp(+iwt)":
        return -1j
    if convention == "exp(-iwt)":
        return 1j
    raise ValueError(f"convention={convention!r} is not allowed: 'exp(+iwt)' or 'exp(-iwt)'")


@dataclass(frozen=True)
class PMLProfile:
    """Absorption profile of a spherical PML ``R <= r <= R + L``.

    Parameters
    ----------
    inner_radius : float
        ``R``, m (the fluid/PML interface).
    thickness : float
        ``L``, m (> 0).
    sound_speed : float
        ``c`` of the fluid, m/s.
    absorption : float, optional
        One-way attenuation ``\\int sigma dr / c`` through the layer, nepers (default 4:
        a wave reflected by the rigid outer wall returns ``exp(-8) = 3e-4`` of itself).
    power : float, optional
        ``m`` in ``sigma = sigma_max ((r - R) / L)^m`` (default 2: graded).
    sublayers : int, optional
        Sub-layers of constant ``sigma`` (default 4; the sphere meshes put one element
        layer in each).
    convention : str, optional
        ``"exp(+iwt)"`` (the package's, default) or ``"exp(-iwt)"`` (the wrong sign here:
        for the tests that show it amplifies).
    frequency_shift : float, optional
        ``omega_s`` (rad/s; default ``2 c / R``, the best value measured below; ``0`` gives
        the plain stretch of DESIGN.md) of the complex-frequency-shifted stretch
        ``s = 1 - i sigma / (omega - i omega_s)``: below ``omega_s`` the layer stops
        compressing the near field (``s -> 1 + sigma / omega_s``, real), which a PML
        truncated by a Bayliss-Turkel condition in the stretched coordinate then needs
        no resolution for; above it, ``s = 1 - i sigma / omega`` as before. On the
        sphere tests ``2 c / R`` was best (dipole at 100 Hz: 0 -> negative power,
        3000 rad/s -> -4 dB at 200 Hz, ``2c/R`` = 15000 rad/s -> -0.35 dB at 100 Hz).
    """

    inner_radius: float
    thickness: float
    sound_speed: float
    absorption: float = 4.0
    power: float = 2.0
    sublayers: int = 4
    convention: str = "exp(+iwt)"
    frequency_shift: float | None = None

    def __post_init__(self) -> None:
        if self.frequency_shift is None:
            object.__setattr__(self, "frequency_shift",
                               2.0 * check.positive("sound_speed", self.sound_speed)
                               / check.positive("inner_radius", self.inner_radius))
        check.positive("inner_radius", self.inner_radius)
        check.positive("thickness", self.thickness)
        check.positive("sound_speed", self.sound_speed)
        check.positive("absorption", self.absorption)
        check.non_negative("power", self.power)
        if int(self.sublayers) != self.sublayers or self.sublayers < 1:
            raise ValueError(f"sublayers={self.sublayers!r} is not allowed: an integer >= 1")
        _alpha(self.convention)
        check.non_negative("frequency_shift", self.frequency_shift)

    def stretch_frequency(self, omega: float) -> complex:
        """``omega^ = omega + alpha omega_s`` in ``s = 1 + alpha sigma / omega^``."""
        assert self.frequency_shift is not None  # __post_init__ sets the default
        return omega + self.alpha * self.frequency_shift

    @property
    def alpha(self) -> complex:
        """``s = 1 + alpha sigma / omega``: ``alpha = -i`` for ``exp(+i omega t)``."""
        return _alpha(self.convention)

    @property
    def sigma_max(self) -> float:
        """``sigma`` at ``r = R + L`` of the continuous profile, 1/s."""
        return (self.power + 1.0) * self.absorption * self.sound_speed / self.thickness

    def sigma_continuous(self, r: np.ndarray) -> np.ndarray:
        """``sigma_max ((r - R) / L)^m`` (0 for ``r < R``)."""
        xi = np.clip((np.asarray(r) - self.inner_radius) / self.thickness, 0.0, 1.0)
        return self.sigma_max * xi ** self.power

    @property
    def sublayer_edges(self) -> np.ndarray:
        """The ``N + 1`` radii bounding the sub-layers, m."""
        return self.inner_radius + self.thickness * np.linspace(0.0, 1.0, self.sublayers + 1)

    @property
    def sublayer_sigma(self) -> np.ndarray:
        """``sigma_j``: the mean of the continuous profile over sub-layer ``j``, 1/s."""
        xi = np.linspace(0.0, 1.0, self.sublayers + 1)
        integral = self.sigma_max * xi ** (self.power + 1.0) / (self.power + 1.0)
        return np.diff(integral) * self.sublayers

    def sublayer_of(self, r: np.ndarray) -> np.ndarray:
        """Sub-layer index of radius ``r`` (clipped to ``0 .. N - 1``)."""
        xi = (np.asarray(r) - self.inner_radius) / self.thickness
        return np.clip(np.floor(xi * self.sublayers).astype(int), 0, self.sublayers - 1)

    @overload
    def integrated_sigma(self, r: float) -> float: ...

    @overload
    def integrated_sigma(self, r: np.ndarray) -> np.ndarray: ...

    def integrated_sigma(self, r: float | np.ndarray) -> float | np.ndarray:
        """``\\int_R^r sigma dr'`` of the piecewise-constant profile, 1/s * m (a NumPy
        scalar for a scalar ``r``)."""
        edges = self.sublayer_edges
        sig = self.sublayer_sigma
        cum = np.concatenate([[0.0], np.cumsum(sig * np.diff(edges))])
        rr = np.clip(np.asarray(r, dtype=float), edges[0], edges[-1])
        j = np.clip(np.searchsorted(edges, rr, side="right") - 1, 0, self.sublayers - 1)
        return cum[j] + sig[j] * (rr - edges[j])

    def attenuation_nepers(self) -> float:
        """One-way ``\\int sigma dr / c`` of the piecewise-constant profile (= absorption)."""
        return float(self.integrated_sigma(self.inner_radius + self.thickness)
                     / self.sound_speed)


def bayliss_turkel_residual(pressure: complex, radial_derivative: complex,
                            laplace_beltrami: complex, k: float, radius: float,
                            order: int = 2) -> complex:
    """``d_r p + (ik + 1/R) p - [order 2] Delta_S p / (2R(1 + ikR))`` at ``r = R``:
    zero where the absorbing condition is exact (``Delta_S Y_n = -n(n+1) Y_n``)."""
    res = radial_derivative + (1j * k + 1.0 / radius) * pressure
    if order == 2:
        res -= laplace_beltrami / (2.0 * radius * (1.0 + 1j * k * radius))
    elif order != 1:
        raise ValueError(f"order={order!r} is not allowed: 1 or 2")
    return res
