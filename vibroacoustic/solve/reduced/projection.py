"""The Galerkin projection of a reduced sweep: ``V^H A_q V``, ``V^H b`` and the sketched
residual terms, grown column by column, and the scalings of rows and unknowns.

Used by :func:`vibroacoustic.solve.reduced.reduced_sweep`; the products with the basis are
done once per new block of columns, on only the rows each term touches.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..._threads import single_blas_thread
from ...system.affine import AffineOperator
from .products import sparse_times

__all__ = ["Projection", "row_scaling", "unknown_scaling"]


class Projection:
    """Reduced terms ``V^H A_q V``, ``V^H b`` and their sketches, grown column by column.

    ``b`` is one right-hand side ``(n,)`` or ``k`` of them ``(n, k)``; the reduced
    right-hand side ``V^H b`` and its sketch ``S D b`` have the same trailing shape.
    """

    def __init__(self, operator: AffineOperator, rhs: np.ndarray, row_scale: np.ndarray,
                 sketch: sp.csr_matrix) -> None:
        self.operator, self.rhs = operator, rhs
        self.n_terms = len(operator.matrices)
        # A_q^H per term, or None where A_q is Hermitian (most terms: stiffness and mass
        # blocks, real and symmetric); then V^H A_q V is Hermitian too and its new rows
        # are the conjugate transpose of its new columns, which halves the sparse products.
        # A real A_q^H is a transposed view of A_q (no copy of the largest terms).
        self.adjoints = [None if _is_hermitian(m) else (m.conj() if m.dtype.kind == "c" else m).T
                         for m in operator.matrices]
        # Rows where each A_q has entries (PML and fluid terms touch a fraction of the
        # unknowns): the dense products with the basis need only those rows of A_q N.
        # Terms with the same rows share one gather of the basis rows.
        groups: dict[bytes, list[int]] = {}
        rows = [_stored_rows(m) for m in operator.matrices]
        for q_, r in enumerate(rows):
            groups.setdefault(b"all" if isinstance(r, slice) else r.tobytes(), []).append(q_)
        # The rows of A_q^H with entries are the columns of A_q with entries.
        self.adjoint_rows = [None if a is None else _stored_rows(m, columns=True)
                             for m, a in zip(operator.matrices, self.adjoints)]
        self.scaled_sketch = sketch @ sp.diags(row_scale)  # S D
        # (rows, the sketch's columns on those rows, the terms)
        self.row_groups = []
        for members in groups.values():
            r = rows[members[0]]
            columns = self.scaled_sketch if isinstance(r, slice) else self.scaled_sketch[:, r]
            self.row_groups.append((r, columns, members))
        self.sketched_rhs = self.scaled_sketch @ rhs
        n = rhs.shape[0]
        self.basis = np.zeros((n, 0), dtype=complex)
        self.reduced = np.zeros((self.n_terms, 0, 0), dtype=complex)
        self.reduced_rhs = np.zeros((0,) + rhs.shape[1:], dtype=complex)
        self.sketched = np.zeros((self.n_terms, sketch.shape[0], 0), dtype=complex)

    @property
    def size(self) -> int:
        return self.basis.shape[1]

    def state(self) -> dict[str, np.ndarray]:
        """The arrays that :meth:`restore` needs (for a checkpoint)."""
        return {"basis": self.basis, "reduced": self.reduced,
                "reduced_rhs": self.reduced_rhs, "sketched": self.sketched}

    def restore(self, state: dict[str, Any]) -> None:
        """Put back a :meth:`state` saved from a projection of the same system."""
        n_terms, sketch_rows = self.n_terms, self.scaled_sketch.shape[0]
        k = state["basis"].shape[1]
        shapes = {"basis": (self.rhs.shape[0], k), "reduced": (n_terms, k, k),
                  "reduced_rhs": (k,) + self.rhs.shape[1:],
                  "sketched": (n_terms, sketch_rows, k)}
        for name, shape in shapes.items():
            if state[name].shape != shape:
                raise ValueError(f"checkpointed {name} has shape {state[name].shape}, "
                                 f"expected {shape}: the checkpoint is not of this system")
        self.basis, self.reduced = state["basis"], state["reduced"]
        self.reduced_rhs, self.sketched = state["reduced_rhs"], state["sketched"]

    def extend(self, vectors: np.ndarray, drop: float = 1e-12) -> int:
        """Orthonormalise ``vectors`` against the basis and add them; return how many.

        Block Gram-Schmidt twice, then a column-pivoted QR of the remainder: a direction
        shorter than ``drop`` times the longest input column is dropped.
        """
        old = self.basis
        w = np.array(vectors, dtype=complex)
        longest = np.linalg.norm(w, axis=0).max()
        for _ in range(2):
            if old.shape[1]:
                w -= old @ _adjoint_times(old, w)
        q, r, _ = scipy.linalg.qr(w, mode="economic", pivoting=True)
        keep = np.abs(np.diag(r)) > drop * longest
        if not np.any(keep):
            return 0
        block = q[:, keep]
        if old.shape[1]:
            block -= old @ _adjoint_times(old, block)
            block, _ = np.linalg.qr(block)
        k_old, k_new = old.shape[1], block.shape[1]
        k = k_old + k_new
        reduced = np.zeros((self.n_terms, k, k), dtype=complex)
        reduced[:, :k_old, :k_old] = self.reduced
        sketched = np.zeros((self.n_terms, self.sketched.shape[1], k), dtype=complex)
        sketched[:, :, :k_old] = self.sketched
        matrices = self.operator.matrices
        # V^H P as conj(V^T conj(P)), as in _adjoint_times.
        for rows, row_sketch, members in self.row_groups:
            old_rows, block_rows = old[rows], block[rows]
            for q_ in members:
                product = sparse_times(matrices[q_], block)[rows]     # A_q N, stored rows
                conj_product = product.conj()
                reduced[q_, :k_old, k_old:] = (old_rows.T @ conj_product).conj()
                reduced[q_, k_old:, k_old:] = (block_rows.T @ conj_product).conj()
                sketched[q_, :, k_old:] = sparse_times(row_sketch, product)
                adjoint = self.adjoints[q_]
                if adjoint is None:                  # N^H A_q V_old = (V_old^H A_q N)^H
                    reduced[q_, k_old:, :k_old] = reduced[q_, :k_old, k_old:].conj().T
                else:                                # (V_old^H A_q^H N)^H
                    adj_rows = self.adjoint_rows[q_]
                    adj_product = sparse_times(adjoint, block)[adj_rows]
                    reduced[q_, k_old:, :k_old] = (old[adj_rows].T @ adj_product.conj()).T
            del old_rows, block_rows
        self.reduced, self.sketched = reduced, sketched
        self.basis = np.column_stack([old, block])
        self.reduced_rhs = _adjoint_times(self.basis, self.rhs)
        return k_new

    def solve(self, theta: np.ndarray, chunk: int = 64) -> tuple[np.ndarray, np.ndarray]:
        """Reduced coordinates and the sketched relative residual at the frequencies whose
        coefficient values ``f_q(omega)`` are the rows of ``theta`` (n_f, Q).

        Returns
        -------
        coordinates : ndarray, shape (m, n_f), or (m, k, n_f) for ``k`` right-hand sides
            ``y`` (``m`` the basis size).
        indicator : ndarray, shape (n_f,), or (k, n_f)
            ``||S D (b_j - A V y_j)|| / (||S D b_j|| + sum_q |f_q| ||S D A_q V y_j||)``
            per right-hand side ``j``.
        """
        return self._solve(theta, None, chunk)

    def indicator(self, theta: np.ndarray, coordinates: np.ndarray, chunk: int = 64
                  ) -> np.ndarray:
        """The sketched relative residual of given reduced ``coordinates`` (as returned by
        :meth:`solve`, e.g. from a further reduction of the projected system) at the rows
        of ``theta``: shape (n_f,), or (k, n_f)."""
        return self._solve(theta, coordinates, chunk)[1]

    def _solve(self, theta: np.ndarray, given: np.ndarray | None, chunk: int
               ) -> tuple[np.ndarray, np.ndarray]:
        k, n_f = self.size, theta.shape[0]
        columns = 1 if self.rhs.ndim == 1 else self.rhs.shape[1]
        coords = np.zeros((k, columns, n_f), dtype=complex)
        if given is not None:
            coords[:] = np.asarray(given).reshape(k, columns, n_f)
        indicator = np.zeros((columns, n_f))
        sketched_rhs = self.sketched_rhs.reshape(self.sketched_rhs.shape[0], columns).T
        sketched_norms = [np.linalg.norm(column) for column in sketched_rhs]
        reduced_rhs = self.reduced_rhs.reshape(k, columns)
        flat = self.reduced.reshape(self.n_terms, k * k)
        # Small batched solves: BLAS threads only cost here (vibroacoustic._threads).
        with single_blas_thread():
            for lo in range(0, n_f, chunk):
                t = theta[lo:lo + chunk]                               # (c, Q)
                if given is None:
                    matrices = (t @ flat).reshape(t.shape[0], k, k)
                    rhs = np.broadcast_to(reduced_rhs, (t.shape[0], k, columns))
                    y_all = np.linalg.solve(matrices, rhs)             # (c, k, columns)
                    coords[:, :, lo:lo + chunk] = y_all.transpose(1, 2, 0)
                else:
                    y_all = coords[:, :, lo:lo + chunk].transpose(2, 0, 1)
                for j in range(columns):
                    y = y_all[..., j]                                  # (c, k)
                    terms = np.einsum("fq,qsk,fk->fqs", t, self.sketched, y, optimize=True)
                    residual = sketched_rhs[j][None, :] - terms.sum(axis=1)
                    # Normwise backward error: the residual over the size of what cancels.
                    scale = sketched_norms[j] + np.linalg.norm(terms, axis=2).sum(axis=1)
                    indicator[j, lo:lo + chunk] = np.linalg.norm(residual, axis=1) / scale
        if self.rhs.ndim == 1:
            return np.ascontiguousarray(coords[:, 0]), indicator[0]
        return coords, indicator


def _adjoint_times(basis: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``basis^H x`` as ``conj(basis^T conj(x))``: conjugates the thin ``x``, never a copy
    of the ``n x k`` basis."""
    return (basis.T @ x.conj()).conj()


def _stored_rows(matrix: sp.csr_matrix, columns: bool = False) -> np.ndarray | slice:
    """Indices of the rows (or columns) with stored entries, or ``slice(None)`` when that
    is most of them."""
    n = matrix.shape[1 if columns else 0]
    counts = np.bincount(matrix.indices, minlength=n) if columns else np.diff(matrix.indptr)
    touched = np.flatnonzero(counts)
    return slice(None) if touched.size > 0.9 * n else touched


def _is_hermitian(matrix: sp.spmatrix, rtol: float = 1e-12, floor: float = 1e-14) -> bool:
    """``A == A^H`` to rounding: ``|A_ij - conj(A_ji)| <= rtol (|A_ij| + |A_ji|) + floor
    max|A|`` for every entry.

    Assembled stiffness and mass blocks are symmetric up to the rounding of their
    quadrature (measured 1e-16 of the largest entry on the glider); a loss factor's
    imaginary part (about 1e-5 of the largest entry for the rubber) or a coupling block
    is far above both bounds.
    """
    m = sp.csr_matrix(matrix)
    if m.shape[0] != m.shape[1] or m.nnz == 0:
        return m.shape[0] == m.shape[1]
    adjoint = sp.csr_matrix(m.conj().T)
    excess = abs(m - adjoint) - rtol * (abs(m) + abs(adjoint))
    return bool(excess.max() <= floor * abs(m).max())


def unknown_scaling(matrix: sp.csr_matrix) -> np.ndarray:
    """``|A_jj|^(-1/2)``, from the row norm where the diagonal is zero."""
    diagonal = np.abs(matrix.diagonal())
    rows = 1.0 / row_scaling(matrix)
    diagonal = np.where(diagonal > 1e-12 * rows, diagonal, rows)
    return 1.0 / np.sqrt(diagonal)


def row_scaling(matrix: sp.csr_matrix) -> np.ndarray:
    """Inverse Euclidean norm of each row (1 for an empty row)."""
    m = sp.csr_matrix(matrix)
    norms = np.sqrt(np.asarray(abs(m).power(2).sum(axis=1)).ravel())
    norms[norms == 0.0] = 1.0
    return 1.0 / norms
