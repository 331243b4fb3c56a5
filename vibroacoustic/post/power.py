r"""Radiated sound power (Eq. 22): through the wet surface and through a closed surface.

``W = 1/2 Re \oint p \overline{v_n} dS`` with amplitudes (not rms), ``v_n`` along the normal
that leaves the enclosed sources:

* on the wet surface ``v_n = i omega u . n`` (``n`` from the structure into the fluid);
* on a prescribed-velocity wall ``v_n`` as given to
  :meth:`~vibroacoustic.system.acoustic.AcousticModel.normal_velocity_load`;
* on a closed surface in the fluid, momentum gives ``v = -grad p / (i omega rho)`` and
  ``W = Im \oint p \overline{\partial_n p} dS / (2 omega rho)``: a check that needs no
  structure (and the gradient is one order less accurate than ``p``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from skfem import FacetBasis

from ..system.acoustic import AcousticModel, robust_mapping
from ..system.coupled import CoupledModel

__all__ = ["wet_surface_power", "prescribed_velocity_power", "closed_surface_power",
           "normal_derivative"]


def wet_surface_power(model: CoupledModel, x: np.ndarray, omega: float) -> float:
    """``1/2 Re \\int_Gamma p conj(i omega u.n) dS`` on the coupled model's wet surface, W.

    ``x`` is the joint ``[u; p]`` solution at ``omega`` (rad/s).
    """
    u, p = model.split(np.asarray(x))
    ub = model.wet_surface_basis()
    pb = FacetBasis(model.structure.mesh, model.acoustic.element, facets=model.wet_facets,
                    intorder=model.acoustic.intorder, mapping=robust_mapping(model.structure.mesh))
    uh = np.asarray(ub.interpolate(u[:ub.N]))  # (3, facets, points)
    ph = np.asarray(pb.interpolate(p[:pb.N]))
    vn = 1j * omega * np.einsum("ijk,ijk->jk", uh, ub.normals)
    return 0.5 * float(np.real(np.sum(ph * np.conj(vn) * ub.dx)))


def prescribed_velocity_power(model: AcousticModel, p: np.ndarray, boundary: str,
                              normal_velocity: complex | Callable[[np.ndarray, np.ndarray],
                                                                  np.ndarray]) -> float:
    """``1/2 Re \\int p conj(v_n) dS`` on a wall with prescribed ``v_n`` (along the
    normal into the fluid, as for the load), W."""
    fb = model.facet_basis(boundary)
    n_into = -fb.normals
    xq = np.asarray(fb.global_coordinates())
    vn = (np.asarray(normal_velocity(xq, n_into)) if callable(normal_velocity)
          else complex(normal_velocity) * np.ones(fb.dx.shape))
    ph = np.asarray(fb.interpolate(np.asarray(p)[:fb.N]))
    return 0.5 * float(np.real(np.sum(ph * np.conj(vn) * fb.dx)))


def closed_surface_power(model: AcousticModel, p: np.ndarray, boundary: str,
                         omega: float) -> float:
    """Power through the closed surface group ``boundary`` in the fluid, W.

    The surface's normals must point away from the sources (the loader orients it so
    when ``normal_from`` names the inside, as :func:`geometry.spheres.sphere_normal_from`
    does); the gradient is taken in the element the normal leaves.
    """
    mesh = model.mesh
    facets = (mesh.boundaries or {}).get(boundary)
    if facets is None:
        raise ValueError(f"boundary={boundary!r} is not in the mesh: it has "
                         f"{sorted(mesh.boundaries or {})}")
    if not hasattr(facets, "ori"):
        raise ValueError(f"boundary={boundary!r} has no orientation: load the mesh with a "
                         "normal_from rule for it, so its normals leave the sources")
    model.facets(boundary)  # touches the fluid
    fb, value, dpdn = normal_derivative(model, p, facets)
    return float(np.imag(np.sum(value * np.conj(dpdn) * fb.dx))
                 / (2.0 * omega * model.fluid.density))


def normal_derivative(model: AcousticModel, p: np.ndarray, facets):
    """``(facet basis, p, d p / d n)`` at the quadrature points of oriented ``facets``;
    ``d p / d n`` is the mean of the two sides' gradients where both are fluid (the P2
    gradient jumps across facets; the mean halves the error of either side on these
    meshes: 0.07 dB -> see the tests)."""
    mesh = model.mesh
    p = np.asarray(p)
    sides = []
    for side in (0, 1):
        fb = FacetBasis(mesh, model.element, facets=facets, intorder=model.intorder,
                        mapping=robust_mapping(mesh), side=side)
        if side == 1 and not np.all(model.element_mask[fb.tind]):
            break
        sides.append(fb)
    fields = [fb.interpolate(p[:fb.N]) for fb in sides]
    fb = sides[0]
    dpdn = sum(np.einsum("ijk,ijk->jk", f.grad, fb.normals) for f in fields) / len(fields)
    return fb, np.asarray(fields[0]), dpdn
