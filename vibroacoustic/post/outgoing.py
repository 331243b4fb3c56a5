r"""Radiated sound power from the outgoing part of the field on a sphere in the fluid.

On a closed sphere ``r = R`` about a centre ``c`` in the physical fluid, every solution of
the Helmholtz equation between the sources (inside) and the truncation (outside) is, mode
by mode in the real orthonormal spherical harmonics ``Y_nm`` (``oint Y_nm Y_n'm' dOmega =
delta``),

.. math::

    p(r, \hat x) = \sum_{n=0}^{N}\sum_{m=-n}^{n}
        \big[a_{nm}\, h_n^{(2)}(kr) + b_{nm}\, j_n(kr)\big]\, Y_{nm}(\hat x),
    \qquad h_n^{(2)} = j_n - i\,y_n \sim i^{n+1}\, \frac{e^{-ikr}}{kr},

with ``exp(+i omega t)``: ``h_n^(2)`` is the outgoing wave ``exp(i(omega t - kr))`` and
the only part that the sources inside radiate; ``j_n`` (regular at ``c``) is a standing
field that comes from beyond ``R``, i.e. whatever the truncation (PML, absorbing
boundary) sends back. The outgoing power, the flux of ``a h_n`` alone through any sphere
(``Im(h_n conj(h_n')) = 1/x^2``, the Wronskian), is

.. math::

    W_\mathrm{out} = \frac{1}{2\rho c k^2}\sum_{n,m} |a_{nm}|^2 \;\ge 0,

while the flux of the whole field is ``sum (|a|^2 + Re(a conj b)) / (2 rho c k^2)``: the
standing part carries no power of its own but interferes with the outgoing part, and that
cross term is what a truncation that injects energy adds to the wet-surface power.

The split
---------
From the projections ``P_nm = oint p Y_nm dOmega`` and ``D_nm = oint d_r p Y_nm dOmega`` on
``r = R`` (``x = kR``), ``P = a h_n + b j_n`` and ``D / k = a h_n' + b j_n'`` give, with the
Wronskian ``h_n j_n' - h_n' j_n = i / x^2``,

.. math::

    a_{nm} = -i x^2\Big[j_n'(x)\,P_{nm} - j_n(x)\,\frac{D_{nm}}{k}\Big],\qquad
    b_{nm} = \phantom{-}i x^2\Big[h_n'(x)\,P_{nm} - h_n(x)\,\frac{D_{nm}}{k}\Big].

*Conditioning at small ``kR``.* For an outgoing mode ``P = a h_n``, ``h_n ~ i (2n-1)!! /
x^(n+1)``, ``j_n ~ x^n / (2n+1)!!``: the two terms of ``a`` are ``n / (2n+1)`` and ``(n+1)
/ (2n+1)`` of ``a``, with the same sign: they add, nothing cancels, and ``|delta a / a|``
is at most the larger relative error of ``P`` and ``D``, ``|delta W / W|`` twice that. The
standing part drops out exactly (``j_n j_n' - j_n' j_n = 0``) whatever its size; its own
errors ``epsilon_P, epsilon_D`` enter ``a`` only as ``x^2 j_n j_n' b (epsilon_P -
epsilon_D)``, ``x^2 j_n j_n' ~ n x^(2n+1) / ((2n+1)!!)^2``. The power is ``|a|^2`` of
the *reactive* near field's amplitude, not the small in-phase part of ``p conj(v)``
(``~ (ka)^3`` of the reactive power for a dipole), which amplifies the error of ``p``
about ``2 / (ka)^3`` times. Modes ``n > kR`` are damped, not amplified: ``x^2 j_n'(x) ~ n
x^(n+1) / (2n+1)!!``, so the discretisation noise of high degree on the sphere adds
little, and the sum converges fast past ``n ~ kR`` (:func:`default_degree`; the share of
the highest degree kept is :attr:`OutgoingField.truncation`).

The data
--------
The harmonics are taken at the directions of the surface's pressure nodes (P2: vertices
and edge nodes), ``(Y_h)_{nm,i} = Y_nm(x_i)``, and the data are moments against the
nodal functions ``phi_i`` in the sphere's area element seen from ``c``, ``dA = R^2
dOmega = |n . e_r| (R / r)^2 dS`` (``e_r = (x - c) / |x - c|``):

* pressure: ``m_i = oint phi_i p dA``; on a straight-sided sphere the quadrature points lie
  at ``r_q < R`` and ``p`` is moved onto ``R`` to first order, ``p + (R - r_q) d_r p``
  (``d_r p = grad p . e_r`` of the fluid side(s), the mean of both where both are fluid);
* radial derivative, ``derivative="flux"`` (default): the discrete flux ``g_i = oint phi_i
  d_n p dS = [(K_in - k^2 M_in) p]_i``, the Helmholtz form of the elements inside the
  surface that touch its nodes (all physical fluid), tested with ``phi_i`` (Green's
  identity: ``phi_i`` vanishes on those elements' other boundaries). It is the flux the FE
  solution conserves, so ``Im oint p conj(d_n p)`` from it is the wet-surface power of
  the same solution, and it is far more accurate than the trace of the P2 gradient
  (measured on the sphere tests: the monopole's ``W_out`` -0.001 dB against -0.095 dB
  from the gradient). On a straight-sided sphere the flux through ``r = R`` is that through
  the surface plus the Helmholtz form over the thin layer between them, ``g_i += int (R -
  r) [grad_t phi_i . grad_t p - k^2 phi_i p] dA`` (``phi_i`` constant along the rays,
  ``grad_t`` along the facet): 0.07-0.1 dB -> 0.005 dB at 3 % deviation (the tests).
  ``derivative="gradient"``: ``g_i = oint phi_i d_r p dA`` from the P2 gradient;
* ``projection="mass_matrix"`` (default): ``c = G^{-1} Y_h m`` with ``G = Y_h M_A Y_h^T``
  and ``M_A`` the surface mass matrix ``oint phi_i phi_j dA``: the least-squares fit of
  ``sum c_nm Y_nm`` to the P2 trace, exact when that trace is the interpolant of a field of
  degree ``<= N`` (``cond G`` 1.2 on the sphere tests at ``N = 10``, 1.6 on the coarse
  glider's interface at ``N = 21``); ``projection="quadrature"``: ``c = Y_h m / R^2``
  (``G`` taken as its exact value ``R^2 I``; 0.005 dB worse on the sphere tests).

So ``P = Pi B_p p`` and ``D = Pi (B_K - k^2 B_M) p``, with the real dense projector ``Pi``
(``M x n_s``) and real sparse moment matrices ``B`` (``n_s x n_dofs``), none depending on
frequency: a frequency costs ``O(M n_s)`` on a solution and ``O(M k)`` on reduced
coordinates (:meth:`OutgoingWavePower.power`, :meth:`OutgoingWavePower.reduced`).
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike
from scipy.special import spherical_jn, spherical_yn
from skfem import Basis, FacetBasis

from ..mesh import facet_sides
from ..mesh.oriented import oriented_facets
from ..physics.acoustics import helmholtz_mass_form, helmholtz_stiffness_form
from ..system.acoustic import AcousticModel, robust_mapping

__all__ = [
    "DEGREE_MARGIN",
    "DERIVATIVES",
    "MAX_DEGREE",
    "PROJECTIONS",
    "OutgoingField",
    "OutgoingWavePower",
    "ReducedOutgoingPower",
    "default_degree",
    "mode_degrees",
    "outgoing_amplitudes",
    "real_product",
    "real_spherical_harmonics",
    "surface_degree",
]

logger = logging.getLogger(__name__)

#: Degrees kept beyond ``kR`` by :func:`default_degree`.
DEGREE_MARGIN = 8
#: The highest degree :func:`default_degree` returns.
MAX_DEGREE = 40
#: The projections onto the harmonics (module docstring, "The data").
PROJECTIONS = ("mass_matrix", "quadrature")
#: How ``d_r p`` on the sphere is taken (module docstring, "The data").
DERIVATIVES = ("flux", "gradient")


def mode_degrees(degree: int) -> np.ndarray:
    """Degree ``n`` of each of the ``(degree + 1)^2`` modes, ordered ``n^2 + n + m``."""
    return np.repeat(np.arange(degree + 1), 2 * np.arange(degree + 1) + 1)


def surface_degree(n_nodes: int) -> int:
    """The highest degree a surface of ``n_nodes`` pressure nodes resolves, taken as four
    nodes per mode: ``floor(sqrt(n_nodes / 4)) - 1`` (at least 0). On the sphere test
    meshes (642 nodes) 11, on the coarse glider's fluid/PML interface (2102) 21; the
    harmonics' mass matrix on those surfaces has condition number 1.2 and 1.6."""
    return max(int(math.isqrt(int(n_nodes) // 4)) - 1, 0)


def default_degree(k_radius: float, margin: int = DEGREE_MARGIN,
                   cap: int = MAX_DEGREE) -> int:
    """``min(ceil(kR) + margin, cap)``: the degrees that carry power at ``kR`` and
    ``margin`` more (their outgoing amplitudes fall like ``(e kR / 2n)^n`` past ``n ~
    kR``)."""
    if not np.isfinite(k_radius) or k_radius < 0:
        raise ValueError(f"k_radius={k_radius!r} is not allowed: must be a finite number "
                         ">= 0")
    return int(min(math.ceil(k_radius) + int(margin), int(cap)))


def real_spherical_harmonics(degree: int, directions: ArrayLike) -> np.ndarray:
    r"""Real orthonormal spherical harmonics up to ``degree`` at unit ``directions``.

    ``Y_n0 = Pbar_n^0(cos theta)``, ``Y_nm = sqrt(2) Pbar_n^m(cos theta) cos(m phi)`` and
    ``Y_n,-m = sqrt(2) Pbar_n^m(cos theta) sin(m phi)`` (``m > 0``), ``Pbar`` the
    associated Legendre functions normalised to ``2 pi int Pbar^2 sin theta d theta = 1``
    (by the stable three-term recurrence), so ``oint Y_nm Y_n'm' dOmega = delta``.

    Parameters
    ----------
    degree : int
        Highest degree ``N`` (>= 0).
    directions : array_like, shape (3, ...)
        Unit vectors (normalised here).

    Returns
    -------
    ndarray, shape ((N + 1)^2, ...)
        Mode ``n^2 + n + m`` first.
    """
    if isinstance(degree, bool) or int(degree) != degree or degree < 0:
        raise ValueError(f"degree={degree!r} is not allowed: must be an integer >= 0")
    n_max = int(degree)
    d = np.asarray(directions, dtype=float)
    if d.shape[0] != 3:
        raise ValueError(f"directions.shape={d.shape} is not allowed: must be (3, ...)")
    d = d / np.linalg.norm(d, axis=0)
    cos_t = np.clip(d[2], -1.0, 1.0)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t ** 2))
    phi = np.arctan2(d[1], d[0])
    out = np.zeros(((n_max + 1) ** 2,) + cos_t.shape)
    p_mm = np.full(cos_t.shape, 1.0 / np.sqrt(4.0 * np.pi))
    for m in range(n_max + 1):
        if m > 0:
            p_mm = -np.sqrt((2.0 * m + 1.0) / (2.0 * m)) * sin_t * p_mm
        scale = 1.0 if m == 0 else np.sqrt(2.0)
        cos_m, sin_m = np.cos(m * phi), np.sin(m * phi)
        previous, current = np.zeros_like(p_mm), p_mm
        for n in range(m, n_max + 1):
            if n == m + 1:
                previous, current = current, np.sqrt(2.0 * m + 3.0) * cos_t * current
            elif n > m + 1:
                a = np.sqrt((4.0 * n * n - 1.0) / (n * n - m * m))
                b = np.sqrt(((n - 1.0) ** 2 - m * m) / (4.0 * (n - 1.0) ** 2 - 1.0))
                previous, current = current, a * (cos_t * current - b * previous)
            out[n * n + n + m] = scale * current * cos_m
            if m > 0:
                out[n * n + n - m] = scale * current * sin_m
    return out


def outgoing_amplitudes(pressure_modes: np.ndarray, derivative_modes: np.ndarray,
                        degrees: np.ndarray, k: float, radius: float
                        ) -> tuple[np.ndarray, np.ndarray]:
    """``(a, b)`` of ``p_nm(r) = a h_n^(2)(kr) + b j_n(kr)`` from ``P = p_nm(R)`` and
    ``D = d_r p_nm(R)`` (module docstring, "The split").

    ``pressure_modes`` and ``derivative_modes`` have the modes first (any trailing
    shape); ``degrees`` is :func:`mode_degrees`. ``b`` is not finite where ``h_n(kR)``
    overflows (high degree at small ``kR``), where it is set to NaN.
    """
    a = _outgoing_part(pressure_modes, derivative_modes, degrees, k, radius)
    x = k * radius
    degrees = np.asarray(degrees)
    shape = (-1,) + (1,) * (np.ndim(pressure_modes) - 1)
    with np.errstate(over="ignore", invalid="ignore"):
        h = (spherical_jn(degrees, x) - 1j * spherical_yn(degrees, x)).reshape(shape)
        dh = (spherical_jn(degrees, x, derivative=True)
              - 1j * spherical_yn(degrees, x, derivative=True)).reshape(shape)
        b = 1j * x * x * (dh * pressure_modes - h * derivative_modes / k)
    b = np.where(np.isfinite(b), b, np.nan)
    return a, b


def _outgoing_part(pressure_modes: np.ndarray, derivative_modes: np.ndarray,
                   degrees: np.ndarray, k: float, radius: float) -> np.ndarray:
    """``a = -i x^2 [j_n'(x) P - j_n(x) D / k]``, ``x = kR``."""
    if not k > 0 or not radius > 0:
        raise ValueError(f"k={k!r}, radius={radius!r} are not allowed: both must be > 0")
    x = k * radius
    degrees = np.asarray(degrees)
    shape = (-1,) + (1,) * (np.ndim(pressure_modes) - 1)
    orders = np.arange(int(degrees.max()) + 1 if degrees.size else 0)  # once per degree
    j = spherical_jn(orders, x)[degrees].reshape(shape)
    dj = spherical_jn(orders, x, derivative=True)[degrees].reshape(shape)
    return -1j * x * x * (dj * pressure_modes - j * derivative_modes / k)


def real_product(matrix, values: np.ndarray) -> np.ndarray:
    """``matrix @ values`` for a real (dense or sparse) ``matrix`` and real or complex
    ``values``, without making ``matrix`` complex (its real and imaginary parts go
    through one real product)."""
    values = np.asarray(values)
    if not np.iscomplexobj(values):
        return np.asarray(matrix @ values)
    if values.ndim == 1:
        both = np.asarray(matrix @ np.stack([values.real, values.imag], axis=1))
        return both[:, 0] + 1j * both[:, 1]
    r = values.shape[1]
    both = np.asarray(matrix @ np.hstack([values.real, values.imag]))
    return both[:, :r] + 1j * both[:, r:]


@dataclass(frozen=True, eq=False)
class OutgoingField:
    """The split of one field on the sphere at one frequency.

    Attributes
    ----------
    omega : float
        rad/s.
    radius : float
        ``R``, m.
    degrees : ndarray of int, shape (M,)
        ``n`` of each mode.
    outgoing : ndarray, shape (M,)
        ``a_nm``, Pa.
    standing : ndarray, shape (M,)
        ``b_nm``, Pa (NaN where ``h_n(kR)`` overflows).
    pressure_modes, derivative_modes : ndarray, shape (M,)
        ``P_nm`` (Pa) and ``D_nm`` (Pa/m).
    power : float
        ``W_out``, W.
    flux : float
        The power through the sphere of the projected field, ``R^2 Im sum P conj(D) /
        (2 omega rho)``, W (what a closed-surface power would give).
    degree_power : ndarray, shape (N + 1,)
        ``W_out`` of each degree, W.
    """

    omega: float
    radius: float
    degrees: np.ndarray
    outgoing: np.ndarray
    standing: np.ndarray
    pressure_modes: np.ndarray
    derivative_modes: np.ndarray
    power: float
    flux: float
    degree_power: np.ndarray

    @property
    def truncation(self) -> float:
        """Share of ``W_out`` in the highest degree kept (a measure of the truncation)."""
        return float(self.degree_power[-1] / self.power) if self.power > 0 else 0.0


class OutgoingWavePower:
    r"""The outgoing-wave power on a sphere of an acoustic model (module docstring).

    Parameters
    ----------
    model : AcousticModel
        The fluid (P1 or P2 pressure; the pressure numbering is ``model``'s).
    boundary : str
        A closed surface group in the physical fluid that is a sphere about ``centre``
        with the sources inside: ``fluid_pml_interface``, a ``control_surface``.
    degree : int, optional
        Highest degree ``N`` kept. Default: the degree the surface's nodes resolve
        (:func:`surface_degree`), or with ``max_frequency_hz`` the smaller of that and
        :func:`default_degree` of ``k R`` there (a ``UserWarning`` when ``kR + 2`` exceeds
        what the surface resolves: the power is then truncated).
    max_frequency_hz : float, optional
        The highest frequency the power will be asked at, Hz.
    centre : 3-vector, optional
        The sphere's centre, m (default ``model.centre``).
    projection : {"mass_matrix", "quadrature"}, optional
        How the surface data are projected onto the harmonics (default
        ``"mass_matrix"``; module docstring, "The data").
    derivative : {"flux", "gradient"}, optional
        ``d_r p`` as the discrete flux of the inner elements (default) or the P2 gradient
        of the fluid side(s).
    sphere_tolerance : float, optional
        Largest ``|r - R| / R`` allowed at the surface's nodes and quadrature points
        (default 0.05; the coarse glider's straight-sided interface deviates by 0.016):
        a surface that is not this sphere is refused.
    radial_correction : bool, optional
        Move the pressure and the flux from the discrete surface onto ``r = R`` to first
        order (default True).

    Attributes
    ----------
    radius : float
        ``R``: the mean distance of the surface's vertices from ``centre``, m.
    degree : int
    degrees : ndarray of int, shape (M,)
        ``n`` of each mode, ``M = (N + 1)^2``.
    surface_dofs : ndarray of int, shape (n_s,)
        The pressure unknowns on the surface (its nodes).
    projector : ndarray, shape (M, n_s)
        Real ``Pi``: the modes of the surface moments (``G^{-1} Y_h``, or ``Y_h / R^2``).
    pressure_moments, flux_stiffness, flux_mass, gradient_moments : scipy.sparse matrix
        Real ``(n_s, n_dofs)``: ``B_p`` (``oint phi_i p dA``), ``B_K`` and ``B_M`` (the
        inner elements' ``K`` and ``M`` rows of the surface nodes, with the layer terms:
        ``oint phi_i d_r p dA = (B_K - k^2 B_M) p``), and the same moment from the P2
        gradient.
    surface_mass : scipy.sparse matrix, shape (n_s, n_s)
        ``M_A = oint phi_i phi_j dA``.
    solid_angle : float
        ``oint dA / R^2`` (``4 pi`` for a closed surface that sees the centre once).
    sphere_deviation : float
        ``max |r - R| / R`` over the surface's nodes and quadrature points.
    gram_condition : float
        Condition number of ``G / R^2`` (1 for ``"quadrature"``).
    inner_elements : ndarray of int
        The elements inside the sphere that touch its nodes (all physical fluid).
    """

    def __init__(self, model: AcousticModel, boundary: str, *, degree: int | None = None,
                 max_frequency_hz: float | None = None,
                 centre: ArrayLike | None = None, projection: str = "mass_matrix",
                 derivative: str = "flux", sphere_tolerance: float = 0.05,
                 radial_correction: bool = True) -> None:
        if projection not in PROJECTIONS:
            raise ValueError(f"projection={projection!r} is not allowed: must be one of "
                             f"{list(PROJECTIONS)}")
        if derivative not in DERIVATIVES:
            raise ValueError(f"derivative={derivative!r} is not allowed: must be one of "
                             f"{list(DERIVATIVES)}")
        if not (np.isfinite(sphere_tolerance) and sphere_tolerance > 0):
            raise ValueError(f"sphere_tolerance={sphere_tolerance!r} is not allowed: must "
                             "be a finite number > 0")
        self.model = model
        self.boundary = boundary
        self.projection = projection
        self.derivative = derivative
        mesh = model.mesh
        self.centre = (np.asarray(model.centre, dtype=float) if centre is None
                       else np.asarray(centre, dtype=float).reshape(3))
        facets = model.facets(boundary)  # ValueError naming the groups
        fluid = np.zeros(mesh.nelements, dtype=bool)
        fluid[model.fluid_elements] = True
        side0, side1 = facet_sides(mesh, facets, fluid)
        if not np.all(side0 | side1):
            raise ValueError(f"boundary={boundary!r}: {int((~(side0 | side1)).sum())} of its "
                             f"{facets.size} facets touch no physical fluid element (only the "
                             "PML): the outgoing power needs a sphere in the physical fluid")
        vertices = np.unique(mesh.facets[:, facets])
        self.radius = float(np.linalg.norm(mesh.p[:, vertices] - self.centre[:, None],
                                           axis=0).mean())
        oriented = oriented_facets(np.asarray(facets, dtype=np.int32),
                                    np.where(side0, 0, 1))
        trace = FacetBasis(mesh, model.element, facets=oriented, intorder=model.intorder,
                           mapping=robust_mapping(mesh), side=0)
        self.surface_dofs = np.asarray(trace.get_dofs(np.asarray(facets)).all())
        node_rel = trace.doflocs[:, self.surface_dofs] - self.centre[:, None]
        rel = np.asarray(trace.global_coordinates()) - self.centre[:, None, None]
        r = np.linalg.norm(rel, axis=0)
        radii = np.concatenate([r.ravel(), np.linalg.norm(node_rel, axis=0)])
        self.sphere_deviation = float(np.abs(radii / self.radius - 1.0).max())
        if self.sphere_deviation > sphere_tolerance:
            raise ValueError(
                f"boundary={boundary!r} is not a sphere about centre={self.centre.tolist()}: "
                f"its nodes and points lie at r = {radii.min():.4g} .. {radii.max():.4g} m, "
                f"|r - R| / R up to {self.sphere_deviation:.3g} > "
                f"sphere_tolerance={sphere_tolerance:g} (R = {self.radius:.4g} m)")
        resolved = surface_degree(self.surface_dofs.size)
        if degree is None:
            degree = resolved
            if max_frequency_hz is not None:
                if not (np.isfinite(max_frequency_hz) and max_frequency_hz > 0):
                    raise ValueError(f"max_frequency_hz={max_frequency_hz!r} is not allowed: "
                                     "must be a finite number > 0 (Hz)")
                k_max = 2.0 * np.pi * float(max_frequency_hz) / model.fluid.sound_speed
                degree = default_degree(k_max * self.radius, cap=resolved)
                if k_max * self.radius + 2 > resolved:
                    warnings.warn(f"kR = {k_max * self.radius:.3g} at max_frequency_hz="
                                  f"{max_frequency_hz:g} on boundary={boundary!r} needs more "
                                  f"degrees than its {self.surface_dofs.size} nodes resolve "
                                  f"({resolved}): the outgoing power is truncated there",
                                  UserWarning, stacklevel=2)
        if isinstance(degree, bool) or int(degree) != degree or degree < 0:
            raise ValueError(f"degree={degree!r} is not allowed: must be an integer >= 0")
        self.degree = int(degree)
        self.degrees = mode_degrees(self.degree)
        if self.degrees.size > self.surface_dofs.size:
            raise ValueError(f"degree={self.degree} is not allowed on boundary={boundary!r}: "
                             f"its {self.degrees.size} modes exceed the surface's "
                             f"{self.surface_dofs.size} nodes")

        # Traces at the quadrature points: value, and the radial gradient of the fluid
        # side(s) (the mean where both sides are fluid).
        rhat = rel / r
        dx = np.asarray(trace.dx).ravel()
        values, radial, tangential = _trace_rows(trace, rhat)
        both = np.repeat(side0 & side1, r.shape[1])
        if np.any(both):
            other = FacetBasis(mesh, model.element, facets=oriented, intorder=model.intorder,
                               mapping=robust_mapping(mesh), side=1)
            _, radial_other, _ = _trace_rows(other, rhat)
            radial = (sp.diags(np.where(both, 0.5, 1.0)) @ radial
                      + sp.diags(np.where(both, 0.5, 0.0)) @ radial_other).tocsr()
        corrected = values
        if radial_correction:
            corrected = (values + sp.diags((self.radius - r).ravel()) @ radial).tocsr()
        surface = values[:, self.surface_dofs]  # the trace of the surface nodes' functions
        # R^2 dOmega = |n . e_r| (R / r)^2 dS: the sphere's area element seen from c.
        solid = np.abs(np.einsum("ifq,ifq->fq", np.asarray(trace.normals), rhat)).ravel() \
            * dx * (self.radius / r.ravel()) ** 2
        self.solid_angle = float(solid.sum()) / self.radius ** 2
        weighted = (sp.diags(solid) @ surface).T.tocsr()  # (n_s, points): phi_i R^2 dOmega
        self.pressure_moments = (weighted @ corrected).tocsr()
        self.gradient_moments = (weighted @ radial).tocsr()
        self.surface_mass = (weighted @ surface).tocsr()

        # The discrete flux: the Helmholtz form of the inner elements, tested with the
        # surface nodes' functions, is oint phi_i d_r p dS (Green's identity).
        self.inner_elements = _inner_elements(mesh, trace, rhat)
        outside_fluid = ~fluid[self.inner_elements]
        if np.any(outside_fluid):
            raise ValueError(f"boundary={boundary!r}: {int(outside_fluid.sum())} elements "
                             "inside it that touch its nodes are not physical fluid (PML or "
                             "structure): the sphere must lie in the fluid, one element layer "
                             "away from the wet surface at least")
        inner = Basis(mesh, model.element, intorder=model.intorder,
                      elements=self.inner_elements)
        rows = sp.csr_matrix(helmholtz_stiffness_form.assemble(inner))[self.surface_dofs]
        self.flux_stiffness = rows.tocsr()
        self.flux_mass = (sp.csr_matrix(helmholtz_mass_form.assemble(inner))
                          [self.surface_dofs]).tocsr()
        if radial_correction:
            # The flux through the sphere is that through the surface plus the Helmholtz
            # form over the thin layer between them (depth R - r_q), tested with phi_i
            # constant along the rays: grad_t phi_i . grad_t p - k^2 phi_i p.
            depth = sp.diags(solid * (self.radius - r.ravel()))
            layer_stiffness = sum((depth @ t[:, self.surface_dofs]).T @ t for t in tangential)
            self.flux_stiffness = (self.flux_stiffness + layer_stiffness).tocsr()
            self.flux_mass = (self.flux_mass + (depth @ surface).T @ values).tocsr()

        harmonics = real_spherical_harmonics(self.degree, node_rel)  # Y_h, (M, n_s)
        if projection == "mass_matrix":
            gram = harmonics @ np.asarray(self.surface_mass @ harmonics.T)
            self.gram_condition = float(np.linalg.cond(gram / self.radius ** 2))
            self.projector = np.linalg.solve(gram, harmonics)
        else:
            self.gram_condition = 1.0
            self.projector = harmonics / self.radius ** 2
        logger.info("outgoing power on %r: R = %.4g m (deviation %.2g), N = %d (%d modes), "
                    "%d nodes, %d inner elements, cond G = %.3g (%s, %s)", boundary,
                    self.radius, self.sphere_deviation, self.degree, self.degrees.size,
                    self.surface_dofs.size, self.inner_elements.size, self.gram_condition,
                    projection, derivative)

    # --- per frequency ------------------------------------------------------------------

    def moments(self, p: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
        """``(oint phi_i p dA, oint phi_i d_r p dA)`` on the surface nodes of pressure
        vector(s) ``p`` (``(n_dofs,)`` or ``(n_dofs, r)``, the model's numbering)."""
        p = np.asarray(p)
        pressure = real_product(self.pressure_moments, p)
        if self.derivative == "gradient":
            return pressure, real_product(self.gradient_moments, p)
        k2 = self.wavenumber(omega) ** 2
        return pressure, (real_product(self.flux_stiffness, p)
                          - k2 * real_product(self.flux_mass, p))

    def modes(self, p: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
        """``(P_nm, D_nm)`` (Pa, Pa/m) of pressure vector(s) ``p``: ``(M,)`` or ``(M, r)``
        each."""
        pressure, flux = self.moments(p, omega)
        return real_product(self.projector, pressure), real_product(self.projector, flux)

    def power_from_modes(self, pressure_modes: np.ndarray, derivative_modes: np.ndarray,
                         omega: float) -> float | np.ndarray:
        """``W_out`` (W) from ``(P_nm, D_nm)`` (modes first; a float for ``(M,)``, an
        array ``(r,)`` for ``(M, r)``)."""
        k = self.wavenumber(omega)
        a = _outgoing_part(pressure_modes, derivative_modes, self.degrees, k, self.radius)
        power = np.sum(np.abs(a) ** 2, axis=0) / (
            2.0 * self.model.fluid.characteristic_impedance * k * k)
        return float(power) if np.ndim(power) == 0 else np.asarray(power)

    def power(self, p: np.ndarray, omega: float) -> float | np.ndarray:
        """``W_out`` (W) of pressure vector(s) ``p`` at ``omega`` (rad/s): a float for one
        field ``(n_dofs,)``, an array ``(r,)`` for ``(n_dofs, r)``."""
        return self.power_from_modes(*self.modes(p, omega), omega)

    def field(self, p: np.ndarray, omega: float) -> OutgoingField:
        """The split of one pressure field (:class:`OutgoingField`)."""
        omega = _positive_omega(omega)
        pressure_modes, derivative_modes = self.modes(np.asarray(p).reshape(-1), omega)
        fluid = self.model.fluid
        k = omega / fluid.sound_speed
        a, b = outgoing_amplitudes(pressure_modes, derivative_modes, self.degrees, k,
                                   self.radius)
        per_mode = np.abs(a) ** 2 / (2.0 * fluid.characteristic_impedance * k * k)
        degree_power = np.bincount(self.degrees, weights=per_mode, minlength=self.degree + 1)
        flux = float(self.radius ** 2 * np.imag(np.sum(pressure_modes
                                                       * np.conj(derivative_modes)))
                     / (2.0 * omega * fluid.density))
        return OutgoingField(omega=omega, radius=self.radius, degrees=self.degrees,
                             outgoing=a, standing=b, pressure_modes=pressure_modes,
                             derivative_modes=derivative_modes, power=float(per_mode.sum()),
                             flux=flux, degree_power=degree_power)

    def wavenumber(self, omega: float) -> float:
        """``k = omega / c`` (1/m) of ``omega`` (rad/s, > 0)."""
        return _positive_omega(omega) / self.model.fluid.sound_speed

    def reduced(self, pressure_basis: np.ndarray) -> ReducedOutgoingPower:
        """The same power from reduced coordinates of ``pressure_basis`` (the pressure
        rows ``(n_dofs, k)`` of a reduced basis):
        :class:`ReducedOutgoingPower`."""
        return ReducedOutgoingPower(self, pressure_basis)


def _positive_omega(omega: float) -> float:
    value = float(omega)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"omega={omega!r} is not allowed: must be a finite number > 0 "
                         "(rad/s)")
    return value


def _trace_rows(basis: FacetBasis, rhat: np.ndarray
                ) -> tuple[sp.csr_matrix, sp.csr_matrix, list[sp.csr_matrix]]:
    """Sparse ``(points, N)`` matrices at the facet basis' quadrature points (facet-major,
    as ``dx.ravel()``) of each basis function's value, of ``grad . e_r`` and of the three
    components of the gradient along the facet, ``(I - n n^T) grad``."""
    n_facets, n_q = np.asarray(basis.dx).shape
    rows = np.arange(n_facets * n_q).reshape(n_facets, n_q).ravel()
    normals = np.asarray(basis.normals)
    cols, values, radial = [], [], []
    tangential: list[list[np.ndarray]] = [[], [], []]
    for i in range(basis.Nbfun):
        field = basis.basis[i][0]
        grad = np.asarray(field.grad)
        cols.append(np.broadcast_to(basis.element_dofs[i][:, None], (n_facets, n_q)).ravel())
        values.append(np.asarray(field).ravel())
        radial.append(np.einsum("ifq,ifq->fq", grad, rhat).ravel())
        along = grad - np.einsum("ifq,ifq->fq", grad, normals) * normals
        for c in range(3):
            tangential[c].append(along[c].ravel())
    shape = (n_facets * n_q, basis.N)
    rr = np.tile(rows, basis.Nbfun)
    cc = np.concatenate(cols)

    def matrix(data: list[np.ndarray]) -> sp.csr_matrix:
        return sp.csr_matrix((np.concatenate(data), (rr, cc)), shape=shape)

    return matrix(values), matrix(radial), [matrix(t) for t in tangential]


def _inner_elements(mesh, trace: FacetBasis, rhat: np.ndarray) -> np.ndarray:
    """The elements that touch the surface's vertices from inside.

    Those elements fall into the two sides of the surface, each connected through the
    faces they share (not the surface's); the side of the elements whose face lies on the
    surface with ``n . e_r > 0`` (``n`` out of them) is the inside.
    """
    from scipy.sparse.csgraph import connected_components

    facets = np.asarray(trace.find)
    vertices = np.unique(mesh.facets[:, facets])
    on_surface = np.zeros(mesh.p.shape[1], dtype=bool)
    on_surface[vertices] = True
    touching = np.flatnonzero(on_surface[mesh.t].any(axis=0))
    index = -np.ones(mesh.nelements, dtype=np.int64)
    index[touching] = np.arange(touching.size)
    f2t = mesh.f2t
    surface = np.zeros(f2t.shape[1], dtype=bool)
    surface[facets] = True
    e0, e1 = f2t[0], f2t[1]
    link = (~surface) & (e1 >= 0) & (index[e0] >= 0) & (index[np.maximum(e1, 0)] >= 0)
    link &= e1 >= 0
    i, j = index[e0[link]], index[e1[link]]
    graph = sp.coo_matrix((np.ones(i.size), (i, j)), shape=(touching.size,) * 2)
    _, label = connected_components(graph, directed=False)
    outward = np.einsum("ifq,ifq->f", np.asarray(trace.normals), rhat) > 0
    own = np.asarray(trace.tind)
    other = np.where(f2t[0, facets] == own, f2t[1, facets], f2t[0, facets])
    inside = np.where(outward, own, other)
    if np.any(inside < 0):
        raise ValueError("the surface has facets with no element inside it: it must be "
                         "closed in the fluid, with the sources inside")
    inside_labels = np.unique(label[index[inside]])
    outside = np.where(outward, other, own)
    outside_labels = np.unique(label[index[outside[outside >= 0]]])
    if np.intersect1d(inside_labels, outside_labels).size:
        raise ValueError("the elements at the surface do not split into an inside and an "
                         "outside: it is not a closed surface of the mesh")
    return touching[np.isin(label, inside_labels)]


class ReducedOutgoingPower:
    """``W_out`` of ``p = V y`` from the reduced coordinates ``y``.

    The modes of the basis columns are formed once, ``Pi B V`` for each of the moment
    matrices ``B`` (``M x k`` each); a frequency is then two or three ``M x k`` products
    and ``M`` mode factors, with no ``n``-sized vector.

    Parameters
    ----------
    outgoing : vibroacoustic.post.outgoing.OutgoingWavePower
    pressure_basis : ndarray, shape (n_dofs, k)
        Pressure rows of the reduced basis, the model's numbering.
    """

    def __init__(self, outgoing: OutgoingWavePower, pressure_basis: np.ndarray) -> None:
        basis = np.asarray(pressure_basis)
        if basis.ndim != 2:
            raise ValueError(f"pressure_basis.shape={basis.shape} is not allowed: must be "
                             "(n_dofs, k)")
        self.outgoing = outgoing
        pi = outgoing.projector
        self.pressure_modes = real_product(pi, real_product(outgoing.pressure_moments, basis))
        if outgoing.derivative == "gradient":
            self.stiffness_modes = real_product(pi, real_product(outgoing.gradient_moments,
                                                                 basis))
            self.mass_modes = np.zeros_like(self.stiffness_modes)
        else:
            self.stiffness_modes = real_product(pi, real_product(outgoing.flux_stiffness,
                                                                 basis))
            self.mass_modes = real_product(pi, real_product(outgoing.flux_mass, basis))

    def __call__(self, y: np.ndarray, omega: float) -> float | np.ndarray:
        """``W_out`` in watts; ``y`` of shape ``(k,)`` (a float) or ``(k, r)`` (``(r,)``)."""
        y = np.asarray(y)
        k2 = self.outgoing.wavenumber(omega) ** 2
        pressure, stiffness, mass = (_product(m, y) for m in (
            self.pressure_modes, self.stiffness_modes, self.mass_modes))
        return self.outgoing.power_from_modes(pressure, stiffness - k2 * mass, omega)


def _product(matrix: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``matrix @ y`` in one BLAS product (a real and a complex operand are not mixed)."""
    if np.iscomplexobj(matrix):
        return matrix @ y.astype(complex, copy=False)
    return real_product(matrix, y)
