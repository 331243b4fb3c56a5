r"""Preconditioners ``P ~ A^{-1}`` of the iterative path, built from arrays only.

Each takes matrices, vectors and sizes (no model objects), so that it can serve any
assembled system; :mod:`.factories` extracts those arrays from the system models.

* :class:`Preconditioner`: the interface, ``apply(r) -> z ~ A^{-1} r`` with set-up and
  application statistics;
* :class:`AMGPreconditioner`: one cycle of a pyamg smoothed-aggregation hierarchy
  (Vanek, Mandel & Brezina 1996), real or complex, with near-null-space candidates and
  BSR blocks;
* :class:`SparseLUPreconditioner`: an exact solve with a small matrix;
* :class:`BlockTriangularPreconditioner`: block Gauss-Seidel for a 2 x 2 block matrix;
* :class:`ScaledPreconditioner`: a preconditioner of ``A`` reused for ``diag(r) A diag(c)``.

The shifted operators these are built on for elasticity and Helmholtz are in
:mod:`.shifted`.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike

from ._matrices import as_square, sparse_bytes

if TYPE_CHECKING:
    from ..._types import MatrixLike

__all__ = [
    "AMGPreconditioner",
    "BlockTriangularPreconditioner",
    "Preconditioner",
    "ScaledPreconditioner",
    "SparseLUPreconditioner",
]


class Preconditioner:
    """An approximation of ``A^{-1}``: :meth:`apply` returns ``z ~ A^{-1} r``.

    Attributes
    ----------
    shape : tuple of int
    setup_time_s : float
        Wall time of the set-up (AMG hierarchy, factorisations of small blocks), s.
    n_applications : int
    apply_time_s : float
        Total wall time spent in :meth:`apply`, s.
    """

    kind = "preconditioner"

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.setup_time_s = 0.0
        self.n_applications = 0
        self.apply_time_s = 0.0

    def _apply(self, r: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def apply(self, r: ArrayLike) -> np.ndarray:
        """``z ~ A^{-1} r`` for one vector ``r`` of shape ``(n,)`` (complex result)."""
        v = np.asarray(r)
        if v.shape != (self.shape[0],):
            raise ValueError(f"r.shape={v.shape} is not allowed: must be ({self.shape[0]},)")
        start = time.perf_counter()
        z = self._apply(v.astype(complex, copy=False))
        self.apply_time_s += time.perf_counter() - start
        self.n_applications += 1
        return z

    def as_linear_operator(self) -> spla.LinearOperator:
        """The preconditioner as a complex :class:`scipy.sparse.linalg.LinearOperator`."""
        return spla.LinearOperator(self.shape, matvec=self.apply, dtype=complex)

    @property
    def memory_bytes(self) -> int:
        """Bytes held by the set-up (matrices of the hierarchy, factors)."""
        return 0

    @property
    def metadata(self) -> dict[str, Any]:
        """Kind, set-up time, applications and memory, for result files."""
        return {"kind": self.kind, "n": self.shape[0],
                "setup_time_s": round(self.setup_time_s, 6),
                "n_applications": self.n_applications,
                "apply_time_s": round(self.apply_time_s, 6),
                "memory_bytes": int(self.memory_bytes)}


class AMGPreconditioner(Preconditioner):
    """One cycle of a pyamg smoothed-aggregation hierarchy built on ``matrix``.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
        The matrix the hierarchy approximates (e.g. a shifted operator); real or complex.
    near_null_space : array, (n, k), optional
        Candidate near-null-space vectors ``B`` (default the constant vector): the six
        rigid-body modes for elasticity.
    blocksize : int, optional
        Unknowns per node (3 for 3-D elasticity with interleaved x, y, z): the matrix is
        converted to BSR with square blocks of this size, and aggregation works on nodes.
        ``n`` must be a multiple of it.
    real : bool, optional
        Build the hierarchy on the real part of ``matrix`` and apply it to the real and
        imaginary parts of ``r`` separately (two real cycles: half the memory of a
        complex hierarchy).
    symmetry : {"symmetric", "hermitian", "nonsymmetric"}, optional
        Passed to pyamg; ``"symmetric"`` (default) is right for real symmetric and complex
        symmetric (non-Hermitian) matrices such as ``K - s omega^2 M``.
    cycle : {"V", "W", "F", "AMLI"}, optional
    **options
        Further keyword arguments of :func:`pyamg.smoothed_aggregation_solver` (e.g.
        ``max_coarse``, ``strength``, ``smooth``).

    Attributes
    ----------
    hierarchy : pyamg.multilevel.MultilevelSolver
    """

    kind = "amg-sa"

    def __init__(self, matrix: MatrixLike, *, near_null_space: ArrayLike | None = None,
                 blocksize: int = 1, real: bool = False, symmetry: str = "symmetric",
                 cycle: str = "V", **options: Any) -> None:
        import pyamg

        a = as_square(matrix)
        super().__init__(a.shape)
        n = a.shape[0]
        if isinstance(blocksize, bool) or not isinstance(blocksize, (int, np.integer)) \
                or blocksize < 1 or n % blocksize:
            raise ValueError(f"blocksize={blocksize!r} is not allowed: must be a positive "
                             f"integer dividing n={n}")
        if symmetry not in ("symmetric", "hermitian", "nonsymmetric"):
            raise ValueError(f"symmetry={symmetry!r} is not allowed: must be 'symmetric', "
                             "'hermitian' or 'nonsymmetric'")
        if cycle not in ("V", "W", "F", "AMLI"):
            raise ValueError(f"cycle={cycle!r} is not allowed: must be 'V', 'W', 'F' or 'AMLI'")
        b = None
        if near_null_space is not None:
            b = np.asarray(near_null_space)
            if b.ndim == 1:
                b = b[:, None]
            if b.ndim != 2 or b.shape[0] != n or b.shape[1] == 0:
                raise ValueError(f"near_null_space.shape={np.shape(near_null_space)} is not "
                                 f"allowed: must be ({n}, k) with k >= 1")
            if not np.all(np.isfinite(b)):
                raise ValueError("near_null_space has NaN or infinite entries: not allowed")
        self.real = bool(real)
        self.blocksize = int(blocksize)
        self.cycle = cycle
        self.symmetry = symmetry
        start = time.perf_counter()
        work = a.real.tocsr() if (self.real and a.dtype.kind == "c") else a
        if self.real and b is not None:
            b = np.ascontiguousarray(b.real, dtype=float)
        elif b is not None:
            b = np.ascontiguousarray(b, dtype=work.dtype)
        if self.blocksize > 1:
            work = sp.bsr_matrix(work, blocksize=(self.blocksize, self.blocksize))
        try:
            self.hierarchy = pyamg.smoothed_aggregation_solver(work, B=b, symmetry=symmetry,
                                                               **options)
        except (ValueError, np.linalg.LinAlgError) as err:
            raise RuntimeError(
                f"pyamg smoothed aggregation set-up failed on the {n} x {n} matrix "
                f"(blocksize={blocksize}, near-null-space vectors: "
                f"{'constant' if b is None else b.shape[1]}): {err}. Scalar aggregation of an "
                "elasticity matrix fails this way: give the rigid-body modes and blocksize=3"
            ) from err
        self._m = self.hierarchy.aspreconditioner(cycle=cycle)
        self._real_work = work.dtype.kind == "f"
        self.setup_time_s = time.perf_counter() - start
        self.options = {"blocksize": self.blocksize, "real": self.real, "symmetry": symmetry,
                        "cycle": cycle, "near_null_space": 0 if b is None else int(b.shape[1]),
                        **{k: repr(v) for k, v in options.items()}}

    def _apply(self, r: np.ndarray) -> np.ndarray:
        if self._real_work:
            z = np.asarray(self._m @ np.ascontiguousarray(r.real), dtype=complex)
            if np.any(r.imag):
                z += 1j * np.asarray(self._m @ np.ascontiguousarray(r.imag))
            return z
        return np.asarray(self._m @ r, dtype=complex)

    @property
    def memory_bytes(self) -> int:
        total = 0
        for level in self.hierarchy.levels:
            for attr in ("A", "P", "R"):
                total += sparse_bytes(getattr(level, attr, None))
        return total

    @property
    def metadata(self) -> dict[str, Any]:
        h = self.hierarchy
        return {**super().metadata, "options": self.options, "levels": len(h.levels),
                "sizes": [int(level.A.shape[0]) for level in h.levels],
                "operator_complexity": round(float(h.operator_complexity()), 4),
                "grid_complexity": round(float(h.grid_complexity()), 4)}


class SparseLUPreconditioner(Preconditioner):
    """An exact solve with a small matrix (SciPy SuperLU), e.g. a Schur-complement
    approximation on a few thousand pressure unknowns."""

    kind = "sparse-lu"

    def __init__(self, matrix: MatrixLike) -> None:
        a = as_square(matrix)
        super().__init__(a.shape)
        start = time.perf_counter()
        self._lu = spla.splu(a.tocsc().astype(complex))
        self.setup_time_s = time.perf_counter() - start
        self._bytes = int((self._lu.L.nnz + self._lu.U.nnz) * 20)

    def _apply(self, r: np.ndarray) -> np.ndarray:
        return self._lu.solve(r)

    @property
    def memory_bytes(self) -> int:
        return self._bytes


class BlockTriangularPreconditioner(Preconditioner):
    r"""Block Gauss-Seidel for a 2 x 2 block matrix ``[[A11, A12], [A21, A22]]``.

    With ``P_1 ~ A11^{-1}`` and ``P_2 ~ A22^{-1}``, ``lower=True`` (default: first block
    first) applies

    .. math:: z_1 = P_1 r_1, \qquad z_2 = P_2 (r_2 - A_{21} z_1),

    and ``lower=False`` applies ``z_2 = P_2 r_2``, ``z_1 = P_1 (r_1 - A_{12} z_2)``.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
        The whole matrix; only its off-diagonal block is used.
    split : int
        Size of the first block (``0 < split < n``).
    first, second : Preconditioner
        For the diagonal blocks, of sizes ``split`` and ``n - split``.
    lower : bool, optional
    """

    kind = "block-triangular"

    def __init__(self, matrix: MatrixLike, split: int, first: Preconditioner,
                 second: Preconditioner, *, lower: bool = True) -> None:
        a = as_square(matrix)
        n = a.shape[0]
        super().__init__(a.shape)
        if isinstance(split, bool) or not isinstance(split, (int, np.integer)) \
                or not 0 < split < n:
            raise ValueError(f"split={split!r} is not allowed: must be an integer in (0, {n})")
        for name, p, size in (("first", first, split), ("second", second, n - split)):
            if not isinstance(p, Preconditioner):
                raise ValueError(f"{name}={p!r} is not allowed: must be a Preconditioner")
            if p.shape[0] != size:
                raise ValueError(f"{name}.shape={p.shape} is not allowed: the block has "
                                 f"{size} unknowns")
        self.split = int(split)
        self.first, self.second = first, second
        self.lower = bool(lower)
        self._off = (a[split:, :split] if lower else a[:split, split:]).tocsr()
        self.setup_time_s = first.setup_time_s + second.setup_time_s

    def _apply(self, r: np.ndarray) -> np.ndarray:
        s = self.split
        z = np.empty(r.shape, dtype=complex)
        if self.lower:
            z[:s] = self.first.apply(r[:s])
            z[s:] = self.second.apply(r[s:] - self._off @ z[:s])
        else:
            z[s:] = self.second.apply(r[s:])
            z[:s] = self.first.apply(r[:s] - self._off @ z[s:])
        return z

    @property
    def memory_bytes(self) -> int:
        return self.first.memory_bytes + self.second.memory_bytes + sparse_bytes(self._off)

    @property
    def metadata(self) -> dict[str, Any]:
        return {**super().metadata, "split": self.split, "lower": self.lower,
                "first": self.first.metadata, "second": self.second.metadata}


class ScaledPreconditioner(Preconditioner):
    r"""A preconditioner of ``A`` reused for the scaled matrix ``diag(r) A diag(c)``:

    .. math:: \big(\operatorname{diag}(r) A \operatorname{diag}(c)\big)^{-1}
              \approx \operatorname{diag}(c)^{-1} P \operatorname{diag}(r)^{-1}.

    The reduced sweep (:func:`vibroacoustic.solve.reduced.reduced_sweep`) solves the
    symmetrically scaled ``D A D`` (``D = |diag A|^{-1/2}``); a preconditioner built on
    the unscaled ``A`` (with its physical rigid-body modes and masses) serves it as
    ``ScaledPreconditioner(P, D, D)``.

    Parameters
    ----------
    preconditioner : Preconditioner
        ``P ~ A^{-1}``.
    row_scale, column_scale : array, (n,)
        ``r`` and ``c``, non-zero.
    """

    kind = "scaled"

    def __init__(self, preconditioner: Preconditioner, row_scale: ArrayLike,
                 column_scale: ArrayLike) -> None:
        if not isinstance(preconditioner, Preconditioner):
            raise ValueError(f"preconditioner={preconditioner!r} is not allowed: must be a "
                             "Preconditioner")
        super().__init__(preconditioner.shape)
        n = self.shape[0]
        scales = []
        for name, value in (("row_scale", row_scale), ("column_scale", column_scale)):
            v = np.asarray(value)
            if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v == 0):
                raise ValueError(f"{name} of shape {v.shape} is not allowed: must be ({n},), "
                                 "finite and non-zero")
            scales.append(v)
        self.inner = preconditioner
        self._r, self._c = scales
        self.setup_time_s = preconditioner.setup_time_s

    def _apply(self, r: np.ndarray) -> np.ndarray:
        return self.inner.apply(r / self._r) / self._c

    @property
    def memory_bytes(self) -> int:
        return self.inner.memory_bytes + self._r.nbytes + self._c.nbytes

    @property
    def metadata(self) -> dict[str, Any]:
        return {**super().metadata, "inner": self.inner.metadata}
