"""Iterative path (vibroacoustic.solve.iterative): preconditioned (F)GMRES against direct
solves on small meshes, the preconditioners' effect, failures and the solver choice.

Meshes: tensor-product tetrahedral boxes (tests/meshes.py), P2. Sizes (2-4 k unknowns)
keep each test to about a second on a loaded 2-core machine.
"""

import importlib.util

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
from meshes import box
from skfem import Basis, ElementTetP2, FacetBasis, MeshTet

from vibroacoustic.materials import ALUMINIUM, RUBBER, WATER
from vibroacoustic.physics.acoustics import (
    boundary_mass_form,
    helmholtz_mass_form,
    helmholtz_stiffness_form,
)
from vibroacoustic.solve import factorize
from vibroacoustic.solve.iterative import (
    DIRECT_MEMORY_FRACTION,
    FILL_CONSTANT,
    AMGPreconditioner,
    BlockTriangularPreconditioner,
    IterativeSolver,
    ScaledPreconditioner,
    choose_solver,
    coupled_preconditioner,
    elasticity_preconditioner,
    estimate_factorization_bytes,
    shifted_laplacian_preconditioner,
    structure_preconditioner,
)
from vibroacoustic.solve.reduced import moment_basis
from vibroacoustic.system import AcousticModel, CoupledModel, StructuralModel

# Solves run to a relative residual of 1e-10; the error against a direct solve is then at
# most cond(A) * 1e-10. The elasticity systems below (clamped beam below its first
# resonance) have cond ~ 1e2 in the energy sense and measured errors ~1e-12; 1e-8 leaves
# a margin of 100 while any wrong preconditioner, conjugation or ordering gives O(1).
TOL = 1e-10
ELASTIC_ERROR = 1e-8
# Helmholtz with an impedance boundary is less well conditioned (measured error 2e-10).
HELMHOLTZ_ERROR = 1e-7


@pytest.fixture(scope="module")
def clamped_beam():
    """Aluminium bar 1 x 0.5 x 0.5 m, clamped at x = 0, 3888 free P2 unknowns; unit
    y-loads on the face x = 1; A at 200 Hz (below the first bending mode, about 400 Hz)."""
    mesh = box((1.0, 0.5, 0.5), (8, 4, 4))
    model = StructuralModel(mesh, {"all": ALUMINIUM.with_loss_factor(0.01)})
    free = np.setdiff1d(np.arange(model.n_dofs), model.boundary_dofs("left"))
    load = np.zeros(model.n_dofs)
    load[model.boundary_dofs("right", (1,))] = 1.0
    omega = 2 * np.pi * 200.0
    operator = model.operator().submatrix(free, free)
    return model, free, operator, operator(omega), load[free], omega


@pytest.fixture(scope="module")
def helmholtz_cube():
    """Unit cube, P2 (4913 unknowns), ``K - k^2 M + i k B`` with k = 12 m^-1 (two
    wavelengths across) and an impedance (first-order absorbing) condition on all faces;
    a point source at (0.3, 0.4, 0.5)."""
    mesh = MeshTet.init_tensor(*(np.linspace(0.0, 1.0, 9),) * 3)
    basis = Basis(mesh, ElementTetP2())
    k_mat = helmholtz_stiffness_form.assemble(basis)
    m_mat = helmholtz_mass_form.assemble(basis)
    b_mat = boundary_mass_form.assemble(FacetBasis(mesh, ElementTetP2()))
    k = 12.0
    a = (k_mat - k * k * m_mat + 1j * k * b_mat).tocsr()
    rhs = basis.probes(np.array([[0.3], [0.4], [0.5]])).toarray().ravel()
    return a, m_mat, k, rhs


def _relative_error(x, reference):
    return np.linalg.norm(x - reference) / np.linalg.norm(reference)


@pytest.mark.parametrize("method", ["fgmres", "gmres"])
def test_elasticity_sa_matches_direct(clamped_beam, method):
    model, free, _, a, b, omega = clamped_beam
    reference = factorize(a).solve(b)
    p = structure_preconditioner(model, omega, active=free)
    assert isinstance(p, AMGPreconditioner)
    assert p.options["blocksize"] == 3 and p.options["near_null_space"] == 6
    solver = IterativeSolver(a, preconditioner=p, tol=TOL, method=method)
    x = solver.solve(b)
    assert _relative_error(x, reference) < ELASTIC_ERROR
    assert np.linalg.norm(b - a @ x) <= TOL * np.linalg.norm(b) * (1 + 1e-6)
    meta = solver.metadata
    assert meta["backend"] == "iterative" and meta["n_solves"] == 1
    assert meta["residuals"][0] <= TOL * (1 + 1e-6)
    # 16-17 iterations measured; 40 flags a broken hierarchy without being fragile.
    assert 0 < meta["iterations"][0] <= 40
    assert meta["factor_time_s"] == pytest.approx(p.setup_time_s, abs=1e-6)


def test_several_right_hand_sides(clamped_beam):
    model, free, _, a, b, omega = clamped_beam
    rhs = np.column_stack([b, np.roll(b, 7) * 1j])
    solver = IterativeSolver(a, preconditioner=structure_preconditioner(model, omega,
                                                                        active=free), tol=TOL)
    x = solver.solve(rhs)
    assert x.shape == rhs.shape
    np.testing.assert_allclose(x, factorize(a).solve(rhs), rtol=0, atol=ELASTIC_ERROR
                               * np.abs(x).max())
    assert solver.n_solves == 2 and len(solver.iterations) == 2


def test_preconditioner_cuts_iterations(clamped_beam):
    """Unpreconditioned GMRES on a stiffness-dominated system needs iterations growing
    like sqrt(cond) ~ 1/h; SA with rigid-body modes is about h-independent. Measured at
    relative residual 1e-6: 448 without, 11 with (ratio 41); asserting >= 20."""
    model, free, _, a, b, omega = clamped_beam
    plain = IterativeSolver(a, preconditioner=None, tol=1e-6, maxiter=3000)
    plain.solve(b)
    amg = IterativeSolver(a, preconditioner=structure_preconditioner(model, omega,
                                                                     active=free), tol=1e-6)
    amg.solve(b)
    assert plain.iterations[0] >= 20 * amg.iterations[0]


@pytest.mark.parametrize("shift", [1 - 0.5j, 1 - 1j])
def test_shifted_laplacian_matches_direct(helmholtz_cube, shift):
    a, m, k, rhs = helmholtz_cube
    reference = factorize(a).solve(rhs)
    p = shifted_laplacian_preconditioner(a, m, k, shift=shift)
    solver = IterativeSolver(a, preconditioner=p, tol=TOL)
    x = solver.solve(rhs)
    assert _relative_error(x, reference) < HELMHOLTZ_ERROR
    # Measured 50-52 iterations; unpreconditioned GMRES(200) needed 214.
    assert solver.iterations[0] <= 100


def test_helmholtz_preconditioner_cuts_iterations(helmholtz_cube):
    """Measured 214 unpreconditioned against 52 (ratio 4.1) at 1e-10 on this small cube;
    the ratio grows with refinement (the unpreconditioned count like 1/h). Asserting 2.5."""
    a, m, k, rhs = helmholtz_cube
    plain = IterativeSolver(a, preconditioner=None, tol=TOL, maxiter=3000)
    plain.solve(rhs)
    shifted = IterativeSolver(a, preconditioner=shifted_laplacian_preconditioner(a, m, k),
                              tol=TOL)
    shifted.solve(rhs)
    assert plain.iterations[0] >= 2.5 * shifted.iterations[0]


def test_mixed_rubber_block_preconditioner():
    """Aluminium half (x < 0.5) clamped at x = 0, rubber half in the mixed P2/P1 form
    (loss factor 0.1), 50 Hz: the u / ring-pressure block-triangular preconditioner with
    the mass-based Schur complement. Measured 47-56 iterations (the pure aluminium bar
    takes 16): near incompressibility makes the structure harder for AMG."""
    mesh = box((1.0, 0.5, 0.5), (8, 4, 4)).with_subdomains(
        {"al": lambda x: x[0] < 0.5, "rubber": lambda x: x[0] > 0.5})
    model = StructuralModel(mesh, {"al": ALUMINIUM, "rubber": RUBBER.with_loss_factor(0.1)},
                            mixed=["rubber"])
    free = np.setdiff1d(model.dofs, model.boundary_dofs("left"))
    omega = 2 * np.pi * 50.0
    a = model.operator()(omega)[free][:, free].tocsr()
    load = np.zeros(model.n_dofs)
    load[model.boundary_dofs("right", (1,))] = 1.0
    b = load[free]
    p = structure_preconditioner(model, omega, active=free)
    assert isinstance(p, BlockTriangularPreconditioner)
    assert p.split == np.count_nonzero(free < model.basis.N) < free.size
    solver = IterativeSolver(a, preconditioner=p, tol=TOL)
    x = solver.solve(b)
    assert _relative_error(x, factorize(a).solve(b)) < ELASTIC_ERROR
    assert solver.iterations[0] <= 120


def test_coupled_block_gauss_seidel():
    """Free aluminium block (x < 0.25) driven by 1 N on x = 0 in a water-filled duct with
    an absorbing end (x = 1), Eq. (21) at 800 Hz, 2268 unknowns. Measured 29 iterations
    with the block preconditioner; unpreconditioned GMRES(200) stalls at residual 0.35
    after 3000."""
    mesh = box((1.0, 0.5, 0.5), (8, 4, 4))
    mesh = mesh.with_subdomains({"solid": lambda x: x[0] < 0.25,
                                 "water": lambda x: x[0] > 0.25})
    mesh = mesh.with_boundaries({"wet": lambda x: np.isclose(x[0], 0.25),
                                 "drive": lambda x: np.isclose(x[0], 0.0),
                                 "end": lambda x: np.isclose(x[0], 1.0)},
                                boundaries_only=False)
    structure = StructuralModel(mesh, {"solid": ALUMINIUM})
    fluid = AcousticModel(mesh, WATER, ["water"], absorbing_boundary="end", abc_order=1,
                          abc_radius=10.0)
    coupled = CoupledModel(structure, fluid, "wet")
    act = coupled.dofs
    omega = 2 * np.pi * 800.0
    a = coupled.operator()(omega)[act][:, act].tocsr()
    b = coupled.structural_load(structure.surface_load("drive", np.array([1.0, 0, 0])))[act]
    reference = factorize(a).solve(b)
    p = coupled_preconditioner(coupled, omega, active=act)
    solver = IterativeSolver(a, preconditioner=p, tol=TOL)
    x = solver.solve(b)
    s = p.split
    # Displacement (m) and pressure (Pa) differ by ~1e9: compare each block.
    assert _relative_error(x[:s], reference[:s]) < HELMHOLTZ_ERROR
    assert _relative_error(x[s:], reference[s:]) < HELMHOLTZ_ERROR
    assert solver.iterations[0] <= 60


def test_non_convergence_raises_clear_error(helmholtz_cube):
    a, m, k, rhs = helmholtz_cube
    solver = IterativeSolver(a, preconditioner=shifted_laplacian_preconditioner(a, m, k),
                             tol=TOL, maxiter=3, restart=2)
    with pytest.raises(RuntimeError, match=r"did not converge.*3 iterations.*residual "
                                           r"[0-9.e+-]+ > tol=1\.0e-10"):
        solver.solve(rhs)
    for method in ("fgmres", "gmres"):
        s = IterativeSolver(a, preconditioner=None, tol=TOL, maxiter=4, restart=4,
                            method=method)
        with pytest.raises(RuntimeError, match="4 iterations"):
            s.solve(rhs)


def test_bad_arguments(helmholtz_cube):
    a, m, k, rhs = helmholtz_cube
    with pytest.raises(ValueError, match="method='cg' is not allowed"):
        IterativeSolver(a, preconditioner=None, method="cg")
    with pytest.raises(ValueError, match="tol=0 is not allowed"):
        IterativeSolver(a, preconditioner=None, tol=0)
    with pytest.raises(ValueError, match="restart=0 is not allowed"):
        IterativeSolver(a, preconditioner=None, restart=0)
    with pytest.raises(ValueError, match="preconditioner.shape"):
        small = AMGPreconditioner(a[:27, :27])
        IterativeSolver(a, preconditioner=small)
    with pytest.raises(ValueError, match=r"rhs.shape=\(3,\) is not allowed"):
        IterativeSolver(a, preconditioner=None).solve(np.ones(3))
    with pytest.raises(ValueError, match="blocksize=2 is not allowed"):
        AMGPreconditioner(a, blocksize=2)
    with pytest.raises(ValueError, match="mass=None is not allowed"):
        elasticity_preconditioner(a, omega=1.0)
    with pytest.raises(ValueError, match="shift='x' is not allowed"):
        shifted_laplacian_preconditioner(a, m, k, shift="x")
    with pytest.raises(ValueError, match="memory_bytes=-1 is not allowed"):
        choose_solver(a, memory_bytes=-1)


def test_choose_solver_by_memory(helmholtz_cube):
    a = helmholtz_cube[0]
    tiny = choose_solver(a, memory_bytes=1_000_000)
    assert tiny.kind == "iterative" and "exceeds" in tiny.reason
    ample = choose_solver(a, memory_bytes=10**12)
    assert ample.kind == "direct" and "fits" in ample.reason
    assert tiny.direct_bytes == ample.direct_bytes > 0


needs_mumps = pytest.mark.skipif(importlib.util.find_spec("mumps") is None,
                                 reason="python-mumps is not installed")


@needs_mumps
def test_choose_solver_goes_out_of_core_where_only_that_fits(helmholtz_cube):
    """With a budget between MUMPS's out-of-core estimate and the in-core fill model (the
    budget derived from MUMPS's own analysis of the same matrix: 12 MB out of core and
    34 MB by the fill model here), the direct path is chosen out of core; with a budget
    below both, the iterative one, the reason naming both of MUMPS's figures."""
    from vibroacoustic.solve.direct import mumps_memory_estimates

    a = helmholtz_cube[0]
    estimates = mumps_memory_estimates(a)
    assert 0 < estimates["out_of_core"] < estimates["in_core"]
    budget = int(1.2 * estimates["out_of_core"] / DIRECT_MEMORY_FRACTION)
    assert estimate_factorization_bytes(a.shape[0], a.nnz) > DIRECT_MEMORY_FRACTION * budget
    middle = choose_solver(a, memory_bytes=budget)
    assert middle.kind == "direct" and middle.out_of_core
    assert middle.mumps_bytes == estimates and "direct out of core" in middle.reason
    tiny = choose_solver(a, memory_bytes=budget // 4)
    assert tiny.kind == "iterative" and not tiny.out_of_core
    assert "out of core does not fit either" in tiny.reason
    never = choose_solver(a, memory_bytes=budget, out_of_core=False)
    assert never.kind == "iterative" and never.mumps_bytes is None
    forced = choose_solver(a, memory_bytes=10**12, out_of_core=True)
    assert forced.kind == "direct" and forced.out_of_core and "(asked for)" in forced.reason
    with pytest.raises(ValueError, match="out_of_core='yes' is not allowed"):
        choose_solver(a, out_of_core="yes")
    with pytest.raises(ValueError, match="out_of_core=1 is not allowed"):
        choose_solver(a, out_of_core=1)


def test_fill_model_reproduces_calibration():
    """The fill model against the MUMPS peaks of shared/SOLVERS.md it was fitted to (P2
    cubes: n = 148 877 with nnz/n = 27.8, 3.4 GB; n = 107 811 with nnz/n = 81.6 for the
    ~105 k-DOF elasticity system, 4.3 GB): within 10 %."""
    assert FILL_CONSTANT == pytest.approx(2.9)
    helm = estimate_factorization_bytes(148_877, int(27.78 * 148_877))
    elas = estimate_factorization_bytes(105_000, int(81.6 * 105_000))
    assert helm == pytest.approx(3.4e9, rel=0.1)
    assert elas == pytest.approx(4.3e9, rel=0.1)
    # Real matrices store half the bytes.
    assert estimate_factorization_bytes(1000, 27_000, complex_entries=False) * 2 == \
        pytest.approx(estimate_factorization_bytes(1000, 27_000), abs=2)


def test_iterative_solver_in_moment_basis(clamped_beam):
    """moment_basis only calls factorization.solve: the iterative solver takes the place
    of the LU. The two bases must span the same space: principal angles measured 4e-11
    for 4 moments (each solve's 1e-10 residual, amplified by the recurrence; at 8 moments,
    where the direct basis deflates a direction, 2e-6). Asserting 1e-8 for 4 moments."""
    model, free, operator, _, b, _ = clamped_beam
    omega0 = 2 * np.pi * 300.0
    a0 = operator(omega0)
    direct = moment_basis(operator, b, omega0, factorize(a0), 4, radius=2 * np.pi * 200)
    solver = IterativeSolver(a0, preconditioner=structure_preconditioner(model, omega0,
                                                                         active=free), tol=TOL)
    iterative = moment_basis(operator, b, omega0, solver, 4, radius=2 * np.pi * 200)
    assert direct.vectors.shape == iterative.vectors.shape == (free.size, 4)
    assert sla.subspace_angles(direct.vectors, iterative.vectors).max() < 1e-8
    assert solver.n_solves == iterative.solves == 4


def test_scaled_preconditioner_for_the_scaled_system(clamped_beam):
    """The reduced sweep solves D A D z = D b with D = |diag A|^(-1/2); the preconditioner
    of A, wrapped, must serve it as well (same iterations up to a few, same solution)."""
    model, free, _, a, b, omega = clamped_beam
    d = 1.0 / np.sqrt(np.abs(a.diagonal()))
    scaled = (sp.diags(d) @ a @ sp.diags(d)).tocsr()
    p = structure_preconditioner(model, omega, active=free)
    plain = IterativeSolver(a, preconditioner=p, tol=TOL)
    plain.solve(b)
    solver = IterativeSolver(scaled, preconditioner=ScaledPreconditioner(p, d, d), tol=TOL)
    z = solver.solve(d * b)
    assert _relative_error(d * z, factorize(a).solve(b)) < ELASTIC_ERROR
    assert solver.iterations[0] <= plain.iterations[0] + 5
    with pytest.raises(ValueError, match="row_scale of shape"):
        ScaledPreconditioner(p, d[:3], d)
