"""MUMPS through PETSc: one system factorised across MPI processes, block low-rank factors.

The ``"petsc"`` back-end of :func:`~vibroacoustic.solve.direct.factorize`. PETSc
(``petsc4py``, built for complex scalars) hands the matrix to its MUMPS interface
(``KSPPREONLY`` with an LU ``PC`` whose solver package is MUMPS), which gives what the
sequential python-mumps back-end does not:

* **Distributed memory.** Started with ``mpirun -n N``, every process runs the same script
  (SPMD) and calls :func:`~vibroacoustic.solve.direct.factorize` with the same matrix; each
  hands PETSc only its block of rows (PETSc's default split) and MUMPS spreads the
  factors over the processes. :meth:`PetscFactorization.solve` returns the whole solution
  on every process, so the code after it (reduced bases, outputs) runs unchanged. The
  assembled matrix is still built by every process: the factors, not the matrix, are what
  outgrow one machine (the reference glider in vacuo: 3.2 GB of MUMPS memory against
  0.3 GB for its 14.9 M nonzeros at one frequency, ``docs/cluster.md``).
* **Block low-rank (BLR) factors**, ``blr_tolerance=eps``: MUMPS's ``ICNTL(35) = 2``,
  ``CNTL(7) = eps``, the dropping tolerance of the compressed blocks (relative). Through
  PETSc these run with the default stack and threads, where python-mumps 0.0.4 crashed
  (``benchmarks/README.md``).
* ``refinement_steps=k``: ``k`` steps of iterative refinement in each solve (``ICNTL(10)
  = -k``), which recover a residual near round-off from loose BLR factors.
* ``out_of_core=True``: the factors on disk (``ICNTL(22) = 1``), in
  ``$MUMPS_OOC_TMPDIR`` or ``/tmp``.

The analysis runs on the gathered matrix (``ICNTL(28) = 1``) and the ordering is MUMPS's
choice, which may differ with the number of processes (a 14^3 Laplacian: 348,998 factor
entries on one, 346,410 on two): one process and several agree to round-off, not to the
bit. The pivot threshold is the sequential back-end's 1 % (``CNTL(1) = 0.01``). Other
MUMPS controls can be given through PETSc's options database, e.g.
``PETSC_OPTIONS="-mat_mumps_icntl_14 50"``; where it sets a control these options also
set, the database wins (``-mat_mumps_icntl_10 -2`` gave ``ICNTL(10) = -2`` with
``refinement_steps=3``).
"""

from __future__ import annotations

import importlib
import math
from typing import Any

import numpy as np
import scipy
import scipy.sparse as sp

from .factorization import Factorization

__all__ = ["PETSC_OPTIONS", "PetscFactorization", "import_petsc", "mpi_rank_and_size"]

#: Default options of the ``"petsc"`` back-end (see the module docstring).
PETSC_OPTIONS: dict[str, Any] = {"blr_tolerance": None, "refinement_steps": 0,
                                 "out_of_core": False, "pivot_tol": 0.01}


#: MUMPS's ``INFOG(7)``: the ordering its analysis used.
_ORDERINGS = {0: "amd", 1: "given", 2: "amf", 3: "scotch", 4: "pord", 5: "metis", 6: "qamd"}


def import_petsc() -> Any:
    """``petsc4py.PETSc``, initialised, or an ImportError that says how to install it."""
    try:
        petsc4py = importlib.import_module("petsc4py")
    except ImportError as err:
        raise ImportError(
            "the 'petsc' solver back-end needs petsc4py built for complex scalars: run "
            "scripts/setup_petsc.sh (Debian's libpetsc-complex-dev and a matching "
            "petsc4py), see docs/cluster.md") from err
    petsc4py.init()
    module = importlib.import_module("petsc4py.PETSc")
    if np.dtype(module.ScalarType).kind != "c":
        raise ImportError(f"petsc4py is built for {np.dtype(module.ScalarType)} scalars: the "
                          "'petsc' back-end needs a complex PETSc (PETSC_DIR of Debian's "
                          "libpetsc-complex-dev, see docs/cluster.md)")
    return module


def mpi_rank_and_size() -> tuple[int, int]:
    """This process's rank and the number of processes of PETSc's ``COMM_WORLD``
    (``(0, 1)`` without ``mpirun``)."""
    comm = import_petsc().COMM_WORLD
    return int(comm.rank), int(comm.size)


def _owned_rows(n: int, rank: int, size: int) -> tuple[int, int]:
    """PETSc's default split of ``n`` rows: the first ``n % size`` processes one more."""
    base, extra = divmod(n, size)
    start = rank * base + min(rank, extra)
    return start, start + base + (1 if rank < extra else 0)


def _check_options(options: dict[str, Any]) -> None:
    eps = options["blr_tolerance"]
    if eps is not None and not (isinstance(eps, int | float) and math.isfinite(eps)
                                and 0 < eps < 1):
        raise ValueError(f"blr_tolerance={eps!r} is not allowed: must be None (full rank) or "
                         "a number in (0, 1)")
    steps = options["refinement_steps"]
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise ValueError(f"refinement_steps={steps!r} is not allowed: must be an integer >= 0")
    if options["out_of_core"] not in (True, False):
        raise ValueError(f"out_of_core={options['out_of_core']!r} is not allowed: must be "
                         "True or False")
    pivot = options["pivot_tol"]
    if not (isinstance(pivot, int | float) and 0 <= pivot <= 1):
        raise ValueError(f"pivot_tol={pivot!r} is not allowed: must be a number in [0, 1]")


class PetscFactorization(Factorization):
    """LU by MUMPS through PETSc, on one process or across the processes of ``mpirun``.

    Options (:data:`PETSC_OPTIONS`): ``blr_tolerance`` (``None``: full rank),
    ``refinement_steps``, ``out_of_core``, ``pivot_tol``; see the module docstring.
    Every process of ``COMM_WORLD`` must call it with the same matrix, and then
    :meth:`solve` with the same right-hand sides.

    :attr:`metadata` adds ``mpi_processes``, the factors' entries (``INFOG(29)``, and
    ``INFOG(35)`` after compression), MUMPS's memory in MB (``INFOG(22)`` in all,
    ``INFOG(21)`` on the largest process), the ordering MUMPS chose (``INFOG(7)``) and the
    PETSc version.
    """

    backend = "petsc"

    def _factor(self, matrix: sp.csc_matrix) -> None:
        petsc = import_petsc()
        options = {**PETSC_OPTIONS, **self.options}
        unknown = sorted(set(options) - set(PETSC_OPTIONS))
        if unknown:
            raise ValueError(f"option(s) {unknown} are not allowed for backend='petsc': "
                             f"allowed are {sorted(PETSC_OPTIONS)}")
        _check_options(options)
        self.options = options
        comm = petsc.COMM_WORLD
        n = matrix.shape[0]
        self._rows = _owned_rows(n, comm.rank, comm.size)
        local = sp.csr_matrix(matrix)[self._rows[0]:self._rows[1]]
        local.sort_indices()
        size = self._rows[1] - self._rows[0]
        self._matrix = petsc.Mat().createAIJ(
            size=((size, n), (size, n)), comm=comm,
            csr=(local.indptr.astype(petsc.IntType), local.indices.astype(petsc.IntType),
                 local.data.astype(petsc.ScalarType)))
        self._matrix.assemble()
        self._ksp = petsc.KSP().create(comm)
        self._ksp.setOperators(self._matrix)
        self._ksp.setType("preonly")
        pc = self._ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
        self._ksp.setFromOptions()  # the user's PETSC_OPTIONS
        pc.setFactorSetUpSolverType()
        factor = pc.getFactorMatrix()
        factor.setMumpsIcntl(28, 1)  # sequential analysis, on the gathered matrix
        factor.setMumpsCntl(1, float(options["pivot_tol"]))
        if options["blr_tolerance"] is not None:
            factor.setMumpsIcntl(35, 2)
            factor.setMumpsCntl(7, float(options["blr_tolerance"]))
        if options["refinement_steps"]:
            factor.setMumpsIcntl(10, -int(options["refinement_steps"]))
        if options["out_of_core"]:
            factor.setMumpsIcntl(22, 1)
        self._ksp.setUp()
        self._factor_matrix = factor
        self._work = self._matrix.createVecs()
        self._gather, self._gathered = petsc.Scatter.toAll(self._work[0])
        self._petsc = petsc

    def __del__(self) -> None:
        # petsc4py frees an object's PETSc memory only when it is destroyed; left to the
        # garbage collector, each factorisation's MUMPS memory stayed (measured: 170 MB a
        # factorisation of a 27,000-unknown system, never returned).
        for name in ("_gather", "_gathered", "_ksp", "_factor_matrix", "_matrix"):
            petsc_object = self.__dict__.pop(name, None)
            if petsc_object is not None:
                petsc_object.destroy()
        for vector in self.__dict__.pop("_work", ()):
            vector.destroy()

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        columns = rhs.reshape(rhs.shape[0], -1)
        x, b = self._work
        out = np.empty(columns.shape, dtype=complex)
        start, stop = self._rows
        forward = self._petsc.ScatterMode.FORWARD
        insert = self._petsc.InsertMode.INSERT
        for j in range(columns.shape[1]):
            b.array[:] = columns[start:stop, j]
            self._ksp.solve(b, x)
            self._gather.scatter(x, self._gathered, insert, forward)
            out[:, j] = self._gathered.array
        solution = out.reshape(rhs.shape)
        return solution if np.iscomplexobj(rhs) or self.dtype.kind == "c" else \
            solution.real.copy()

    @property
    def metadata(self) -> dict[str, Any]:
        factor = self._factor_matrix
        blr = self.options["blr_tolerance"] is not None
        return {**super().metadata, "mpi_processes": int(self._matrix.getComm().size),
                "factor_entries": int(factor.getMumpsInfog(29)),
                "compressed_entries": int(factor.getMumpsInfog(35)) if blr else None,
                "memory_mb": int(factor.getMumpsInfog(22)),
                "memory_mb_largest_process": int(factor.getMumpsInfog(21)),
                "ordering": _ORDERINGS.get(int(factor.getMumpsInfog(7)),
                                           str(factor.getMumpsInfog(7)))}

    def _versions(self) -> dict[str, str]:
        petsc4py = importlib.import_module("petsc4py")
        version = ".".join(str(v) for v in self._petsc.Sys.getVersion())
        return {"scipy": scipy.__version__, "petsc": version,
                "petsc4py": str(petsc4py.__version__)}
