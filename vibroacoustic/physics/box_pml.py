r"""A Cartesian PML on a box: the layer that hugs an elongated or flat body.

The fluid fills a box ``l_i <= x_i <= u_i`` around the structure (``i = 1, 2, 3``); the
layer is the shell between that box and the box ``thickness`` larger on every side. Each
coordinate is stretched on its own (Berenger's layer in the complex-coordinate form of Chew &
Weedon, Microw. Opt. Technol. Lett. 7 (1994) 599):

.. math::

    \tilde x_i = x_i + \beta\,\Sigma(d_i),\qquad
    d_i = \max(0,\ l_i - x_i,\ x_i - u_i),\qquad \Sigma(d) = \int_0^d \sigma\,dd',
    \qquad \beta = \frac{\alpha}{\omega + \alpha\,\omega_s},

with the sign of ``Sigma`` that of the outward side, ``alpha = -i`` for ``exp(+i omega
t)`` and ``omega_s`` an optional complex frequency shift. On a face only the normal
coordinate is stretched, on an edge two, in a corner three. The map is a function of the
point's own coordinates, and the layer's boundaries are planes that every mesh represents
exactly, so it is one map on any mesh of the layer, straight-sided or curved, layered or
not: there is no interpolated layer coordinate (the spherical layer's ``rho``,
:mod:`vibroacoustic.physics.acoustics`). Its Jacobian is ``J = diag(s_1, s_2, s_3)``,
``s_i = 1 + beta sigma_i``, ``sigma_i = sigma(d_i)``, so

.. math::

    \det J = s_1 s_2 s_3,\qquad
    \Lambda = \det J\,J^{-1}J^{-T} = \operatorname{diag}\Big(\frac{s_2 s_3}{s_1},
    \frac{s_1 s_3}{s_2}, \frac{s_1 s_2}{s_3}\Big),

and the layer's weak form is ``int Lambda grad p . grad q dV - omega^2 / c^2 int det J p q
dV``. A plane wave ``exp(-ik . x)`` continues as ``exp(-ik . x~)``: attenuated by
``exp(-(k_i / k) int sigma dd / c)`` through a face whatever its frequency (``absorption``
nepers at normal incidence), unreflected at every angle.

Affine split. ``det J`` is a cubic in ``beta`` (four matrices, the ``pml_mass`` kinds of
the spherical layer). ``Lambda_ii = [1 + beta (sigma_a + sigma_b) + beta^2 sigma_a
sigma_b] / (1 + beta sigma_i)`` (``a, b`` the other two directions) has one factor that is
not a polynomial: ``1 / (1 + beta sigma_i)``, interpolated in ``sigma_i`` by
:class:`~vibroacoustic.physics.acoustics.StretchInterpolant` (nodes ``sigma_k``, Lagrange
polynomials ``L_k``), so that ``Lambda_ii = sum_k L_k(sigma_i) [c_{0k} + c_{1k} (sigma_a +
sigma_b) / 2 + c_{2k} sigma_a sigma_b]`` with ``c_{mk} = [1, 2 beta, beta^2]_m / (1 + beta
sigma_k)``: three matrices per node, the coefficients of the spherical layer's radial
terms (kind ``pml_radial``).

Termination. The outer walls are rigid, or carry the plane-wave condition ``d_n~ p = -ik p``
in the stretched coordinate (``termination="plane_wave"``): with Nanson's formula ``(Lambda
grad p) . n dS = (prod_{j != i} s_j) d_x~i p dS`` on a face of normal ``e_i``, the term
``i omega / c oint (prod_{j != i} s_j) p q dS`` (coefficients ``i omega [1, beta,
beta^2]``, the ``pml_i_omega`` kinds). What the layer has not absorbed at the wall is then
not sent back at normal incidence.

Low frequency. Unshifted, ``s = 1 - i sigma / omega`` grows as ``1 / omega``: once the
layer is a small fraction of a wavelength it compresses the near field over a complex
distance far larger than the box, which its elements do not resolve. Measured on a sphere
in a box (``docs/pml.md``), the layer holds from ``L >= 0.12 lambda``
(:data:`MIN_LAYER_WAVELENGTHS`, :attr:`BoxPMLProfile.absorbing_from_hz`); a complex
frequency shift does not extend that (below ``omega_s`` the box becomes a closed, real
cavity). Below it the spherical layer with its Bayliss-Turkel termination is the one to
use (:mod:`vibroacoustic.models.band_split` joins the two).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as check
from .acoustics import LayerProfile

__all__ = ["MIN_LAYER_WAVELENGTHS", "BoxPMLProfile", "BoxPMLWeights"]

#: The thinnest layer, in wavelengths, that absorbs: measured on a sphere in a box in air
#: (``docs/pml.md``), the powers of n = 0, 1, 2 are within 0.05 dB from ``L / lambda =
#: 0.12`` up and off by a dB or more at 0.06.
MIN_LAYER_WAVELENGTHS = 0.12


@dataclass(frozen=True)
class BoxPMLProfile(LayerProfile):
    """Absorption profile of a Cartesian PML around the box ``lower .. upper``.

    Parameters
    ----------
    lower, upper : 3-sequence of float
        Corners of the fluid/PML interface, m (``lower < upper`` in every coordinate).
    thickness : float
        ``L``: the layer's thickness on every side, m (> 0).
    sound_speed : float
        ``c`` of the fluid, m/s.
    absorption : float, optional
        One-way attenuation ``int sigma dd / c`` through a face at normal incidence, nepers
        (default 4).
    power : float, optional
        ``m`` in ``sigma = sigma_max (d / L)^m`` (default 2).
    frequency_shift : float, optional
        ``omega_s``, rad/s (default 0: the plain stretch ``s = 1 - i sigma / omega``).
    lowest_frequency_hz : float, optional
        The lowest frequency the layer is assembled for when ``frequency_shift`` is 0, Hz
        (> 0; default 50): the interpolation of ``1 / (1 + beta sigma)`` is guaranteed to
        ``stretch_tolerance`` from there up (below it ``1 / (1 + beta sigma)`` sharpens
        towards a step and needs ever more nodes).
    termination : {"plane_wave", "rigid"}, optional
        The condition on the outer walls (default ``"plane_wave"``, in the stretched
        coordinate; see the module docstring).
    convention : str, optional
        ``"exp(+iwt)"`` (default) or ``"exp(-iwt)"`` (the wrong sign here, for tests).
    stretch_tolerance : float, optional
        Largest interpolation error of ``1 / (1 + beta sigma)`` over the band (default
        ``1e-6``).
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    thickness: float
    sound_speed: float
    absorption: float = 4.0
    power: float = 2.0
    frequency_shift: float = 0.0
    lowest_frequency_hz: float = 50.0
    termination: str = "plane_wave"
    convention: str = "exp(+iwt)"
    stretch_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        lo = _corner("lower", self.lower)
        hi = _corner("upper", self.upper)
        if not np.all(lo < hi):
            raise ValueError(f"lower={lo.tolist()!r}, upper={hi.tolist()!r} are not allowed: "
                             "lower must be below upper in every coordinate")
        object.__setattr__(self, "lower", tuple(lo.tolist()))
        object.__setattr__(self, "upper", tuple(hi.tolist()))
        self._check_layer()
        check.positive("lowest_frequency_hz", self.lowest_frequency_hz)
        if self.termination not in ("plane_wave", "rigid"):
            raise ValueError(f"termination={self.termination!r} is not allowed: 'plane_wave' "
                             "or 'rigid'")

    @property
    def absorbing_from_hz(self) -> float:
        """``MIN_LAYER_WAVELENGTHS c / L``: the lowest frequency the layer is meant for, Hz."""
        return MIN_LAYER_WAVELENGTHS * self.sound_speed / self.thickness

    @property
    def stretch_scale(self) -> float:
        """``z_0 = min |1 / beta|`` over the band: ``omega_s``, or without a shift the
        lowest angular frequency (see ``lowest_frequency_hz``), rad/s."""
        if self.frequency_shift > 0:
            return self.frequency_shift
        return 2.0 * np.pi * self.lowest_frequency_hz

    @property
    def outer_lower(self) -> np.ndarray:
        """Lower corner of the outer walls, m."""
        return np.asarray(self.lower) - self.thickness

    @property
    def outer_upper(self) -> np.ndarray:
        """Upper corner of the outer walls, m."""
        return np.asarray(self.upper) + self.thickness

    def depth(self, x: np.ndarray) -> np.ndarray:
        """``d_i``: how far each point lies beyond the interface in each coordinate, m,
        clipped to ``0 .. L``; shape of ``x`` (3, ...)."""
        x = np.asarray(x, dtype=float)
        shape = (3,) + (1,) * (x.ndim - 1)
        lo = np.asarray(self.lower).reshape(shape)
        hi = np.asarray(self.upper).reshape(shape)
        return np.clip(np.maximum(lo - x, x - hi), 0.0, self.thickness)

    def sigma(self, x: np.ndarray) -> np.ndarray:
        """``sigma_i = sigma_max (d_i / L)^m`` at points ``x`` (3, ...), 1/s."""
        return self.sigma_max * (self.depth(x) / self.thickness) ** self.power

    def integrated_sigma(self, x: np.ndarray) -> np.ndarray:
        """``Sigma(d_i) = int_0^{d_i} sigma`` at points ``x`` (3, ...), m/s (unsigned)."""
        xi = self.depth(x) / self.thickness
        return self.sigma_max * self.thickness * xi ** (self.power + 1.0) / (self.power + 1.0)

    def stretched(self, x: np.ndarray, omega: float) -> np.ndarray:
        """``x~``: the map at points ``x`` (3, ...) and angular frequency ``omega``."""
        x = np.asarray(x, dtype=float)
        shape = (3,) + (1,) * (x.ndim - 1)
        outward = np.where(x > np.asarray(self.upper).reshape(shape), 1.0, -1.0)
        beta = self.alpha / (omega + self.alpha * self.frequency_shift)
        return x + beta * outward * self.integrated_sigma(x)

    def weights(self, x: np.ndarray) -> BoxPMLWeights:
        """The real fields of the map at points ``x`` (3, ...)."""
        s = self.sigma(x)
        return BoxPMLWeights(
            sigma=s,
            pair_sum=0.5 * np.stack([s[1] + s[2], s[0] + s[2], s[0] + s[1]]),
            pair_product=np.stack([s[1] * s[2], s[0] * s[2], s[0] * s[1]]),
            det=(s.sum(axis=0), s[0] * s[1] + s[1] * s[2] + s[0] * s[2], s.prod(axis=0)))


@dataclass(frozen=True)
class BoxPMLWeights:
    """Real fields of the Cartesian map at quadrature points.

    Attributes
    ----------
    sigma : ndarray (3, ...)
        ``sigma_i``, 1/s.
    pair_sum : ndarray (3, ...)
        ``(sigma_a + sigma_b) / 2`` for each ``i`` (``a, b != i``), 1/s.
    pair_product : ndarray (3, ...)
        ``sigma_a sigma_b`` for each ``i``, 1/s^2.
    det : tuple of three ndarrays
        The coefficients of ``beta, beta^2, beta^3`` in ``det J``.
    """

    sigma: np.ndarray
    pair_sum: np.ndarray
    pair_product: np.ndarray
    det: tuple[np.ndarray, np.ndarray, np.ndarray]


def _corner(name: str, value: object) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not allowed: must be three numbers (m)") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}={value!r} is not allowed: must be finite")
    return arr
