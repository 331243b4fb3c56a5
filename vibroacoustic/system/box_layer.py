"""The box PML's matrices (:mod:`vibroacoustic.physics.box_pml`), for
:class:`~vibroacoustic.system.acoustic.AcousticModel`.

``det J`` gives four mass matrices (``1, beta, beta^2, beta^3``), the diagonal tensor
``Lambda_ii = [1 + 2 beta (sigma_a + sigma_b) / 2 + beta^2 sigma_a sigma_b] / (1 + beta
sigma_i)`` three matrices per interpolation node of ``1 / (1 + beta sigma)`` (each the sum
over the three directions), and the plane-wave condition on the outer walls three more:
the coefficient kinds are the spherical layer's (``pml_mass``, ``pml_radial``,
``pml_i_omega``).
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp
from skfem import Basis, FacetBasis

from ..physics.acoustics import StretchInterpolant, weighted_mass_form
from ..physics.box_pml import BoxPMLProfile
from .affine import I_OMEGA, Coefficient
from .layer_forms import WeightedDirectionalForm, pml_coefficient

__all__ = ["box_layer_terms", "box_termination_terms", "check_box_layer"]

logger = logging.getLogger(__name__)

Terms = list[tuple[Coefficient, sp.spmatrix]]


def box_layer_terms(basis: Basis, pml: BoxPMLProfile, c2: float
                    ) -> tuple[Terms, sp.spmatrix, sp.spmatrix, StretchInterpolant]:
    """The layer's terms on ``basis`` (its elements), the parts with coefficients ``1``
    (none: the tensor is all interpolated) and ``-omega^2`` (``M / c^2``), and the
    interpolant of ``1 / (1 + beta sigma)``."""
    x = np.asarray(basis.global_coordinates())
    w = pml.weights(x)
    interp = StretchInterpolant.fit(0.0, pml.sigma_max, pml.frequency_shift,
                                    pml.stretch_scale, pml.stretch_tolerance)
    m0 = weighted_mass_form.assemble(basis, weight=np.ones(x.shape[1:])) / c2
    terms: Terms = [
        (pml_coefficient(f"-omega^2 alpha^{n}/omega^^{n}", "pml_mass", pml, n),
         weighted_mass_form.assemble(basis, weight=weight) / c2)
        for n, weight in enumerate(w.det, start=1)]
    axes = [WeightedDirectionalForm(basis, np.broadcast_to(np.eye(3)[i][:, None, None],
                                                           x.shape))
            for i in range(3)]
    lagrange = [interp.weights(w.sigma[i]) for i in range(3)]
    factors = (np.ones_like(w.pair_sum), w.pair_sum, w.pair_product)
    for k, qk in enumerate(interp.nodes):
        for m, name in enumerate((f"omega^/(omega^+alpha q_{k})",
                                  f"2 alpha/(omega^+alpha q_{k})",
                                  f"alpha^2/(omega^(omega^+alpha q_{k}))")):
            matrix = sum(axes[i].assemble(lagrange[i][k] * factors[m][i]) for i in range(3))
            terms.append((pml_coefficient(name, "pml_radial", pml, float(qk), m), matrix))
    logger.info("box PML: %d interpolation nodes for sigma in [0, %.4g] 1/s (error %.1e)",
                interp.nodes.size, pml.sigma_max, interp.max_error)
    return terms, sp.csr_matrix(m0.shape), m0, interp


def box_termination_terms(facets: FacetBasis, pml: BoxPMLProfile, sound_speed: float,
                          name: str) -> Terms:
    """Plane-wave condition ``d_n~ p = -ik p`` on the outer walls (facet basis ``facets``
    of the surface group ``name``): ``i omega / c oint s_a s_b p q dS`` with ``s_a, s_b``
    the stretches along the wall (Nanson's formula)."""
    n = np.abs(np.asarray(facets.normals))
    if not np.allclose(n.max(axis=0), 1.0, atol=1e-6):
        raise ValueError(f"pml_outer={name!r} is not on the box layer's outer walls: some of "
                         "its facets are not normal to x, y or z")
    axis = n.argmax(axis=0)  # (facets, points)
    w = pml.weights(np.asarray(facets.global_coordinates()))
    pair_sum = np.take_along_axis(w.pair_sum, axis[None], axis=0)[0]
    pair_product = np.take_along_axis(w.pair_product, axis[None], axis=0)[0]
    c = sound_speed
    return [
        (I_OMEGA, weighted_mass_form.assemble(facets, weight=np.ones_like(pair_sum)) / c),
        (pml_coefficient("i omega alpha/omega^", "pml_i_omega", pml, 1),
         weighted_mass_form.assemble(facets, weight=2.0 * pair_sum) / c),
        (pml_coefficient("i omega (alpha/omega^)^2", "pml_i_omega", pml, 2),
         weighted_mass_form.assemble(facets, weight=pair_product) / c)]


def check_box_layer(pml: BoxPMLProfile, points: np.ndarray) -> None:
    """The layer's vertices ``points`` (3, n) must lie between the two boxes and reach the
    outer walls (to 5 % of ``L``): otherwise the profile is not that of the mesh."""
    slack = 0.05 * pml.thickness
    lo, hi = np.asarray(pml.lower)[:, None], np.asarray(pml.upper)[:, None]
    inside = np.max(np.maximum(lo - points, points - hi), axis=0)  # < 0: inside the box
    outer = np.max(np.maximum(pml.outer_lower[:, None] - points,
                              points - pml.outer_upper[:, None]), axis=0)
    if inside.min() < -slack or outer.max() > slack or outer.max() < -slack:
        raise ValueError(f"the PML elements do not fill the box layer {list(pml.lower)} .. "
                         f"{list(pml.upper)} m, {pml.thickness:.4g} m thick: their vertices "
                         f"reach {-inside.min():.4g} m inside the inner box and "
                         f"{outer.max():.4g} m beyond the outer one; are the profile's "
                         "lower/upper/thickness those of the mesh?")
