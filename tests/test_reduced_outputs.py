"""Surface averages of the wing response (vibroacoustic.post.acceleration) against closed
forms, and the reduced-coordinate outputs against the full-order ones on ``x = V y``
(identities: the interpolation is linear, the mean square a Hermitian form and the power
sesquilinear, so only rounding separates them)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from geometry import names
from vibroacoustic.models.glider import GliderSweep
from vibroacoustic.post.acceleration import SurfaceAcceleration
from vibroacoustic.post.power import wet_surface_power
from vibroacoustic.post.reduced import ReducedSurfaceAcceleration, ReducedWetSurfacePower


@pytest.fixture(scope="module")
def water():
    return GliderSweep(("none",), medium="water", drives=("x",), keep_fluid_terms=True)


def test_kept_fluid_terms_are_those_the_operator_was_built_from(water):
    """With ``keep_fluid_terms`` the acoustic model keeps its own terms; each PML term
    (coefficient other than ``1`` and ``-omega^2``, which also hold the structure) of the
    restricted operator is the sum of the model's terms of that coefficient (the layer's
    volume and its outer wall share some) on the active pressure unknowns, to rounding."""
    assert water.acoustic._terms is not None
    n_u = water.structure.n_dofs
    active = water.active
    pressure = active[active >= n_u] - n_u
    split = int(np.count_nonzero(active < n_u))
    operator = water.operators["none"]
    summed: dict = {}
    for coefficient, matrix in water.acoustic.terms:
        if coefficient.name not in ("1", "-omega^2"):
            summed[coefficient] = summed.get(coefficient, 0) + sp.csr_matrix(matrix)
    assert summed
    for coefficient, matrix in summed.items():
        restricted = operator.matrices[operator.coefficients.index(coefficient)]
        expected = matrix[pressure][:, pressure]
        assert restricted[:split].nnz == 0 and restricted[:, :split].nnz == 0
        assert abs(restricted[split:, split:] - expected).max() <= 1e-12 * abs(expected).max(), \
            coefficient.name


def _u(sweep, field):
    """Displacement DOFs of ``field(x) -> (3, n)`` on the structure's P2 DOF locations
    (exact for a field of degree <= 2)."""
    basis = sweep.structure.basis
    comp = np.arange(basis.N) % 3
    values = field(basis.doflocs)
    u = np.zeros(sweep.structure.n_dofs)
    u[: basis.N] = values[comp, np.arange(basis.N)]
    return u


def test_rigid_translation_rms_mean_and_vector_agree(water):
    """``u = (1, -2, 2) / omega^2`` m: ``a = -(1, -2, 2)`` everywhere, so the mean vector is
    ``a`` and RMS = mean |a| = |a| = 3 m/s^2 (rounding of the area sums: 1e-13)."""
    omega = 2 * np.pi * 50.0
    d = np.array([1.0, -2.0, 2.0])
    u = _u(water, lambda x: np.broadcast_to(d[:, None] / omega ** 2, x.shape))
    out = water.response(u, omega)
    np.testing.assert_allclose(out.vector, -d, rtol=1e-13)
    assert out.rms == pytest.approx(3.0, rel=1e-13)
    assert out.mean_abs == pytest.approx(3.0, rel=1e-13)


def test_rms_of_a_linear_field_on_the_flat_drive_face(water):
    """On the drive face (flat, in x = 0) the field ``u = (y, 0, 0)`` m gives
    ``RMS^2 = omega^4 (1/S) int y^2 dS`` with, for each flat triangle of area ``A`` and
    vertex ordinates ``y_i``, ``int_T y^2 = (A/6)(y_1^2 + y_2^2 + y_3^2 + y_1 y_2 + y_2 y_3
    + y_3 y_1)`` (exact; the 4th-order quadrature is exact for it, so rounding only:
    1e-12). The mean magnitude ``(1/S) int |y| dS`` is below the RMS (Cauchy-Schwarz) and,
    on the inscribed polygon of the disc of radius R, near the disc's
    ``(4 R / 3 pi) / (R / 2) = 0.849`` of it (1 % for the polygon)."""
    mesh = water.mesh
    facets = water.structure.facets(names.DRIVE)
    response = SurfaceAcceleration(mesh, facets)
    omega = 3.0
    u = _u(water, lambda x: np.stack([x[1], 0 * x[1], 0 * x[1]]))
    out = response(u, omega)
    tri = mesh.p[:, mesh.facets[:, facets]]  # (3 coords, 3 vertices, n facets)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0],
                                         axis=0), axis=0)
    y = tri[1]
    integral = np.sum(area / 6 * (y[0] ** 2 + y[1] ** 2 + y[2] ** 2 + y[0] * y[1]
                                  + y[1] * y[2] + y[2] * y[0]))
    expected = omega ** 2 * np.sqrt(integral / area.sum())
    assert response.area == pytest.approx(area.sum(), rel=1e-12)
    assert out.rms == pytest.approx(expected, rel=1e-12)
    assert out.mean_abs < out.rms
    assert out.mean_abs / out.rms == pytest.approx(8 / (3 * np.pi), rel=0.01)
    np.testing.assert_allclose(out.vector[1:], 0.0, atol=1e-15)


def test_acceleration_and_power_from_reduced_coordinates(water):
    """Random basis of 5 columns on the active DOFs, random ``y`` of one and of three
    columns: the wing acceleration (vector, mean magnitude, RMS from the Hermitian form)
    and the wet-surface power agree with the full-order functions to 1e-12 relative
    (rounding of sums over a few thousand quadrature points; 1e-10 for the power, a
    difference of products)."""
    rng = np.random.default_rng(0)
    n = water.n_full
    basis = np.zeros((n, 5), complex)
    basis[water.active] = (rng.standard_normal((water.active.size, 5))
                           + 1j * rng.standard_normal((water.active.size, 5)))
    omega = 2 * np.pi * 700.0
    accel = ReducedSurfaceAcceleration(water.response, water.coupled.split(basis)[0])
    np.testing.assert_array_equal(accel.gram, accel.gram.conj().T)
    power = ReducedWetSurfacePower(water.coupled, basis)
    y1 = rng.standard_normal(5) + 1j * rng.standard_normal(5)
    y3 = rng.standard_normal((5, 3)) + 1j * rng.standard_normal((5, 3))
    reduced1, full1 = accel(y1, omega), water.response(basis @ y1, omega)
    np.testing.assert_allclose(reduced1.vector, full1.vector, rtol=1e-12)
    assert reduced1.mean_abs == pytest.approx(full1.mean_abs, rel=1e-12)
    assert reduced1.rms == pytest.approx(full1.rms, rel=1e-12)
    assert power(y1, omega) == pytest.approx(
        wet_surface_power(water.coupled, basis @ y1, omega), rel=1e-10)
    reduced3, full3 = accel(y3, omega), water.response(basis @ y3, omega)
    assert reduced3.vector.shape == (3, 3) and reduced3.rms.shape == (3,)
    for got, want in zip(reduced3, full3):
        np.testing.assert_allclose(got, want, rtol=1e-12)
    np.testing.assert_allclose(power(y3, omega), [
        wet_surface_power(water.coupled, basis @ y3[:, j], omega) for j in range(3)],
        rtol=1e-10)
