r"""Batched element matrices of the split P2 elasticity forms, one subdomain at a time.

The forms of :mod:`vibroacoustic.physics.elasticity` are the definition; this module
assembles the same matrices faster. scikit-fem evaluates a bilinear form once per pair of
local basis functions, 30 x 30 pairs for vector P2, each a sum over elements and quadrature
points. Here every form is a dense contraction of the scalar P2 gradients that scikit-fem's
basis already holds, done for all elements at once by BLAS. With
``u = phi_a e_k`` and ``v = phi_b e_l``, ``G_{ak} = \partial_k \phi_a`` and ``w_q`` the
quadrature weights times ``|det J|``:

.. math::

    S_{ak,bl} = \sum_q w_q\, G_{ak}\, G_{bl},\qquad
    \int \nabla\cdot u\, \nabla\cdot v = S_{ak,bl},\qquad
    \int 2\varepsilon(u):\varepsilon(v) = \delta_{kl} \sum_m S_{am,bm} + S_{al,bk},

.. math::

    \int u\cdot v = \delta_{kl} \sum_q w_q \phi_a \phi_b,\qquad
    \int q_c\, \nabla\cdot u = \sum_q w_q\, \psi_c\, G_{bl},\qquad
    \int p_c q_d = \sum_q w_q\, \psi_c \psi_d,

for the P1 pressure functions ``psi_c`` of the mixed (Taylor-Hood) subdomains. The local
numbering is scikit-fem's (``3 a + k`` for component ``k`` of scalar function ``a``), and
the quadrature, mapping (isoparametric on ``tetra10``) and global numbering are those of the
bases passed in, so the matrices equal the form-by-form assembly to rounding
(``tests/test_elasticity_blocks.py``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTetP1, ElementTetP2, ElementVector

__all__ = ["SubdomainMatrices", "assemble_subdomain_matrices"]

_N_SCALAR = 10  # scalar P2 functions on a tetrahedron
_DIM = 3
# Elements per batch of the element-matrix products: bounds their temporaries to ~70 MB.
_BATCH = 10_000


@dataclass(frozen=True)
class SubdomainMatrices:
    """The material-free matrices of one subdomain (global DOF numbering).

    ``divergence`` is ``None`` for a mixed subdomain, which has ``coupling`` ``B``
    (pressure x displacement) and ``pressure_mass`` instead.
    """

    divergence: sp.csr_matrix | None
    shear: sp.csr_matrix
    mass: sp.csr_matrix
    coupling: sp.csr_matrix | None = None
    pressure_mass: sp.csr_matrix | None = None


def _check_vector_basis(basis: Basis) -> None:
    elem = basis.elem
    if not (isinstance(elem, ElementVector) and isinstance(elem.elem, ElementTetP2)
            and elem.dim == _DIM):
        raise ValueError(f"basis.elem={type(elem).__name__} is not allowed: must be "
                         "ElementVector(ElementTetP2()) in 3-D")


def _check_pressure_basis(pressure_basis: Basis | None, basis: Basis) -> None:
    if pressure_basis is None:
        raise ValueError("pressure_basis=None is not allowed with mixed subdomains")
    if not isinstance(pressure_basis.elem, ElementTetP1):
        raise ValueError(f"pressure_basis.elem={type(pressure_basis.elem).__name__} is not "
                         "allowed: must be ElementTetP1")
    if pressure_basis.X.shape != basis.X.shape or not np.allclose(pressure_basis.X, basis.X):
        raise ValueError("pressure_basis must use basis's quadrature points: build both "
                         "with the same intorder")


def _positions(basis: Basis, elements: np.ndarray, name: str, what: str) -> np.ndarray:
    """Indices into ``basis``'s element list of the mesh elements ``elements``."""
    own = np.arange(basis.mesh.nelements) if basis.tind is None else np.asarray(basis.tind)
    order = None if np.all(own[1:] > own[:-1]) else np.argsort(own, kind="stable")
    pos = np.minimum(np.searchsorted(own, elements, sorter=order), own.size - 1)
    found = pos if order is None else order[pos]
    missing = own[found] != elements
    if np.any(missing):
        raise ValueError(f"subdomain {name!r}: {int(missing.sum())} of its elements are not in "
                         f"the {what}'s elements")
    return found


def _csr(values: np.ndarray, rows: np.ndarray, cols: np.ndarray,
         shape: tuple[int, int]) -> sp.csr_matrix:
    """Sum the element matrices ``values[e, i, j]`` at ``(rows[i, e], cols[j, e])``."""
    n_e, n_r, n_c = values.shape
    r = np.broadcast_to(rows.T[:, :, None], (n_e, n_r, n_c))
    c = np.broadcast_to(cols.T[:, None, :], (n_e, n_r, n_c))
    out = sp.coo_matrix((values.ravel(), (r.ravel(), c.ravel())), shape=shape).tocsr()
    out.sum_duplicates()
    out.eliminate_zeros()
    return out


class _NodeBlockPattern:
    """Sum vector element matrices as 3 x 3 node blocks on the scalar P2 pattern.

    scikit-fem numbers the vector DOFs node by node (``3 s + k`` for component ``k`` of
    scalar DOF ``s``), so the element matrices are 10 x 10 blocks of 3 x 3. Sorting the
    10 x 10 scalar index pairs once, instead of the 30 x 30 vector ones per matrix, is what
    makes this cheaper than a COO-to-CSR conversion per form.
    """

    def __init__(self, vector_dofs: np.ndarray, n_u: int) -> None:
        scalar = vector_dofs[::_DIM] // _DIM
        expected = _DIM * scalar[:, None, :] + np.arange(_DIM)[None, :, None]
        if not np.array_equal(vector_dofs.reshape(_N_SCALAR, _DIM, -1), expected):
            raise RuntimeError("the vector basis does not number its DOFs node by node "
                               "(3 s + k): this scikit-fem version is not supported")
        n_s = n_u // _DIM
        keys = (scalar.T[:, :, None].astype(np.int64) * n_s + scalar.T[:, None, :]).ravel()
        order = np.argsort(keys)
        element, pair = np.divmod(order, _N_SCALAR * _N_SCALAR)
        self._sorted = (element, *np.divmod(pair, _N_SCALAR))
        keys = keys[order]
        first = np.flatnonzero(np.concatenate(([True], keys[1:] != keys[:-1])))
        self.starts = first
        unique = keys[first]
        index = np.int32 if unique.size < np.iinfo(np.int32).max else np.int64
        self.indices = (unique % n_s).astype(index)
        self.indptr = np.searchsorted(unique // n_s, np.arange(n_s + 1)).astype(index)
        self.shape = (n_u, n_u)

    def csr(self, values: np.ndarray) -> sp.csr_matrix:
        """CSR of the summed element matrices ``values`` ``(E, 30, 30)``."""
        n_e = values.shape[0]
        element, a, b = self._sorted
        # One gather straight into sorted (a, b) blocks: values[e, a, :, b, :].
        blocks = values.reshape(n_e, _N_SCALAR, _DIM, _N_SCALAR, _DIM)[element, a, :, b, :]
        summed = np.add.reduceat(blocks, self.starts, axis=0)
        out = sp.bsr_matrix((summed, self.indices, self.indptr), shape=self.shape).tocsr()
        out.eliminate_zeros()
        return out


def _scalar_fields(basis: Basis, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scalar P2 values ``(E, 10, Q)`` and gradients ``(E, 30, Q)`` (row ``3 a + k``)."""
    # Vector function 3a holds phi_a in component 0 (scikit-fem's ElementVector numbering).
    fields = [basis.basis[_DIM * a][0] for a in range(_N_SCALAR)]
    phi = np.stack([np.asarray(f)[0][sel] for f in fields], axis=1)
    grad = np.stack([f.grad[0][:, sel] for f in fields], axis=0)  # (a, k, E, Q)
    grad = np.ascontiguousarray(grad.transpose(2, 0, 1, 3))
    return phi, grad.reshape(sel.size, _N_SCALAR * _DIM, -1)


def _vector_blocks(phi: np.ndarray, grad: np.ndarray, dx: np.ndarray, with_divergence: bool
                   ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
    """Element matrices ``(E, 30, 30)`` of ``a_lambda``, ``a_mu`` and the unit mass."""
    s = np.matmul(grad * dx[:, None, :], grad.transpose(0, 2, 1))
    s5 = s.reshape(dx.shape[0], _N_SCALAR, _DIM, _N_SCALAR, _DIM)
    eye = np.eye(_DIM)[None, None, :, None, :]
    laplace = np.einsum("eambm->eab", s5)[:, :, None, :, None]
    shear = (laplace * eye + s5.transpose(0, 1, 4, 3, 2)).reshape(s.shape)
    scalar_mass = np.matmul(phi * dx[:, None, :], phi.transpose(0, 2, 1))
    mass = (scalar_mass[:, :, None, :, None] * eye).reshape(s.shape)
    return (s if with_divergence else None), shear, mass


def assemble_subdomain_matrices(basis: Basis, groups: Mapping[str, np.ndarray],
                                mixed: Sequence[str] = (),
                                pressure_basis: Basis | None = None
                                ) -> dict[str, SubdomainMatrices]:
    """The split elasticity matrices of every subdomain, in ``basis``'s numbering.

    Parameters
    ----------
    basis : skfem.Basis
        ``ElementVector(ElementTetP2())`` on (at least) every element of ``groups``; its
        quadrature is the one used.
    groups : mapping of str to ndarray
        Mesh element indices per subdomain.
    mixed : sequence of str
        Subdomains in the Taylor-Hood P2/P1 form (no ``divergence``; ``coupling`` and
        ``pressure_mass`` on ``pressure_basis``'s DOFs instead).
    pressure_basis : skfem.Basis, optional
        ``ElementTetP1`` on every element of the mixed subdomains, with the same
        quadrature as ``basis``; required when ``mixed`` is not empty.

    Returns
    -------
    dict of str to SubdomainMatrices
        Real CSR matrices, ``(N_u, N_u)`` with ``N_u = basis.N``; ``coupling`` is
        ``(N_p, N_u)`` and ``pressure_mass`` ``(N_p, N_p)`` with ``N_p = pressure_basis.N``.
    """
    _check_vector_basis(basis)
    unknown = sorted(set(mixed) - set(groups))
    if unknown:
        raise ValueError(f"mixed={list(mixed)!r} names subdomain(s) {unknown} not in groups: "
                         f"it has {sorted(groups)}")
    if mixed:
        _check_pressure_basis(pressure_basis, basis)
    n_u = basis.N
    n_p = 0 if pressure_basis is None else pressure_basis.N
    out: dict[str, SubdomainMatrices] = {}
    for name, elements in groups.items():
        elements = np.asarray(elements)
        is_mixed = name in mixed
        sel = _positions(basis, elements, name, "basis")
        dofs = basis.element_dofs[:, sel]
        pattern = _NodeBlockPattern(dofs, n_u)
        n_e, width = sel.size, _N_SCALAR * _DIM
        uu = {key: np.empty((n_e, width, width)) for key in
              (("shear", "mass") if is_mixed else ("divergence", "shear", "mass"))}
        if is_mixed:
            assert pressure_basis is not None  # _check_pressure_basis raised otherwise
            psel = _positions(pressure_basis, elements, name, "pressure basis")
            pdofs = pressure_basis.element_dofs[:, psel]
            n_psi = pdofs.shape[0]
            coupling = np.empty((n_e, n_psi, width))
            pmass = np.empty((n_e, n_psi, n_psi))
        for lo in range(0, n_e, _BATCH):
            part = slice(lo, lo + _BATCH)
            phi, grad = _scalar_fields(basis, sel[part])
            dx = basis.dx[sel[part]]
            div, uu["shear"][part], uu["mass"][part] = _vector_blocks(phi, grad, dx,
                                                                     not is_mixed)
            if not is_mixed:
                uu["divergence"][part] = div
                continue
            assert pressure_basis is not None  # is_mixed: checked above
            fields = pressure_basis.basis
            psi = np.stack([np.asarray(f[0])[psel[part]] for f in fields], axis=1)
            wpsi = psi * dx[:, None, :]
            coupling[part] = np.matmul(wpsi, grad.transpose(0, 2, 1))
            pmass[part] = np.matmul(wpsi, psi.transpose(0, 2, 1))
        csr = {key: pattern.csr(values) for key, values in uu.items()}
        if is_mixed:
            out[name] = SubdomainMatrices(None, csr["shear"], csr["mass"],
                                          _csr(coupling, pdofs, dofs, (n_p, n_u)),
                                          _csr(pmass, pdofs, pdofs, (n_p, n_p)))
        else:
            out[name] = SubdomainMatrices(csr["divergence"], csr["shear"], csr["mass"])
    return out
