"""Direct sparse LU: factorise once, solve many right-hand sides.

Three back-ends:

``"mumps"``
    MUMPS through ``python-mumps`` (the default when it imports). Measured on the
    project's 2-core machines it factorises a 50 k-DOF complex P2 Helmholtz system in
    about 7 s where tuned SuperLU needs about 100 s (``shared/SOLVERS.md``).
``"superlu"``
    SciPy's SuperLU with the options that make it usable on 3-D problems:
    ``permc_spec="MMD_AT_PLUS_A"``, ``diag_pivot_thresh=0.01`` and
    ``SymmetricMode=True`` (the default options did not finish a 50 k-DOF 3-D system in
    two minutes). The automatic fallback.
``"petsc"``
    MUMPS through PETSc (``petsc4py``, :mod:`vibroacoustic.solve.petsc`): one system over
    the processes of ``mpirun``, block low-rank factors. Chosen by name only.

:func:`factorize` returns a :class:`Factorization` whose :attr:`~Factorization.metadata`
(back-end, options, size, timings, versions) goes into every result file.
"""

from __future__ import annotations

import ctypes
import functools
import importlib
import importlib.util
import logging
import os
import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .factorization import Factorization

if TYPE_CHECKING:
    from .._types import MatrixLike

__all__ = [
    "BACKENDS",
    "Factorization",
    "MumpsFactorization",
    "SuperLUFactorization",
    "available_backends",
    "default_backend",
    "factorize",
    "mumps_memory_estimates",
    "scotch_random_reset",
]

logger = logging.getLogger(__name__)

#: Back-end names in order of preference (``"auto"`` takes the first that imports; it never
#: takes ``"petsc"``, which is for MPI runs and block low-rank factors).
BACKENDS = ("mumps", "superlu", "petsc")

#: SuperLU options that make 3-D systems tractable (see module docstring).
SUPERLU_OPTIONS: dict[str, Any] = {
    "permc_spec": "MMD_AT_PLUS_A",
    "diag_pivot_thresh": 0.01,
    "options": {"SymmetricMode": True},
}

#: MUMPS options: scotch was the fastest ordering available here; 1 % threshold pivoting;
#: factors in core unless MUMPS's own estimate says they do not fit
#: (:class:`MumpsFactorization`).
MUMPS_OPTIONS: dict[str, Any] = {"ordering": "scotch", "pivot_tol": 0.01,
                                 "out_of_core": "auto"}

#: ``out_of_core="auto"`` keeps the factors in core while MUMPS's estimate of the in-core
#: factorisation is at most this share of the memory available when it starts.
IN_CORE_MEMORY_FRACTION = 0.85

_MB = 1_000_000  # MUMPS reports its estimates in millions of bytes

# Scotch 7 orders with several threads by default, and its threaded nested dissection is
# not reproducible: on the coarse glider two reduced sweeps in one process gave bases of
# 37 and 38 vectors and outputs differing by 3e-6. One Scotch thread makes every
# factorisation a function of its matrix alone (with scotch_random_reset); the ordering
# is a small part of a factorisation. Set before Scotch is loaded; a value the user set
# is kept.
os.environ.setdefault("SCOTCH_PTHREAD_NUMBER", "1")


def _import_mumps() -> Any:
    try:
        return importlib.import_module("mumps")
    except ImportError as err:
        raise ImportError(
            "the 'mumps' solver back-end needs python-mumps: run scripts/setup.sh, or "
            "apt-get install libmumps-seq-dev libopenblas0-pthread pkg-config and then "
            "pip install 'vibroacoustic[mumps]'"
        ) from err


def available_backends() -> tuple[str, ...]:
    """Names of the back-ends that can run here, in order of preference."""
    names = []
    for name in BACKENDS:
        if name == "mumps":
            try:
                _import_mumps()
            except ImportError:
                continue
        if name == "petsc" and importlib.util.find_spec("petsc4py") is None:
            continue  # looked up, not imported: importing it starts MPI
        names.append(name)
    return tuple(names)


def default_backend() -> str:
    """The back-end ``factorize(..., backend="auto")`` picks: MUMPS if present, else SuperLU."""
    return next(name for name in available_backends() if name != "petsc")


def _as_square_matrix(matrix: Any) -> sp.csc_matrix:
    if not (sp.issparse(matrix) or isinstance(matrix, np.ndarray)):
        raise ValueError(
            f"matrix of type {type(matrix).__name__} is not allowed: must be a SciPy sparse "
            "matrix or a NumPy array"
        )
    a = sp.csc_matrix(matrix)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"matrix.shape={a.shape} is not allowed: must be square and non-empty")
    if a.dtype.kind not in "fc":
        a = a.astype(float)
    if not a.data.flags.c_contiguous:  # e.g. the real part of a complex matrix: SuperLU refuses it
        a = a.copy()
    if not np.all(np.isfinite(a.data)):
        raise ValueError("matrix has NaN or infinite entries: not allowed")
    return a


class SuperLUFactorization(Factorization):
    """SciPy SuperLU with :data:`SUPERLU_OPTIONS` (overridable per call)."""

    backend = "superlu"

    def _factor(self, matrix: sp.csc_matrix) -> None:
        opts = dict(self.options)
        self._lu = spla.splu(matrix, **opts)

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        if np.iscomplexobj(rhs) and self.dtype.kind == "f":
            return self._lu.solve(rhs.real) + 1j * self._lu.solve(np.ascontiguousarray(rhs.imag))
        return self._lu.solve(rhs)


_SCOTCH_NAME = re.compile(r"libscotch(-[0-9.]+)?\.so(\.[0-9.]+)*$")


@functools.lru_cache(maxsize=1)
def scotch_random_reset() -> Callable[[], None] | None:
    """``SCOTCH_randomReset`` of the Scotch library loaded in this process, or ``None``.

    Scotch's nested dissection draws pseudo-random numbers, and MUMPS's ``"scotch"``
    ordering therefore depends on how many orderings this process computed before:
    measured here on a 200-DOF complex chain, 8 of 30 repeated factorisations of one
    matrix in one process differed from the first in the last bits. Resetting the
    generator before each factorisation makes every frequency's solution a function of
    its matrix alone. Found through ``/proc/self/maps`` (Linux) once python-mumps has
    loaded Scotch.
    """
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "libscotch" in line}
    except OSError:
        return None
    for path in sorted(paths):
        if _SCOTCH_NAME.search(os.path.basename(path)):
            try:
                function = ctypes.CDLL(path).SCOTCH_randomReset
            except (OSError, AttributeError):
                continue
            function.restype = None
            function.argtypes = []
            return function
    return None


class MumpsFactorization(Factorization):
    """MUMPS (sequential) through python-mumps with :data:`MUMPS_OPTIONS`.

    The analysis runs first and gives MUMPS's estimates of the factorisation's memory in
    core and out of core (factors written to disk, in ``$MUMPS_OOC_TMPDIR`` or ``/tmp``,
    and removed with the factorisation). ``out_of_core`` decides: ``"auto"`` (default)
    factorises in core when that estimate is at most :data:`IN_CORE_MEMORY_FRACTION` of
    ``memory_bytes`` (default: the memory available now), else out of core when that
    estimate fits, else raises :class:`MemoryError` naming both estimates; ``True`` or
    ``False`` force the choice. Out of core, the factors are the same to round-off
    (the solve reads them back from disk; measured on a 27 k-unknown 3-D Laplacian:
    36 against 115 MB during the factorisation, residual 1.3e-12 both ways).
    :attr:`metadata` records the choice and both estimates.
    """

    backend = "mumps"

    def _factor(self, matrix: sp.csc_matrix) -> None:
        mumps = _import_mumps()
        options = dict(self.options)
        mode = options.pop("out_of_core", "auto")
        if "ooc" in options:  # python-mumps's own name for it
            mode = bool(options.pop("ooc"))
        budget = options.pop("memory_bytes", None)
        if mode not in ("auto", True, False):
            raise ValueError(f"out_of_core={mode!r} is not allowed: must be 'auto', True or "
                             "False")
        reset = scotch_random_reset()
        if reset is not None:  # the ordering, and so the last bits, depend on nothing else
            reset()
        self._ctx = mumps.Context()  # keeps its own copy of the COO arrays
        ordering = options.pop("ordering", "auto")
        self._ctx.analyze(matrix.tocoo(), ordering=ordering)
        stats = self._ctx.analysis_stats
        self.estimated_bytes = {"in_core": int(stats.est_mem_incore) * _MB,
                                "out_of_core": int(stats.est_mem_ooc) * _MB}
        self.out_of_core = bool(mode) if mode != "auto" else \
            self._needs_out_of_core(budget)
        if self.out_of_core:
            logger.info("MUMPS out of core for n=%d: %.1f GB estimated in core, %.1f GB out "
                        "of core", matrix.shape[0], self.estimated_bytes["in_core"] / 1e9,
                        self.estimated_bytes["out_of_core"] / 1e9)
        self._ctx.factor(ordering=ordering, ooc=self.out_of_core, reuse_analysis=True,
                         **options)

    def _needs_out_of_core(self, budget: int | None) -> bool:
        from .memory import available_memory_bytes

        available = int(available_memory_bytes() if budget is None else budget)
        allowed = IN_CORE_MEMORY_FRACTION * available
        if self.estimated_bytes["in_core"] <= allowed:
            return False
        if self.estimated_bytes["out_of_core"] <= allowed:
            return True
        raise MemoryError(
            f"the MUMPS factorisation of n={self.shape[0]} (nnz={self.nnz}) needs an "
            f"estimated {self.estimated_bytes['in_core'] / 1e9:.1f} GB in core and "
            f"{self.estimated_bytes['out_of_core'] / 1e9:.1f} GB out of core; "
            f"{available / 1e9:.1f} GB are available ({IN_CORE_MEMORY_FRACTION:.0%} of it "
            "allowed): use a coarser mesh, or the iterative solver "
            "(vibroacoustic.solve.iterative)")

    @property
    def metadata(self) -> dict[str, Any]:
        """As :attr:`Factorization.metadata`, plus ``out_of_core`` (bool) and MUMPS's
        ``estimated_bytes`` in and out of core."""
        return {**super().metadata, "out_of_core": self.out_of_core,
                "estimated_bytes": dict(self.estimated_bytes)}

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        if np.iscomplexobj(rhs) and self.dtype.kind == "f":
            both = np.stack([rhs.real, rhs.imag], axis=-1).reshape(rhs.shape[0], -1)
            x = np.array(self._ctx.solve(both)).reshape(rhs.shape + (2,))
            return x[..., 0] + 1j * x[..., 1]
        return np.array(self._ctx.solve(rhs))  # a copy: never a view of MUMPS's buffers

    def _versions(self) -> dict[str, str]:
        mumps = _import_mumps()
        return {"scipy": scipy.__version__, "python-mumps": str(mumps.__version__)}


_CLASSES: dict[str, type[Factorization]] = {"mumps": MumpsFactorization,
                                            "superlu": SuperLUFactorization}
_DEFAULT_OPTIONS = {"mumps": MUMPS_OPTIONS, "superlu": SUPERLU_OPTIONS}


def mumps_memory_estimates(matrix: MatrixLike, ordering: str = MUMPS_OPTIONS["ordering"]
                           ) -> dict[str, int]:
    """MUMPS's own estimates of the peak memory of factorising ``matrix``, bytes:
    ``{"in_core": ..., "out_of_core": ...}`` (``INFOG(17)`` and ``INFOG(27)``, from the
    symbolic analysis alone: nothing is factorised). The analysis of the reference
    glider's largest air system (515 k unknowns) gives 14.1 GB in core and 2.1 GB out
    of core; out of core the factors themselves (about the in-core figure) go to disk.

    Raises
    ------
    ImportError
        If python-mumps is not installed.
    """
    mumps = _import_mumps()
    a = _as_square_matrix(matrix)
    reset = scotch_random_reset()
    if reset is not None:
        reset()
    ctx = mumps.Context()
    ctx.analyze(a.tocoo(), ordering=ordering)
    stats = ctx.analysis_stats
    return {"in_core": int(stats.est_mem_incore) * _MB,
            "out_of_core": int(stats.est_mem_ooc) * _MB}


def factorize(matrix: MatrixLike, backend: str = "auto", **options: Any) -> Factorization:
    """Factorise a square sparse matrix once, for many solves.

    Parameters
    ----------
    matrix : scipy.sparse matrix or numpy.ndarray
        Square, real or complex, symmetric or not.
    backend : {"auto", "mumps", "superlu", "petsc"}
        ``"auto"`` takes MUMPS when python-mumps imports, else tuned SuperLU; ``"petsc"``
        (by name only) is MUMPS through PETSc, also under ``mpirun``
        (:class:`~vibroacoustic.solve.petsc.PetscFactorization`).
    **options
        Back-end options overriding the defaults (:data:`MUMPS_OPTIONS`, e.g.
        ``ordering="amd"``; :data:`SUPERLU_OPTIONS`, e.g. ``permc_spec="COLAMD"``;
        :data:`~vibroacoustic.solve.petsc.PETSC_OPTIONS`, e.g. ``blr_tolerance=1e-8``).

    Returns
    -------
    Factorization
        Call ``.solve(b)``; ``.metadata`` records what ran.
    """
    allowed = ("auto",) + BACKENDS
    if backend not in allowed:
        raise ValueError(f"backend={backend!r} is not allowed: must be one of {allowed}")
    a = _as_square_matrix(matrix)
    name = default_backend() if backend == "auto" else backend
    if name == "mumps":
        _import_mumps()  # raise the install hint before any work
    if name == "petsc":
        from .petsc import PetscFactorization, import_petsc

        import_petsc()  # the install hint before any work
        return PetscFactorization(a, dict(options))
    opts = {**_DEFAULT_OPTIONS[name], **options}
    return _CLASSES[name](a, opts)
