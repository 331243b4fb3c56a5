r"""Iterative solves for systems too large to factorise: (F)GMRES preconditioned by pyamg.

:class:`IterativeSolver` has the interface of a direct factorisation (``solve``,
``metadata``, ``factor_time_s``, ``solve_time_s``, ``n_solves``): its "factorisation" is
the set-up of a preconditioner ``P ~ A``, and each solve runs a Krylov method to a relative
residual ``||b - A x|| <= tol ||b||``. :func:`choose_solver` decides by memory whether a
system takes this path or the direct one.

Modules, each importing only those before it in this list:

:mod:`.krylov`
    Flexible GMRES and SciPy's GMRES behind one interface (:data:`METHODS`).
:mod:`.preconditioners`
    The preconditioner interface and its building blocks (:class:`Preconditioner`,
    :class:`AMGPreconditioner`, :class:`SparseLUPreconditioner`,
    :class:`BlockTriangularPreconditioner`, :class:`ScaledPreconditioner`).
:mod:`.shifted`
    Shifted-operator preconditioners from arrays (matrices, rigid-body mode vectors,
    unknown counts): :func:`elasticity_preconditioner`,
    :func:`shifted_laplacian_preconditioner`, and the coupled u-p block Gauss-Seidel.
:mod:`.factories`
    The same for the system models (:func:`structure_preconditioner`,
    :func:`coupled_preconditioner`): the only module here that imports
    :mod:`vibroacoustic.system`.
:mod:`.solver`
    :class:`IterativeSolver`.
:mod:`.choice`
    The fill model of a sparse LU and :func:`choose_solver`, against the memory probe
    :func:`vibroacoustic.solve.memory.available_memory_bytes` (re-exported here as
    :func:`available_memory_bytes`).
"""

from ..memory import available_memory_bytes
from .choice import (
    DIRECT_MEMORY_FRACTION,
    ELASTICITY_P2_NNZ_PER_ROW,
    FILL_CONSTANT,
    HELMHOLTZ_P2_NNZ_PER_ROW,
    SolverChoice,
    choose_solver,
    estimate_factorization_bytes,
    estimate_iterative_bytes,
)
from .factories import coupled_preconditioner, structure_preconditioner
from .krylov import METHODS
from .preconditioners import (
    AMGPreconditioner,
    BlockTriangularPreconditioner,
    Preconditioner,
    ScaledPreconditioner,
    SparseLUPreconditioner,
)
from .shifted import (
    ELASTICITY_AMG_OPTIONS,
    elasticity_preconditioner,
    shifted_laplacian_preconditioner,
)
from .solver import IterativeSolver

__all__ = [
    "AMGPreconditioner",
    "BlockTriangularPreconditioner",
    "DIRECT_MEMORY_FRACTION",
    "ELASTICITY_AMG_OPTIONS",
    "ELASTICITY_P2_NNZ_PER_ROW",
    "FILL_CONSTANT",
    "HELMHOLTZ_P2_NNZ_PER_ROW",
    "IterativeSolver",
    "METHODS",
    "Preconditioner",
    "ScaledPreconditioner",
    "SolverChoice",
    "SparseLUPreconditioner",
    "available_memory_bytes",
    "choose_solver",
    "coupled_preconditioner",
    "elasticity_preconditioner",
    "estimate_factorization_bytes",
    "estimate_iterative_bytes",
    "shifted_laplacian_preconditioner",
    "structure_preconditioner",
]
