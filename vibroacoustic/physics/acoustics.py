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

One coordinate map on any mesh of the layer. The layer is described by the element-wise
linear interpolant ``rho`` of the nodal radii (continuous; exactly ``R`` on the fluid/PML
interface and ``R + L`` on the outer wall whenever their vertices lie on those spheres,
whatever the elements between are: straight-sided or curved, layered or unstructured), and
the map is

.. math::

    \tilde x = x + \beta\,\Sigma(\rho)\,e_r,\qquad \beta = \frac{\alpha}{\hat w},\quad
    \Sigma(\rho) = \int_R^\rho \sigma\,d\rho',\quad e_r = \frac{x - x_0}{|x - x_0|},

identity on the fluid side and continuous across every element face. Its Jacobian, at each
quadrature point, is ``J = I + beta (Sigma / r P + sigma e_r g^T)`` with ``g = grad rho``
(constant per straight-sided element) and ``P = I - e_r e_r^T``; in the frame ``(t_1, t_2,
e_r)`` it is lower triangular, so with ``tau = Sigma / r``, ``q = sigma g . e_r`` and ``g_t =
P g``

.. math::

    \det J = (1 + \beta\tau)^2 (1 + \beta q),\qquad
    \Lambda = \det J\,J^{-1}J^{-T} = (1 + \beta q) P
      - \beta\sigma\,(g_t e_r^T + e_r g_t^T)
      + \frac{(1 + \beta\tau)^2 + \beta^2\sigma^2|g_t|^2}{1 + \beta q}\,e_r e_r^T ,

and the layer's weak form is ``int Lambda grad p . grad q dV - omega^2 / c^2 int det J p q
dV``. Where ``rho = r`` (``g = e_r``) this is the textbook tensor ``s P + (s~^2 / s) e_r
e_r^T``, ``det J = s s~^2``. Evaluating the textbook tensor at ``rho`` instead (``e_r`` and
``rho`` do not describe one map on flat faces) reflects: -0.2 dB (monopole, 600 Hz), -3.1 dB
(dipole, 150 Hz) and negative power on unstructured layers (``DESIGN.md``).

Affine split (the frequency sweep needs ``A(omega) = sum_j f_j(omega) A_j``). Everything is
a polynomial in ``beta`` except ``1 / (1 + beta q)`` with ``q`` varying inside the
elements. That one factor is interpolated in ``q`` (:class:`StretchInterpolant`):
``1 / (1 + beta q) = sum_k L_k(q) / (1 + beta q_k)`` with Lagrange polynomials ``L_k`` at
Chebyshev nodes in ``u = log(1 + q / z_0)``, ``z_0 = |1 / beta|_min`` (``omega_s``), where
the factor is analytic in a strip ``|Im u| < pi / 2`` for every frequency; the number of
nodes is raised until the interpolation error, over all frequencies ``omega >= 0`` and all
``q`` of the layer, is below :attr:`PMLProfile.stretch_tolerance` (default ``1e-6``). Each
node gives three matrices with the coefficients ``[1, 2 beta, beta^2] / (1 + beta q_k)``.
The determinant gives four (``1, 2 tau + q, tau^2 + 2 q tau, q tau^2``), the tangential and
cross terms two (``1``, ``beta``). The profile is continuous, ``sigma = sigma_max ((rho -
R) / L)^m`` (``m = 2`` default, ``sigma_max = (m + 1) absorption c / L``), or piecewise
constant in ``sublayers`` (then ``sigma_j`` is the profile's mean over sub-layer ``j`` and
``Sigma`` stays its exact integral).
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
    "weighted_surface_gradient_form",
    "boundary_source_form",
    "pml_stretch",
    "LayerProfile",
    "PMLProfile",
    "PMLMapWeights",
    "StretchInterpolant",
    "radial_cross_form",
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
def radial_cross_form(p, q, w):
    """``int [(v . grad p)(rhat . grad q) + (rhat . grad p)(v . grad q)] dV`` for a vector
    field ``w.v`` (3, elements, points) and the unit radial vector ``w.rhat``."""
    e, v = w.rhat, w.v
    gp, gq = grad(p), grad(q)
    return dot(v, gp) * dot(e, gq) + dot(e, gp) * dot(v, gq)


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


@BilinearForm
def weighted_surface_gradient_form(p, q, w):
    """``oint weight grad_Gamma p . grad_Gamma q dS``."""
    gp, gq = grad(p), grad(q)
    return w.weight * (dot(gp, gq) - dot(w.n, gp) * dot(w.n, gq))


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


class LayerProfile:
    """What the spherical and the box layers share: the stretch's sign ``alpha``, the
    graded profile's ``sigma_max`` and the checks of those parameters (the fields are the
    dataclasses')."""

    thickness: float
    sound_speed: float
    absorption: float
    power: float
    convention: str
    frequency_shift: float | None
    stretch_tolerance: float

    def _check_layer(self) -> None:
        """Validate the shared fields, naming each."""
        check.positive("thickness", self.thickness)
        check.positive("sound_speed", self.sound_speed)
        check.positive("absorption", self.absorption)
        check.non_negative("power", self.power)
        _alpha(self.convention)
        check.non_negative("frequency_shift", self.frequency_shift)
        tol = check.positive("stretch_tolerance", self.stretch_tolerance)
        if tol >= 0.1:
            raise ValueError(f"stretch_tolerance={tol!r} is not allowed: must be < 0.1")

    @property
    def alpha(self) -> complex:
        """``s = 1 + alpha sigma / omega``: ``alpha = -i`` for ``exp(+i omega t)``."""
        return _alpha(self.convention)

    @property
    def sigma_max(self) -> float:
        """``sigma`` at the outer wall (``d = L``) of the continuous profile, 1/s."""
        return (self.power + 1.0) * self.absorption * self.sound_speed / self.thickness


@dataclass(frozen=True)
class PMLProfile(LayerProfile):
    """Absorption profile of a spherical PML ``R <= rho <= R + L``.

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
        ``m`` in ``sigma = sigma_max ((rho - R) / L)^m`` (default 2: graded).
    sublayers : int, optional
        ``None`` (default): the continuous profile. An integer ``N``: ``sigma`` constant in
        each of ``N`` sub-layers (the profile's mean there), as earlier versions assembled
        it; the map stays exact, but on meshes whose elements do not follow the sub-layers
        ``sigma`` jumps inside elements.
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
    stretch_tolerance : float, optional
        Largest error allowed in the interpolated factor ``1 / (1 + beta q)`` of the
        radial term, over all frequencies (default ``1e-6``: on the sphere tests ``1e-4``
        and ``1e-8`` gave the same powers to 1e-4 dB; see :class:`StretchInterpolant`).
    """

    inner_radius: float
    thickness: float
    sound_speed: float
    absorption: float = 4.0
    power: float = 2.0
    sublayers: int | None = None
    convention: str = "exp(+iwt)"
    frequency_shift: float | None = None
    stretch_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        if self.frequency_shift is None:
            object.__setattr__(self, "frequency_shift",
                               2.0 * check.positive("sound_speed", self.sound_speed)
                               / check.positive("inner_radius", self.inner_radius))
        check.positive("inner_radius", self.inner_radius)
        self._check_layer()
        if self.sublayers is not None and (isinstance(self.sublayers, bool)
                                           or int(self.sublayers) != self.sublayers
                                           or self.sublayers < 1):
            raise ValueError(f"sublayers={self.sublayers!r} is not allowed: None (a "
                             "continuous profile) or an integer >= 1")

    def stretch_frequency(self, omega: float) -> complex:
        """``omega^ = omega + alpha omega_s`` in ``s = 1 + alpha sigma / omega^``."""
        assert self.frequency_shift is not None  # __post_init__ sets the default
        return omega + self.alpha * self.frequency_shift

    def sigma_continuous(self, r: np.ndarray) -> np.ndarray:
        """``sigma_max ((r - R) / L)^m`` (0 for ``r < R``)."""
        xi = np.clip((np.asarray(r) - self.inner_radius) / self.thickness, 0.0, 1.0)
        return self.sigma_max * xi ** self.power

    def sigma(self, rho: np.ndarray) -> np.ndarray:
        """``sigma(rho)`` of this profile (continuous or piecewise constant), 1/s; 0 for
        ``rho <= R``, the outer value beyond ``R + L``."""
        if self.sublayers is None:
            return self.sigma_continuous(rho)
        return self.sublayer_sigma[self.sublayer_of(rho)] * (np.asarray(rho) > self.inner_radius)

    @property
    def sublayer_edges(self) -> np.ndarray:
        """The ``N + 1`` radii bounding the sub-layers, m (``N = 1`` for the continuous
        profile)."""
        n = self.sublayers or 1
        return self.inner_radius + self.thickness * np.linspace(0.0, 1.0, n + 1)

    @property
    def sublayer_sigma(self) -> np.ndarray:
        """``sigma_j``: the mean of the continuous profile over sub-layer ``j``, 1/s."""
        n = self.sublayers or 1
        xi = np.linspace(0.0, 1.0, n + 1)
        integral = self.sigma_max * xi ** (self.power + 1.0) / (self.power + 1.0)
        return np.diff(integral) * n

    def sublayer_of(self, r: np.ndarray) -> np.ndarray:
        """Sub-layer index of radius ``r`` (clipped to ``0 .. N - 1``)."""
        n = self.sublayers or 1
        xi = (np.asarray(r) - self.inner_radius) / self.thickness
        return np.clip(np.floor(xi * n).astype(int), 0, n - 1)

    @overload
    def integrated_sigma(self, r: float) -> float: ...

    @overload
    def integrated_sigma(self, r: np.ndarray) -> np.ndarray: ...

    def integrated_sigma(self, r: float | np.ndarray) -> float | np.ndarray:
        """``Sigma(r) = \\int_R^r sigma dr'`` of this profile, 1/s * m (a NumPy scalar for
        a scalar ``r``; clipped to ``R .. R + L``)."""
        rr = np.clip(np.asarray(r, dtype=float), self.inner_radius,
                     self.inner_radius + self.thickness)
        if self.sublayers is None:
            xi = (rr - self.inner_radius) / self.thickness
            return self.sigma_max * self.thickness * xi ** (self.power + 1.0) / (self.power + 1.0)
        edges = self.sublayer_edges
        sig = self.sublayer_sigma
        cum = np.concatenate([[0.0], np.cumsum(sig * np.diff(edges))])
        j = np.clip(np.searchsorted(edges, rr, side="right") - 1, 0, self.sublayers - 1)
        return cum[j] + sig[j] * (rr - edges[j])

    def attenuation_nepers(self) -> float:
        """One-way ``\\int sigma dr / c`` of the profile (= absorption)."""
        return float(self.integrated_sigma(self.inner_radius + self.thickness)
                     / self.sound_speed)

    @property
    def stretch_scale(self) -> float:
        """``z_0 = min |1 / beta|`` over the frequencies the radial factor is interpolated
        for: ``omega_s`` (all ``omega >= 0``), or, without a frequency shift, ``c / R``
        (``kR >= 1``; below it the unshifted layer is a poor absorber anyway, see the
        module docstring, and the interpolation error grows)."""
        assert self.frequency_shift is not None
        if self.frequency_shift > 0:
            return self.frequency_shift
        return self.sound_speed / self.inner_radius

    def map_weights(self, x: np.ndarray, rho: np.ndarray, grad_rho: np.ndarray
                    ) -> PMLMapWeights:
        """The real fields of the map ``x~ = x + beta Sigma(rho) e_r`` at points ``x``.

        Parameters
        ----------
        x : ndarray (3, ...)
            Points relative to the centre, m.
        rho, grad_rho : ndarray (...) and (3, ...)
            The layer coordinate (m) and its gradient at those points.
        """
        r = np.linalg.norm(x, axis=0)
        if np.any(r <= 0.0):
            raise ValueError("a PML quadrature point lies at the PML's centre")
        rhat = x / r
        sig = self.sigma(rho)
        tau = self.integrated_sigma(rho) / r
        g_r = np.sum(grad_rho * rhat, axis=0)
        g_t = grad_rho - g_r * rhat
        return PMLMapWeights(rhat=rhat, tau=tau, q=sig * g_r, cross=sig * g_t,
                             radial2=tau ** 2 + sig ** 2 * np.sum(g_t * g_t, axis=0))


@dataclass(frozen=True)
class PMLMapWeights:
    """Real fields of the PML map at quadrature points (see the module docstring).

    Attributes
    ----------
    rhat : ndarray (3, ...)
        ``e_r``.
    tau : ndarray
        ``Sigma(rho) / r``, 1/s.
    q : ndarray
        ``sigma (grad rho . e_r)``, 1/s: ``det J = (1 + beta tau)^2 (1 + beta q)``.
    cross : ndarray (3, ...)
        ``sigma P grad rho``, 1/s (zero where ``rho = r``).
    radial2 : ndarray
        ``tau^2 + sigma^2 |P grad rho|^2``, 1/s^2: the ``beta^2`` part of the radial
        numerator.
    """

    rhat: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    cross: np.ndarray
    radial2: np.ndarray


@dataclass(frozen=True)
class StretchInterpolant:
    r"""``1 / (1 + beta q) ~= sum_k L_k(q) / (1 + beta q_k)`` for ``q`` in ``[q_min, q_max]``.

    ``beta = 1 / z``, ``z = omega_s + i omega`` (``omega >= 0``, or ``omega >= z_0`` when
    ``omega_s = 0``). With ``u = log(1 + q / z_0)``, ``z_0 = min |z|``, the factor ``z / (z +
    q)`` is singular only where ``1 + q / z_0 = 1 - z / z_0``, at ``Im u = -pi / 2`` (shifted)
    or within ``[-pi / 2, -pi / 4]`` (unshifted), at least ``pi / 4`` from the real axis for
    every frequency, so Lagrange interpolation at
    Chebyshev nodes in ``u`` converges geometrically, uniformly in frequency (measured:
    10 nodes give 8e-5 and 16 nodes 2e-7 for ``q_max = 12 z_0``). Every node ``q_k`` is
    inside ``[q_min, q_max]``, so every ``1 / (1 + beta q_k)`` is bounded on the frequency
    axis.

    Attributes
    ----------
    nodes : ndarray
        ``q_k``, 1/s.
    scale : float
        ``z_0``, rad/s.
    max_error : float
        The largest ``|error|`` measured on a grid of ``q`` and frequencies.
    """

    nodes: np.ndarray
    scale: float
    max_error: float

    @classmethod
    def fit(cls, q_min: float, q_max: float, shift: float, scale: float,
            tolerance: float, max_nodes: int = 48) -> StretchInterpolant:
        """The fewest nodes that meet ``tolerance`` for ``q`` in ``[q_min, q_max]``
        (``q_min > -z_0``: otherwise ``1 + beta q`` vanishes on the frequency axis, the
        map folds)."""
        if not q_min > -0.9 * scale:
            raise ValueError(f"the PML map folds: q = sigma grad(rho).e_r reaches "
                             f"{q_min:.4g} 1/s, below -0.9 omega_s = {-0.9 * scale:.4g} 1/s "
                             "(an element of the layer whose nodal radii decrease "
                             "outward)")
        lowest = 0.0 if shift > 0 else scale
        theta = np.linspace(0.0, 0.5 * np.pi, 241)[:-1]
        z = shift + 1j * (lowest + scale * np.tan(theta))
        u_lo, u_hi = np.log1p(q_min / scale), np.log1p(q_max / scale)
        q_test = scale * np.expm1(np.linspace(u_lo, u_hi, 401))
        exact = z[:, None] / (z[:, None] + q_test[None, :])
        error = np.inf
        for n in range(1, max_nodes + 1):
            if n == 1:
                u = np.array([0.5 * (u_lo + u_hi)])
            else:
                u = u_lo + (u_hi - u_lo) * 0.5 * (1.0 - np.cos(np.pi * np.arange(n) / (n - 1)))
            trial = cls(scale * np.expm1(u), scale, np.inf)
            basis = z[:, None] / (z[:, None] + trial.nodes[None, :])
            error = float(np.abs(basis @ trial.weights(q_test) - exact).max())
            if error <= tolerance or u_hi - u_lo < 1e-12:
                return cls(trial.nodes, scale, error)
        raise ValueError(f"stretch_tolerance={tolerance!r} not reached with {max_nodes} nodes "
                         f"(error {error:.2g}) for q in [{q_min:.4g}, {q_max:.4g}] 1/s")

    def weights(self, q: np.ndarray) -> np.ndarray:
        """``L_k(q)``, shape ``(len(nodes),) + q.shape``."""
        q = np.asarray(q, dtype=float)
        nodes = self.nodes
        if nodes.size == 1:
            return np.ones((1,) + q.shape)
        u = np.log1p(q / self.scale)
        uk = np.log1p(nodes / self.scale)
        out = np.ones((nodes.size,) + q.shape)
        for k in range(nodes.size):
            for j in range(nodes.size):
                if j != k:
                    out[k] *= (u - uk[j]) / (uk[k] - uk[j])
        return out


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
