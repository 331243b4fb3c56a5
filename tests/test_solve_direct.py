"""Direct solver layer: both back-ends on small complex unsymmetric systems (residuals)."""

import numpy as np
import pytest
import scipy.sparse as sp

from vibroacoustic.solve import available_backends, default_backend, factorize

BACKENDS = ["superlu", pytest.param("mumps", marks=pytest.mark.mumps)]


def _skip_if_missing(backend):
    if backend not in available_backends():
        pytest.skip(f"{backend} back-end not installed")


def _helmholtz_like(n=400, seed=0):
    """A 2-D five-point Laplacian minus k^2, plus a random unsymmetric complex part: the
    kind of indefinite, unsymmetric system the coupled u-p problem produces."""
    m = int(np.sqrt(n))
    lap1 = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(m, m))
    lap = sp.kron(lap1, sp.eye(m)) + sp.kron(sp.eye(m), lap1)
    rng = np.random.default_rng(seed)
    coupling = sp.random(m * m, m * m, density=2.0 / (m * m), random_state=seed) * (1 + 2j)
    return (lap - 0.5 * sp.eye(m * m) + coupling + 0.3j * sp.diags(rng.random(m * m))).tocsr()


# Backward-stable LU on a system with cond ~ 1e3-1e4: the relative residual is a few
# multiples of machine epsilon times that; 1e-10 is a safe bound and still catches any
# wrong solve (a permutation or conjugation mistake gives residuals of order 1).
RESIDUAL = 1e-10


@pytest.mark.parametrize("backend", BACKENDS)
def test_complex_unsymmetric_residual(backend):
    _skip_if_missing(backend)
    a = _helmholtz_like()
    assert abs(a - a.T).max() > 0.1  # really unsymmetric
    rng = np.random.default_rng(1)
    b = rng.standard_normal(a.shape[0]) + 1j * rng.standard_normal(a.shape[0])
    lu = factorize(a, backend=backend)
    x = lu.solve(b)
    assert np.linalg.norm(a @ x - b) / np.linalg.norm(b) < RESIDUAL


@pytest.mark.parametrize("backend", BACKENDS)
def test_many_right_hand_sides_one_factorisation(backend):
    """Factorise once; a block of RHS equals the columns solved one by one."""
    _skip_if_missing(backend)
    a = _helmholtz_like(seed=3)
    rng = np.random.default_rng(2)
    b = rng.standard_normal((a.shape[0], 5)) + 1j * rng.standard_normal((a.shape[0], 5))
    lu = factorize(a, backend=backend)
    x = lu.solve(b)
    assert x.shape == b.shape
    assert np.linalg.norm(a @ x - b) / np.linalg.norm(b) < RESIDUAL
    np.testing.assert_allclose(lu.solve(b[:, 2]), x[:, 2], rtol=1e-12, atol=1e-14)
    assert lu.metadata["n_solves"] == 6


@pytest.mark.parametrize("backend", BACKENDS)
def test_real_matrix_complex_rhs(backend):
    """A real matrix with a complex load: real and imaginary parts solved separately."""
    _skip_if_missing(backend)
    a = _helmholtz_like().real.tocsr()
    rng = np.random.default_rng(4)
    b = rng.standard_normal(a.shape[0]) + 1j * rng.standard_normal(a.shape[0])
    x = factorize(a, backend=backend).solve(b)
    assert np.iscomplexobj(x)
    assert np.linalg.norm(a @ x - b) / np.linalg.norm(b) < RESIDUAL


@pytest.mark.parametrize("backend", BACKENDS)
def test_metadata_records_backend_and_options(backend):
    _skip_if_missing(backend)
    lu = factorize(_helmholtz_like(), backend=backend)
    meta = lu.metadata
    assert meta["backend"] == backend
    assert meta["n"] == 400 and meta["dtype"] == "complex128"
    expected = {"superlu": "permc_spec", "mumps": "ordering"}[backend]
    assert expected in meta["options"]
    assert meta["factor_time_s"] >= 0.0


def test_options_override_defaults():
    lu = factorize(_helmholtz_like(), backend="superlu", permc_spec="COLAMD")
    assert lu.options["permc_spec"] == "COLAMD"
    assert lu.options["diag_pivot_thresh"] == 0.01


def test_auto_prefers_mumps_when_present():
    lu = factorize(sp.eye(3, format="csr"), backend="auto")
    assert lu.backend == default_backend()
    assert default_backend() == ("mumps" if "mumps" in available_backends() else "superlu")


@pytest.mark.mumps
def test_mumps_is_installed():
    """scripts/setup.sh installs MUMPS; this fails where it did not."""
    assert "mumps" in available_backends()


@pytest.mark.parametrize("matrix, match", [
    (sp.random(3, 4, density=0.5, format="csr"), r"matrix.shape=\(3, 4\) is not allowed"),
    ("abc", r"matrix of type str is not allowed"),
    (sp.csr_matrix(np.array([[1.0, np.nan], [0.0, 1.0]])), r"NaN or infinite"),
])
def test_bad_matrix(matrix, match):
    with pytest.raises(ValueError, match=match):
        factorize(matrix, backend="superlu")


def test_bad_backend_and_rhs():
    with pytest.raises(ValueError, match=r"backend='umfpack' is not allowed: must be one of"):
        factorize(sp.eye(3), backend="umfpack")
    lu = factorize(sp.eye(3), backend="superlu")
    with pytest.raises(ValueError, match=r"rhs.shape=\(4,\) is not allowed: must be \(3,\)"):
        lu.solve(np.ones(4))
    with pytest.raises(ValueError, match=r"rhs\[1\]=nan is not allowed: every entry must be "
                                         r"finite"):
        lu.solve(np.array([1.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"rhs\[2\]=\[0\.0, inf\] is not allowed"):
        lu.solve(np.array([[1.0, 0.0], [0.0, 0.0], [0.0, np.inf]]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_solution_outlives_a_temporary_factorisation(backend):
    """``factorize(A).solve(b)`` in one expression: 2 I x = 1 gives x = 1/2 exactly. (A
    solution that aliased the solver's buffers came back halved once the factorisation
    was released.)"""
    _skip_if_missing(backend)
    x = factorize(sp.eye(5, format="csr") * 2.0, backend=backend).solve(np.ones(5))
    np.testing.assert_array_equal(x, np.full(5, 0.5))


def _laplacian_3d(m):
    """The 7-point Laplacian of an ``m^3`` grid plus a complex shift: a 3-D sparse matrix
    whose factors (nested dissection) are several times the matrix."""
    lap1 = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(m, m))
    eye = sp.eye(m)
    lap = (sp.kron(sp.kron(lap1, eye), eye) + sp.kron(sp.kron(eye, lap1), eye)
           + sp.kron(sp.kron(eye, eye), lap1))
    return (lap + (0.1 + 0.05j) * sp.eye(m ** 3)).tocsr()


@pytest.mark.mumps
def test_mumps_goes_out_of_core_where_its_estimate_does_not_fit(tmp_path, monkeypatch):
    """``out_of_core="auto"``: in core under the memory available now; with a budget
    between MUMPS's two estimates, out of core, its factor files in ``$MUMPS_OOC_TMPDIR``
    while the factorisation lives and gone after, and the same solution to round-off
    (the same backward-stable LU, :data:`RESIDUAL`); under both estimates a MemoryError
    naming them."""
    from vibroacoustic.solve.direct import IN_CORE_MEMORY_FRACTION

    _skip_if_missing("mumps")
    monkeypatch.setenv("MUMPS_OOC_TMPDIR", str(tmp_path))
    a = _laplacian_3d(25)
    b = np.random.default_rng(5).standard_normal(a.shape[0]) + 0j
    in_core = factorize(a, backend="mumps")
    estimate = in_core.metadata["estimated_bytes"]
    assert in_core.metadata["out_of_core"] is False
    assert 0 < estimate["out_of_core"] < estimate["in_core"] / 2
    assert list(tmp_path.iterdir()) == []
    between = (estimate["out_of_core"] + estimate["in_core"]) / 2 / IN_CORE_MEMORY_FRACTION
    ooc = factorize(a, backend="mumps", memory_bytes=between)
    assert ooc.metadata["out_of_core"] is True
    assert [f.name[:6] for f in tmp_path.iterdir()] and \
        all(f.name.startswith("mumps_") for f in tmp_path.iterdir())
    x, y = in_core.solve(b), ooc.solve(b)
    assert np.linalg.norm(a @ y - b) / np.linalg.norm(b) < RESIDUAL
    assert np.linalg.norm(x - y) / np.linalg.norm(x) < RESIDUAL
    del ooc
    assert list(tmp_path.iterdir()) == []
    assert factorize(a, backend="mumps", out_of_core=True).metadata["out_of_core"] is True
    with pytest.raises(MemoryError, match=r"needs an estimated .* GB in core and .* GB out "
                                          r"of core; .* GB are available"):
        factorize(a, backend="mumps", memory_bytes=estimate["out_of_core"] / 2)
    with pytest.raises(ValueError, match="out_of_core='yes' is not allowed"):
        factorize(a, backend="mumps", out_of_core="yes")


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_strided_view_of_the_entries_is_accepted(backend):
    """``A.real`` of a complex sparse matrix keeps a strided view of the entries, which
    SuperLU refused ("sparse matrix arrays must be 1-D C-contiguous"); it is copied."""
    _skip_if_missing(backend)
    a = sp.csc_matrix(_helmholtz_like())
    real = a.real
    assert not real.data.flags.c_contiguous  # the case being tested
    b = np.ones(a.shape[0])
    x = factorize(real, backend=backend).solve(b)
    assert np.linalg.norm(real @ x - b) / np.linalg.norm(b) < RESIDUAL
