"""Pieces the spherical and the box PML assemblies share.

* :func:`pml_coefficient`: a coefficient of a registered PML kind with the layer's stretch
  sign and frequency shift as its first parameters;
* :class:`WeightedDirectionalForm`: ``int weight (d . grad p)(d . grad q) dV`` for many
  weights on one basis and one direction field ``d`` (the radial direction of the
  spherical layer, a coordinate axis of the box layer).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis

from ..physics.acoustics import LayerProfile
from .affine import Coefficient

__all__ = ["pml_coefficient", "WeightedDirectionalForm"]


def pml_coefficient(name: str, kind: str, pml: LayerProfile, *parameters: float
                    ) -> Coefficient:
    """A PML coefficient of ``kind``
    (:data:`~vibroacoustic.system.coefficients.COEFFICIENT_KINDS`): the stretch's ``alpha``
    and frequency shift ``omega_s``, then ``parameters``."""
    assert pml.frequency_shift is not None  # PMLProfile.__post_init__ sets the default
    return Coefficient(name, kind=kind, parameters=(pml.alpha, pml.frequency_shift, *parameters))


class WeightedDirectionalForm:
    """:data:`~vibroacoustic.physics.acoustics.radial_stiffness_form` for many weights on
    one basis: the directional derivatives of the local basis functions and the sparsity
    pattern are computed once, each weight then costs one contraction and one
    ``bincount`` (the PML's interpolated factors need three weights per node; equal to the
    form's own assembly to round-off, ``tests/test_pml_map.py``).

    Parameters
    ----------
    basis : skfem.Basis
    rhat : ndarray (3, elements, points)
        The unit direction ``d`` at the quadrature points.
    """

    def __init__(self, basis: Basis, rhat: np.ndarray) -> None:
        self.radial = np.stack([np.einsum("deq,deq->eq", phi[0].grad, rhat)
                                for phi in basis.basis])  # (local dofs, elements, points)
        self.dx = np.asarray(basis.dx)
        dofs = np.asarray(basis.element_dofs)
        n = dofs.shape[0]
        rows = np.broadcast_to(dofs[:, None, :], (n, n, dofs.shape[1])).ravel()
        cols = np.broadcast_to(dofs[None, :, :], (n, n, dofs.shape[1])).ravel()
        pattern = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(basis.N, basis.N))
        pattern.sort_indices()
        self.indptr, self.indices = pattern.indptr, pattern.indices
        keys = (np.repeat(np.arange(basis.N, dtype=np.int64), np.diff(pattern.indptr))
                * basis.N + pattern.indices)
        self.position = np.searchsorted(keys, rows.astype(np.int64) * basis.N + cols)
        self.shape = (basis.N, basis.N)

    def assemble(self, weight: np.ndarray) -> sp.csr_matrix:
        """``int weight (d . grad p)(d . grad q) dV``."""
        local = np.einsum("ieq,jeq,eq->ije", self.radial, self.radial, weight * self.dx)
        data = np.bincount(self.position, weights=local.ravel(), minlength=self.indices.size)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)
