r"""Pressure at field points, in the mesh and beyond it (Kirchhoff-Helmholtz), and SPL.

Outside a closed surface ``S`` that encloses every source, with ``n`` pointing away from
the sources and ``G(x, y) = exp(-ik|x - y|) / (4 pi |x - y|)`` (outgoing under
``exp(+i omega t)``), the Kirchhoff-Helmholtz integral gives

.. math::

    p(x) = \oint_S \big[p(y)\,\partial_{n_y} G(x, y) - G(x, y)\,\partial_{n} p(y)\big]\,dS_y,

and, as ``|x| = r -> infinity`` in the direction ``xhat``, ``p ~ exp(-ikr)/r F(xhat)`` with

.. math::

    F(\hat x) = \frac{1}{4\pi}\oint_S \big[i k (\hat x\cdot n)\, p - \partial_n p\big]
    e^{ik\hat x\cdot y}\, dS_y .

This takes the field to a hydrophone at any distance (beyond the paper, which reports
power only). Sound pressure level uses rms: ``20 lg(|p| / sqrt 2 / p_ref)``, ``p_ref =
1 uPa`` in water (ISO 1683), 20 uPa in air.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from skfem import Basis

from ..system.acoustic import AcousticModel, robust_mapping
from .power import normal_derivative

__all__ = [
    "locate_points",
    "pressure_at",
    "kirchhoff_pressure",
    "far_field_pattern",
    "sound_pressure_level_db",
    "WATER_PRESSURE_REFERENCE",
    "AIR_PRESSURE_REFERENCE",
]

#: Reference pressure for SPL in water, Pa (1 uPa).
WATER_PRESSURE_REFERENCE = 1e-6
#: Reference pressure for SPL in air, Pa (20 uPa).
AIR_PRESSURE_REFERENCE = 2e-5


def pressure_at(model: AcousticModel, p: np.ndarray, points: ArrayLike) -> np.ndarray:
    """Pressure (Pa, complex) at ``points`` (3, n) in the fluid (interpolated in
    ``model.element``, P2 by default).

    Located on a whole-mesh basis of ``model.element`` (same numbering as
    ``model.basis``) with the point-locating mapping of
    :func:`~vibroacoustic.system.acoustic.robust_mapping`;
    scikit-fem's default inverse map fails on curved thin elements.
    """
    pts = np.asarray(points, dtype=float).reshape(3, -1)
    basis = Basis(model.mesh, model.element, intorder=1,
                  mapping=robust_mapping(model.mesh, strict=False))
    if basis.N != model.n_dofs:
        raise ValueError(f"pressure numbering {model.n_dofs} != whole-mesh "
                         f"P{model.element_order} {basis.N}")
    return np.asarray(basis.probes(pts) @ np.asarray(p)[:basis.N])


def locate_points(model: AcousticModel, points: ArrayLike) -> np.ndarray:
    """The element of ``model.mesh`` that holds each of ``points`` (3, n), ``-1`` for a
    point outside the mesh (located with the mapping :func:`pressure_at` uses)."""
    pts = np.asarray(points, dtype=float).reshape(3, -1)
    finder = model.mesh.element_finder(mapping=robust_mapping(model.mesh, strict=False))
    cells = np.full(pts.shape[1], -1, dtype=np.int64)
    for i in range(pts.shape[1]):
        try:
            cells[i] = int(np.asarray(finder(*pts[:, i:i + 1])).ravel()[0])
        except ValueError:  # scikit-fem: "Point is outside of the mesh."
            pass
    return cells


def _surface_data(model: AcousticModel, p: np.ndarray, boundary: str):
    mesh = model.mesh
    facets = (mesh.boundaries or {}).get(boundary)
    if facets is None or not hasattr(facets, "ori"):
        raise ValueError(f"boundary={boundary!r} must be an oriented surface group of the mesh "
                         "(normals away from the sources)")
    fb, value, dpdn = normal_derivative(model, p, facets)
    return np.asarray(fb.global_coordinates()), fb.normals, value, dpdn, fb.dx


def kirchhoff_pressure(model: AcousticModel, p: np.ndarray, boundary: str, points: ArrayLike,
                       omega: float) -> np.ndarray:
    """Pressure (Pa) at ``points`` (3, n) outside the closed surface ``boundary``."""
    y, n, ps, dpdn, dx = _surface_data(model, p, boundary)
    k = omega / model.fluid.sound_speed
    pts = np.asarray(points, dtype=float).reshape(3, -1)
    out = np.zeros(pts.shape[1], dtype=complex)
    for i in range(pts.shape[1]):
        d = pts[:, i, None, None] - y  # x - y
        dist = np.linalg.norm(d, axis=0)
        g = np.exp(-1j * k * dist) / (4 * np.pi * dist)
        # d/dn_y G = grad_y G . n = (ik + 1/dist) G (x - y).n / dist
        dg = (1j * k + 1.0 / dist) * g * np.einsum("ijk,ijk->jk", d, n) / dist
        out[i] = np.sum((ps * dg - g * dpdn) * dx)
    return out


def far_field_pattern(model: AcousticModel, p: np.ndarray, boundary: str,
                      directions: ArrayLike, omega: float) -> np.ndarray:
    """``F(xhat)`` (Pa m) with ``p ~ F exp(-ikr) / r`` far away, for unit ``directions``
    (3, n)."""
    y, n, ps, dpdn, dx = _surface_data(model, p, boundary)
    k = omega / model.fluid.sound_speed
    dirs = np.asarray(directions, dtype=float).reshape(3, -1)
    dirs = dirs / np.linalg.norm(dirs, axis=0)
    out = np.zeros(dirs.shape[1], dtype=complex)
    for i in range(dirs.shape[1]):
        e = dirs[:, i, None, None]
        phase = np.exp(1j * k * np.sum(e * y, axis=0))
        xn = np.sum(e * n, axis=0)
        out[i] = np.sum((1j * k * xn * ps - dpdn) * phase * dx) / (4 * np.pi)
    return out


def sound_pressure_level_db(pressure: ArrayLike,
                            reference: float = WATER_PRESSURE_REFERENCE) -> np.ndarray:
    """``20 lg(|p| / sqrt(2) / p_ref)`` dB of pressure amplitudes ``p`` (rms level)."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(np.asarray(pressure)) / np.sqrt(2.0) / reference)
