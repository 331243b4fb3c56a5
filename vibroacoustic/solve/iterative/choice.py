r"""Direct or iterative: the memory model of a sparse LU and the choice it drives.

:func:`choose_solver` estimates the peak memory of a sparse LU with the fill model
:func:`estimate_factorization_bytes`, calibrated on MUMPS's measured peaks
(``shared/SOLVERS.md``), and picks the direct solver when it fits in a share
(:data:`DIRECT_MEMORY_FRACTION`) of the memory budget, by default the memory available
now (:func:`vibroacoustic.solve.memory.available_memory_bytes`); where it does not, MUMPS's
own analysis decides whether the factorisation fits out of core (its factors on disk,
:func:`vibroacoustic.solve.direct.mumps_memory_estimates`); else the iterative path, whose
memory :func:`estimate_iterative_bytes` estimates.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ... import _validate as check
from ..memory import available_memory_bytes, out_of_core_folder, out_of_core_free_bytes

if TYPE_CHECKING:
    from ..._types import MatrixLike

__all__ = [
    "DIRECT_MEMORY_FRACTION",
    "ELASTICITY_P2_NNZ_PER_ROW",
    "FILL_CONSTANT",
    "HELMHOLTZ_P2_NNZ_PER_ROW",
    "SolverChoice",
    "choose_solver",
    "estimate_factorization_bytes",
    "estimate_iterative_bytes",
]

logger = logging.getLogger(__name__)

#: ``c`` of the fill model of :func:`estimate_factorization_bytes`. Fitted to MUMPS's
#: measured peaks (``shared/SOLVERS.md``): P2 Helmholtz, n = 148 877, nnz/n = 27.8,
#: 3.4 GB gives c = 2.94; P2 elasticity, n ~ 105 000, nnz/n = 81.6, 4.3 GB gives c = 2.88.
FILL_CONSTANT = 2.9

#: Non-zeros per row of the P2 matrices the fill constant was fitted on: Helmholtz and
#: elasticity on tetrahedra (``shared/SOLVERS.md``); for estimates made before a matrix
#: exists (:mod:`vibroacoustic.models.size_estimate`).
HELMHOLTZ_P2_NNZ_PER_ROW = 27.8
ELASTICITY_P2_NNZ_PER_ROW = 81.6

#: The direct solver is chosen when its estimated memory is at most this share of the
#: available memory (the rest covers MUMPS's workspace, the matrix and the process).
DIRECT_MEMORY_FRACTION = 0.7


def estimate_factorization_bytes(n: int, nnz: int, *, complex_entries: bool = True) -> int:
    r"""Peak memory of a sparse LU of a 3-D finite-element matrix, bytes (fill model).

    .. math:: \text{bytes} = c\; e\; n^{4/3} \Big(\frac{\text{nnz}}{n}\Big)^{2/3},

    with ``e`` = 16 bytes per complex entry (8 real) and ``c`` = :data:`FILL_CONSTANT`.
    Nested dissection of a 3-D mesh with ``N`` nodes gives ``O(N^{4/3})`` factor entries
    (top separator ``N^{2/3}`` squared); with ``b`` unknowns per node (``n = b N``, and
    ``nnz/n`` proportional to ``b`` for one element type) the factor has ``b^2
    (n/b)^{4/3} = b^{2/3} n^{4/3}`` entries, hence the ``(nnz/n)^{2/3}``. Calibrated on
    cube meshes (``shared/SOLVERS.md``, MUMPS with scotch): 149 k-DOF P2 Helmholtz
    3.4 GB and 105 k-DOF P2 elasticity 4.3 GB are both matched within 2 %; the 50.6 k-DOF
    systems are under-predicted (P2 0.79 against 0.9 GB, P1 0.51 against 0.8 GB: a fixed
    process overhead of a few hundred MB that matters only for small systems). Checked
    by ``benchmarks/bench_iterative.py``: the 149 k-DOF cube measured 3.5-3.6 GB (3.36
    estimated), the glider structure 0.43 GB at 26 k and 4.4 GB at 177 k unknowns (0.65
    and 8.9 estimated). Slender domains (a hull) have smaller separators,
    so on them the model errs on the safe side.

    Parameters
    ----------
    n : int
        Unknowns (>= 1).
    nnz : int
        Stored entries of the matrix (>= n).
    complex_entries : bool, optional
    """
    for name, value in (("n", n), ("nnz", nnz)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{name}={value!r} is not allowed: must be an integer >= 1")
    density = max(nnz / n, 1.0)
    entry = 16 if complex_entries else 8
    return int(FILL_CONSTANT * entry * n ** (4.0 / 3.0) * density ** (2.0 / 3.0))


def estimate_iterative_bytes(n: int, nnz: int, *, restart: int = 200,
                             flexible: bool = True) -> int:
    """Memory of the iterative path, bytes: an AMG hierarchy of operator complexity
    about 1.5 on the matrix (complex entries and 32-bit indices, plus the
    prolongators) and ``(restart + 1) n`` complex Krylov vectors (twice for FGMRES)."""
    for name, value in (("n", n), ("nnz", nnz), ("restart", restart)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{name}={value!r} is not allowed: must be an integer >= 1")
    hierarchy = int(2.0 * nnz * (16 + 4))
    return int(hierarchy + (restart + 1) * n * 16 * (2 if flexible else 1))


@dataclass(frozen=True)
class SolverChoice:
    """What :func:`choose_solver` decided, and why.

    Attributes
    ----------
    kind : {"direct", "iterative"}
    n, nnz : int
    direct_bytes : int
        Estimated peak memory of the factorisation (:func:`estimate_factorization_bytes`).
    iterative_bytes : int
        Estimated memory of the iterative path (:func:`estimate_iterative_bytes`).
    memory_bytes : int
        The memory budget the choice was made against.
    reason : str
    out_of_core : bool
        ``kind == "direct"`` with the factors on disk (give ``out_of_core=True`` to
        :func:`~vibroacoustic.solve.direct.factorize`'s MUMPS back-end).
    mumps_bytes : dict or None
        MUMPS's estimates in and out of core, bytes, where its analysis was run.
    """

    kind: str
    n: int
    nnz: int
    direct_bytes: int
    iterative_bytes: int
    memory_bytes: int
    reason: str
    out_of_core: bool = False
    mumps_bytes: dict[str, int] | None = None


def choose_solver(matrix: MatrixLike, *, memory_bytes: int | None = None,
                  fraction: float = DIRECT_MEMORY_FRACTION,
                  out_of_core: bool | str = "auto") -> SolverChoice:
    """Pick the direct (MUMPS, in or out of core) or the iterative path for ``matrix`` by
    memory.

    Direct in core when :func:`estimate_factorization_bytes` is at most ``fraction`` of
    ``memory_bytes`` (default: the memory available now). Where it is not, and
    ``out_of_core`` allows it, MUMPS's symbolic analysis
    (:func:`~vibroacoustic.solve.direct.mumps_memory_estimates`, seconds to a minute on
    the largest glider systems) gives its own estimates: direct out of core when its
    out-of-core peak fits in ``fraction`` of the budget and its in-core figure (about the
    factors written to disk) in the free space of
    :func:`~vibroacoustic.solve.memory.out_of_core_folder`; else iterative. The
    decision and its reason are logged at INFO level.

    Parameters
    ----------
    matrix : sparse matrix, (n, n)
    memory_bytes : int, optional
        Budget, bytes (> 0); default
        :func:`~vibroacoustic.solve.memory.available_memory_bytes`.
    fraction : float, optional
        Share of the budget a factorisation may take, in (0, 1].
    out_of_core : {"auto", True, False}, optional
        ``"auto"`` (default): considered where in core does not fit and python-mumps is
        installed; ``True``: the direct path out of core whatever the estimates (the
        user's choice, reported with them); ``False``: never.

    Returns
    -------
    SolverChoice
    """
    if not sp.issparse(matrix) and not isinstance(matrix, np.ndarray):
        raise ValueError(f"matrix of type {type(matrix).__name__} is not allowed: must be a "
                         "SciPy sparse matrix or a NumPy array")
    shape = matrix.shape
    if len(shape) != 2 or shape[0] != shape[1] or shape[0] == 0:
        raise ValueError(f"matrix.shape={shape} is not allowed: must be square and non-empty")
    n = int(shape[0])
    nnz = int(np.count_nonzero(matrix)) if isinstance(matrix, np.ndarray) else int(matrix.nnz)
    nnz = max(nnz, 1)
    if memory_bytes is None:
        budget = available_memory_bytes()
    else:
        if isinstance(memory_bytes, bool) or not isinstance(memory_bytes, (int, np.integer)) \
                or memory_bytes <= 0:
            raise ValueError(f"memory_bytes={memory_bytes!r} is not allowed: must be an "
                             "integer > 0 (bytes)")
        budget = int(memory_bytes)
    fraction = check.in_interval("fraction", fraction, 0.0, 1.0, closed_low=False)
    if not (isinstance(out_of_core, bool) or out_of_core == "auto"):
        raise ValueError(f"out_of_core={out_of_core!r} is not allowed: must be 'auto', True "
                         "or False")
    is_complex = np.dtype(matrix.dtype).kind == "c"
    direct = estimate_factorization_bytes(n, nnz, complex_entries=is_complex)
    iterative = estimate_iterative_bytes(n, nnz)
    gb = 1e9
    if out_of_core is not True and direct <= fraction * budget:
        reason = (f"direct: estimated factorisation memory {direct / gb:.3g} GB fits in "
                  f"{fraction:g} x {budget / gb:.3g} GB available (n={n}, nnz={nnz})")
        logger.info("solver choice: %s", reason)
        return SolverChoice("direct", n, nnz, direct, iterative, budget, reason)
    mumps = None
    if out_of_core is True or (out_of_core == "auto" and _mumps_installed()):
        from ..direct import mumps_memory_estimates

        mumps = mumps_memory_estimates(matrix)
        disk = out_of_core_free_bytes()
        ooc = (f"MUMPS's analysis: {mumps['in_core'] / gb:.3g} GB in core, "
               f"{mumps['out_of_core'] / gb:.3g} GB out of core, {disk / gb:.3g} GB free "
               f"in {out_of_core_folder()} for the factors")
        fits = mumps["out_of_core"] <= fraction * budget and mumps["in_core"] <= disk
        if out_of_core is True or fits:
            reason = (f"direct out of core{' (asked for)' if out_of_core is True else ''}: "
                      f"{ooc}; {fraction:g} x {budget / gb:.3g} GB available (n={n}, "
                      f"nnz={nnz})")
            logger.info("solver choice: %s", reason)
            return SolverChoice("direct", n, nnz, direct, iterative, budget, reason,
                                out_of_core=True, mumps_bytes=mumps)
    reason = (f"iterative: estimated factorisation memory {direct / gb:.3g} GB exceeds "
              f"{fraction:g} x {budget / gb:.3g} GB available (n={n}, nnz={nnz}); the "
              f"iterative path needs about {iterative / gb:.3g} GB")
    if mumps is not None:
        reason += f"; out of core does not fit either ({ooc})"
    if iterative > budget:
        reason += " (more than the budget as well)"
    logger.info("solver choice: %s", reason)
    return SolverChoice("iterative", n, nnz, direct, iterative, budget, reason,
                        mumps_bytes=mumps)


def _mumps_installed() -> bool:
    import importlib.util

    return importlib.util.find_spec("mumps") is not None
