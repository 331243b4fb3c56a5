"""Batched element matrices of the split elasticity forms against the forms themselves.

:func:`vibroacoustic.system.elasticity_blocks.assemble_subdomain_matrices` replaces the
form-by-form scikit-fem assembly of :mod:`vibroacoustic.physics.elasticity` in
:class:`~vibroacoustic.system.StructuralModel`. Two references:

* the forms, assembled by scikit-fem on the same quadrature: the matrices must agree to
  rounding. Both sum the same products over the same quadrature points, only in another
  order, so the difference is a few ulps of the largest entry; ``1e-12`` of it leaves room
  for that and still catches any wrong index or term (an error there is O(1));
* rigid-body motion, exactly: a translation or an infinitesimal rotation has zero strain
  and zero divergence (``K r = 0``), and a unit translation's mass is the volume.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from skfem import Basis, ElementTetP1, ElementTetP2, ElementVector

from tests.meshes import box, quarter_annulus
from vibroacoustic.physics.elasticity import (
    divergence_form,
    mass_form,
    pressure_divergence_form,
    pressure_mass_form,
    shear_form,
)
from vibroacoustic.system.affine import AffineOperator, Coefficient, _select
from vibroacoustic.system.elasticity_blocks import assemble_subdomain_matrices

ROUNDING = 1e-12


def _split(mesh, mixed_x: float):
    """Two subdomains: ``solid`` (centroid x < mixed_x) and ``rubber`` (the rest)."""
    centroid_x = mesh.p[0, mesh.t].mean(axis=0)
    rubber = np.flatnonzero(centroid_x >= mixed_x)
    solid = np.flatnonzero(centroid_x < mixed_x)
    return {"solid": solid, "rubber": rubber}


def _bases(mesh, groups, mixed=("rubber",)):
    everything = np.sort(np.concatenate(list(groups.values())))
    basis = Basis(mesh, ElementVector(ElementTetP2()), intorder=4, elements=everything)
    mixed_el = np.sort(np.concatenate([groups[m] for m in mixed]))
    pressure = Basis(mesh, ElementTetP1(), intorder=4, elements=mixed_el)
    return basis, pressure


def _relative(a: sp.spmatrix, b: sp.spmatrix) -> float:
    assert a.shape == b.shape
    return abs(a - b).max() / abs(b).max()


MESHES = {
    "straight box": lambda: box((1.0, 0.5, 0.3), (4, 2, 2)),
    "curved quarter annulus": lambda: quarter_annulus(0.5, 1.0, 0.2, 2, n_axial=2),
}


@pytest.mark.parametrize("kind", sorted(MESHES))
def test_blocks_equal_the_forms(kind):
    mesh = MESHES[kind]()
    groups = _split(mesh, 0.6)
    assert all(g.size for g in groups.values())
    basis, pressure = _bases(mesh, groups)
    blocks = assemble_subdomain_matrices(basis, groups, ("rubber",), pressure)
    for name, elements in groups.items():
        sub = Basis(mesh, ElementVector(ElementTetP2()), intorder=4, elements=elements)
        b = blocks[name]
        assert _relative(b.shear, shear_form.assemble(sub)) < ROUNDING
        assert _relative(b.mass, mass_form.assemble(sub)) < ROUNDING
        if name == "rubber":
            assert b.divergence is None
            psub = Basis(mesh, ElementTetP1(), intorder=4, elements=elements)
            assert _relative(b.coupling, pressure_divergence_form.assemble(sub, psub)) < ROUNDING
            assert _relative(b.pressure_mass, pressure_mass_form.assemble(psub)) < ROUNDING
        else:
            assert b.coupling is None and b.pressure_mass is None
            assert _relative(b.divergence, divergence_form.assemble(sub)) < ROUNDING


def test_rigid_body_motion_is_strain_free_and_weighs_the_volume():
    """Exact: ``K_mu r = K_lambda r = B r = 0`` for the 6 rigid-body modes; the
    translation's mass ``t^T M t`` is the volume of the (curved) subdomain."""
    mesh = quarter_annulus(0.5, 1.0, 0.2, 2, n_axial=2)
    groups = _split(mesh, 0.6)
    basis, pressure = _bases(mesh, groups)
    blocks = assemble_subdomain_matrices(basis, groups, ("rubber",), pressure)
    # One location per vector DOF (numbered 3 s + k): component k of the mode there.
    comp = np.tile(np.arange(3), basis.N // 3)
    loc = basis.doflocs
    modes = [np.where(comp == k, 1.0, 0.0) for k in range(3)]
    for axis in np.eye(3):
        rot = np.cross(axis, loc.T)  # (N, 3): velocity of each DOF's location
        modes.append(rot[np.arange(basis.N), comp])
    for name, b in blocks.items():
        scale = abs(b.shear).max()
        for r in modes:
            assert np.abs(b.shear @ r).max() < ROUNDING * scale * np.abs(r).max()
            if b.divergence is not None:
                assert np.abs(b.divergence @ r).max() < ROUNDING * scale * np.abs(r).max()
            else:
                assert np.abs(b.coupling @ r).max() < ROUNDING * scale * np.abs(r).max()
        volume = Basis(mesh, ElementTetP1(), intorder=4, elements=groups[name]).dx.sum()
        for k in range(3):
            assert modes[k] @ (b.mass @ modes[k]) == pytest.approx(volume, rel=ROUNDING)


def test_bad_input_is_named():
    mesh = box((1.0, 0.5, 0.3), (2, 1, 1))
    groups = _split(mesh, 0.5)
    basis, pressure = _bases(mesh, groups)
    with pytest.raises(ValueError, match="pressure_basis=None"):
        assemble_subdomain_matrices(basis, groups, ("rubber",))
    with pytest.raises(ValueError, match=r"mixed=\['ring'\].*ring"):
        assemble_subdomain_matrices(basis, groups, ("ring",), pressure)
    with pytest.raises(ValueError, match="basis.elem=ElementTetP2"):
        assemble_subdomain_matrices(Basis(mesh, ElementTetP2()), groups)
    part = Basis(mesh, ElementVector(ElementTetP2()), elements=groups["solid"])
    with pytest.raises(ValueError, match="subdomain 'rubber'.*not in the basis"):
        assemble_subdomain_matrices(part, groups)


def _random(shape, density, seed):
    return sp.random(*shape, density=density, random_state=seed, format="csr")


def test_affine_operator_sums_terms_with_different_patterns():
    """``A(omega)`` equals the explicit sum ``sum_j f_j(omega) A_j`` (exact up to rounding)
    whether the terms share a pattern or not."""
    k, m = _random((40, 40), 0.1, 1), _random((40, 40), 0.05, 2)
    c = _random((40, 40), 0.02, 3) * (1 + 2j)
    f = [Coefficient("1", lambda w: 1.0), Coefficient("-w2", lambda w: -w * w),
         Coefficient("iw", lambda w: 1j * w)]
    for terms in ([(f[0], k), (f[1], m), (f[2], c)], [(f[0], k), (f[1], 2 * k)]):
        op = AffineOperator(terms)
        omega = 3.7
        expected = sum(fn(omega) * a for fn, a in terms).toarray()
        np.testing.assert_allclose(op(omega).toarray(), expected, rtol=0, atol=1e-13)


def test_scaled_operator_is_the_scaled_sum_on_the_same_patterns():
    """``scaled(r, c)(omega)`` equals ``diag(r) A(omega) diag(c)`` (to rounding: each entry
    is two products more) for terms of different patterns, one of them complex; the scaled
    terms share their index arrays, the union and the positions with the operator (only
    their entries are new: the reduced sweep scales the largest operators of the glider)."""
    k, m = _random((40, 40), 0.1, 1), _random((40, 40), 0.05, 2)
    c = _random((40, 40), 0.02, 3) * (1 + 2j)
    f = [Coefficient("1", lambda w: 1.0), Coefficient("-w2", lambda w: -w * w),
         Coefficient("iw", lambda w: 1j * w)]
    op = AffineOperator([(f[0], k), (f[1], m), (f[2], c)])
    rng = np.random.default_rng(6)
    r, s = rng.uniform(0.1, 10.0, 40), rng.uniform(0.1, 10.0, 40)
    scaled = op.scaled(r, s)
    omega = 3.7
    expected = (sp.diags(r) @ op(omega) @ sp.diags(s)).toarray()
    np.testing.assert_allclose(scaled(omega).toarray(), expected, rtol=1e-14, atol=1e-14)
    assert scaled._pattern is op._pattern and scaled._positions is op._positions
    for a, b in zip(scaled.matrices, op.matrices):
        assert np.shares_memory(a.indices, b.indices) and np.shares_memory(a.indptr, b.indptr)
        assert not np.shares_memory(a.data, b.data) and a.dtype == b.dtype
    with pytest.raises(ValueError, match=r"rows of shape \(39,\) is not allowed"):
        op.scaled(r[:-1], s)
    with pytest.raises(ValueError, match="cols of shape"):
        op.scaled(r, np.full(40, np.nan))


@pytest.mark.parametrize("order", ["increasing", "shuffled"])
def test_submatrix_equals_scipy_indexing(order):
    a = _random((50, 60), 0.1, 4)
    rng = np.random.default_rng(5)
    rows, cols = np.sort(rng.choice(50, 30, replace=False)), np.sort(rng.choice(60, 45,
                                                                                replace=False))
    if order == "shuffled":
        rows, cols = rng.permutation(rows), rng.permutation(cols)
    sub = _select(a, rows, cols)
    assert sub.has_sorted_indices
    np.testing.assert_array_equal(sub.toarray(), a[rows][:, cols].toarray())
    op = AffineOperator([(Coefficient("1", lambda w: 1.0), a)]).submatrix(rows, cols)
    np.testing.assert_array_equal(op(1.0).toarray(), a[rows][:, cols].toarray())


def test_operators_that_share_terms_evaluate_as_when_built_alone():
    """Two operators restricted with one ``shared`` dict (common terms, one union and one
    array of positions per common term) give the same ``A(omega)``, to the bit, as each
    restricted alone; and they do share those arrays."""
    import scipy.sparse as sp

    from vibroacoustic.system.affine import MINUS_OMEGA_SQUARED, ONE, AffineOperator, Coefficient

    rng = np.random.default_rng(3)
    n = 60
    common = [sp.random(n, n, density=0.1, random_state=k, format="csr") for k in range(3)]
    # each operator's own term on a common term's pattern (as the rings' blocks lie in the
    # structure's), so that the two unions are equal
    own = [sp.csr_matrix((rng.random(common[0].nnz), common[0].indices, common[0].indptr),
                         shape=(n, n)) for _ in range(2)]
    coefficients = [ONE, MINUS_OMEGA_SQUARED, Coefficient("omega^3", lambda w: w ** 3)]
    ring = Coefficient("ring", lambda w: 2.0 + 0.1j)
    full = [AffineOperator(list(zip(coefficients, common)) + [(ring, m)]) for m in own]
    keep = np.sort(rng.choice(n, size=45, replace=False))
    shared: dict = {}
    together = [op.submatrix(keep, keep, shared) for op in full]
    alone = [op.submatrix(keep, keep) for op in full]
    for a, b in zip(together, alone):
        for omega in (1.0, 7.5):
            assert (a(omega) != b(omega)).nnz == 0
    assert together[0]._pattern is together[1]._pattern
    assert together[0]._positions[1] is not None
    assert all(together[0]._positions[q] is together[1]._positions[q] for q in range(3))
