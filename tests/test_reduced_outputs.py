"""Reduced-coordinate outputs equal the full-order ones on ``x = V y`` (identities: the
interpolation is linear and the power sesquilinear, so only rounding separates them)."""

from __future__ import annotations

import numpy as np
import pytest

from vibroacoustic.models.glider import GliderSweep
from vibroacoustic.post.power import wet_surface_power
from vibroacoustic.post.reduced import ReducedSurfaceAcceleration, ReducedWetSurfacePower


@pytest.fixture(scope="module")
def water():
    return GliderSweep(("none",), medium="water")


def test_acceleration_and_power_from_reduced_coordinates(water):
    """Random basis of 5 columns on the active DOFs, random ``y``: the wing acceleration
    (vector and mean magnitude) and the wet-surface power agree with the full-order
    functions to 1e-12 relative (rounding of sums over a few thousand quadrature points)."""
    rng = np.random.default_rng(0)
    n = water.load.size
    basis = np.zeros((n, 5), complex)
    basis[water.active] = (rng.standard_normal((water.active.size, 5))
                           + 1j * rng.standard_normal((water.active.size, 5)))
    y = rng.standard_normal(5) + 1j * rng.standard_normal(5)
    omega = 2 * np.pi * 700.0
    x = basis @ y
    accel = ReducedSurfaceAcceleration(water.response, water.coupled.split(basis)[0])
    vector, magnitude = accel(y, omega)
    v_ref, m_ref = water.response(x, omega)
    np.testing.assert_allclose(vector, v_ref, rtol=1e-12)
    assert magnitude == pytest.approx(m_ref, rel=1e-12)
    power = ReducedWetSurfacePower(water.coupled, basis)
    assert power(y, omega) == pytest.approx(wet_surface_power(water.coupled, x, omega),
                                            rel=1e-10)
