r"""The outgoing-wave power on a sphere (:mod:`vibroacoustic.post.outgoing`).

``p_nm(r) = a_nm h_n^(2)(kr) + b_nm j_n(kr)`` on a sphere ``r = R`` in the fluid, from the
harmonic moments of ``p`` and of the discrete flux; ``W_out = sum |a_nm|^2 / (2 rho c
k^2)``. Closed forms first (no FE), then the sphere meshes of
tests/test_acoustics_sphere.py (sphere ``a = 0.1 m``, fluid to ``R = 0.2 m`` in 4 layers,
PML ``L = 0.1 m`` in 6 layers with absorption 4 and the BGT2 termination, triangles of
0.4 a, P2; or BGT1/BGT2 at ``R``), the surfaces ``fluid_pml_interface`` (``R = 0.2 m``)
and ``control_surface`` (0.15 m). Exact solutions: :mod:`exact.spheres` (a sphere whose
surface moves with ``U P_n(cos theta)``, ``n = 0, 1, 2``). Then the glider (slow).

What the error budget is made of: the FE solution's own error (P2, the curved sphere),
measured 0.001-0.005 dB on ``W_out``, against the wet-surface power's 0.001-0.35 dB
(its near-field amplification ``~ 2 / (ka)^3``) and negative power for the quadrupole
at 100-500 Hz; the degree ``N = ceil(kR) + 8`` leaves ``< 1e-19`` of the power out.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import eval_legendre, roots_legendre, spherical_jn

from exact.spheres import hankel2, radiating_sphere_power
from geometry import names
from geometry.spheres import (
    ABSORBING_BOUNDARY,
    CONTROL_SURFACE,
    FLUID_INNER,
    build_sphere_mesh,
    sphere_normal_from,
)
from vibroacoustic.materials import WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile
from vibroacoustic.post import OutgoingWavePower, outgoing_amplitudes, prescribed_velocity_power
from vibroacoustic.post.outgoing import (
    default_degree,
    mode_degrees,
    real_spherical_harmonics,
    surface_degree,
)
from vibroacoustic.solve.direct import factorize
from vibroacoustic.system import AcousticModel

A, R, L = 0.1, 0.2, 0.1
FLUID = [names.FLUID, FLUID_INNER]
#: The wet-surface power's tolerance in tests/test_acoustics_sphere.py (monopole and
#: dipole; the quadrupole's is 0.1 dB): W_out is held to it at every frequency.
TOL_DB = 0.05
SURFACES = [names.FLUID_PML_INTERFACE, CONTROL_SURFACE]


def _normal_velocity(n):
    """Surface velocity ``P_n(cos theta)`` (m/s) along the normal into the fluid."""
    def vn(x, normal):
        return eval_legendre(n, x[2] / np.linalg.norm(x, axis=0))
    return vn


def _mesh(path, pml=True, curved=True):
    build_sphere_mesh(path, radius=A, fluid_radius=R, surface_size=0.4, fluid_layers=4,
                      pml_thickness=L if pml else 0.0, pml_layers=6, curved=curved)
    return load_mesh(path, normal_from=sphere_normal_from())


def _pml_model(mesh, absorption=4.0, rigid_wall=False):
    prof = PMLProfile(R, L, WATER.sound_speed, absorption=absorption, sublayers=6,
                      frequency_shift=2 * WATER.sound_speed / R)
    return AcousticModel(mesh, WATER, FLUID, pml_subdomains=[names.PML], pml=prof,
                         pml_outer=None if rigid_wall else names.PML_OUTER)


def _solve(model, frequency_hz, modes=(0, 1, 2)):
    """``{n: (pressure, velocity function)}`` for surface velocities ``P_n``, one
    factorisation."""
    omega = 2 * np.pi * frequency_hz
    d = model.dofs
    lu = factorize(model.operator()(omega)[d][:, d])
    out = {}
    for n in modes:
        vn = _normal_velocity(n)
        x = np.zeros(model.n_dofs, dtype=complex)
        x[d] = lu.solve(model.normal_velocity_load(names.WET_SURFACE, vn)(omega)[d])
        out[n] = x, vn
    return out


def _db(value, exact):
    return 10 * np.log10(value / exact) if value > 0 else np.inf


def _exact_power(n, frequency_hz):
    return radiating_sphere_power(n=n, radius=A, omega=2 * np.pi * frequency_hz,
                                  density=WATER.density, sound_speed=WATER.sound_speed)


@pytest.fixture(scope="module")
def pml_mesh(tmp_path_factory):
    return _mesh(tmp_path_factory.mktemp("out") / "pml.msh")


@pytest.fixture(scope="module")
def abc_mesh(tmp_path_factory):
    return _mesh(tmp_path_factory.mktemp("out") / "abc.msh", pml=False)


@pytest.fixture(scope="module")
def water_pml(pml_mesh):
    return _pml_model(pml_mesh)


@pytest.fixture(scope="module")
def outgoing(water_pml):
    """Both spheres with ``N = ceil(kR) + 8`` at 2 kHz (10 on both)."""
    return {s: OutgoingWavePower(water_pml, s, max_frequency_hz=2000.0) for s in SURFACES}


# --- closed forms, no FE ------------------------------------------------------------

def test_hankel_is_outgoing_and_the_split_inverts_the_wronskian():
    """``h_n^(2) x e^{ix} -> i^(n+1)`` (so ``h_n^(2)(kr) e^{i omega t}`` travels out as
    ``exp(i(omega t - kr))``); ``h_n j_n' - h_n' j_n = i / x^2``; the split returns the
    ``(a, b)`` a field ``a h_n + b j_n`` was made of, for ``n = 0..6`` at ``kR`` from 0.05
    (the glider's 10 Hz in water) to 8: ``a`` to 1e-9, ``b`` to the round-off of ``P``
    (at ``n = 6``, ``x = 0.05`` its part ``b j_n`` is 1e-22 of ``a h_n``: lost, as it is
    in any field)."""
    x = 1e5  # the next term is n (n + 1) / (2 i x) of the first
    for n in range(7):
        assert hankel2(n, x) * x * np.exp(1j * x) == pytest.approx(1j ** (n + 1), abs=3e-4)
    degrees = np.arange(7)
    rng = np.random.default_rng(1)
    for x in (0.05, 0.5, 2.0, 8.0):
        h, dh = hankel2(degrees, x), hankel2(degrees, x, True)
        j, dj = spherical_jn(degrees, x), spherical_jn(degrees, x, True)
        np.testing.assert_allclose(x**2 * (h * dj - dh * j), 1j, rtol=1e-9)
        a = rng.standard_normal(7) + 1j * rng.standard_normal(7)
        b = 1e3 * (rng.standard_normal(7) + 1j * rng.standard_normal(7))
        k, radius = 2.0, x / 2.0
        pressure, derivative = a * h + b * j, k * (a * dh + b * dj)
        got_a, got_b = outgoing_amplitudes(pressure, derivative, degrees, k, radius)
        np.testing.assert_allclose(got_a, a, rtol=1e-9)
        # b to the round-off of P, which its field j_n is a part 1e-16 |a h_n / b j_n| of
        assert np.all(np.abs(got_b - b) <= 1e-12 * np.abs(a * h / j) + 1e-9 * np.abs(b))
        # a standing field alone has no outgoing part, however large
        only_b, _ = outgoing_amplitudes(b * j, k * b * dj, degrees, k, radius)
        assert np.abs(only_b).max() < 1e-9 * np.abs(b).max()


def test_normalisation_against_the_sphere_closed_forms():
    """``W_out = |a|^2 / (2 rho c k^2)`` of the exact sphere fields ``p = -i rho c U
    h_n(kr) / h_n'(ka) P_n(cos theta)`` (``P_n = sqrt(4 pi / (2n + 1)) Y_n0``) is
    ``radiating_sphere_power`` to round-off, ``n = 0, 1, 2``, 100 Hz to 2 kHz, on any
    sphere ``R > a``."""
    rc = WATER.characteristic_impedance
    for frequency_hz in (100.0, 1000.0, 2000.0):
        omega = 2 * np.pi * frequency_hz
        k = omega / WATER.sound_speed
        for n in (0, 1, 2):
            amp = -1j * rc / hankel2(n, k * A, True) * np.sqrt(4 * np.pi / (2 * n + 1))
            for radius in (0.15, 0.2, 0.81):
                pressure = np.array([amp * hankel2(n, k * radius)])
                derivative = np.array([amp * k * hankel2(n, k * radius, True)])
                a, _ = outgoing_amplitudes(pressure, derivative, np.array([n]), k, radius)
                w_out = abs(a[0]) ** 2 / (2 * rc * k * k)
                assert w_out == pytest.approx(_exact_power(n, frequency_hz), rel=1e-10)


def test_no_cancellation_at_low_kr():
    """For an outgoing mode at ``kR << 1`` the two terms of ``a = -i x^2 [j_n' P - j_n D /
    k]`` are ``n / (2n+1)`` and ``(n+1) / (2n+1)`` of ``a`` (real, positive): they add
    (to ``O(x^2)``: 2e-4 at ``x = 0.02``)."""
    x = 0.02
    for n in range(6):
        h, dh = hankel2(n, x), hankel2(n, x, True)
        first = -1j * x**2 * spherical_jn(n, x, True) * h
        second = 1j * x**2 * spherical_jn(n, x) * dh
        assert first == pytest.approx(n / (2 * n + 1), abs=1e-3)
        assert second == pytest.approx((n + 1) / (2 * n + 1), abs=1e-3)
        assert first + second == pytest.approx(1.0, rel=1e-12)


def test_real_spherical_harmonics_are_orthonormal():
    """``oint Y_nm Y_n'm' dOmega = delta`` up to ``N = 12`` by Gauss-Legendre (40) x
    trapezoid (80), exact for these degrees (3e-14 measured); ``Y_00 = 1 / sqrt(4 pi)``,
    ``Y_10 = sqrt(3 / (4 pi)) cos theta``; the ordering ``n^2 + n + m``."""
    degree = 12
    mu, w = roots_legendre(40)
    phi = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    theta, azimuth = np.meshgrid(np.arccos(mu), phi, indexing="ij")
    weights = np.outer(w, np.full(80, 2 * np.pi / 80)).ravel()
    dirs = np.stack([np.sin(theta) * np.cos(azimuth), np.sin(theta) * np.sin(azimuth),
                     np.cos(theta)])
    y = real_spherical_harmonics(degree, dirs).reshape((degree + 1) ** 2, -1)
    np.testing.assert_allclose((y * weights) @ y.T, np.eye(y.shape[0]), atol=1e-12)
    np.testing.assert_allclose(y[0], 1 / np.sqrt(4 * np.pi), rtol=1e-14)
    np.testing.assert_allclose(y[2], np.sqrt(3 / (4 * np.pi)) * np.cos(theta).ravel(),
                               atol=1e-14)
    assert mode_degrees(2).tolist() == [0, 1, 1, 1, 2, 2, 2, 2, 2]
    assert default_degree(0.3) == 9 and default_degree(100.0) == 40
    assert surface_degree(642) == 11 and surface_degree(2102) == 21


# --- the sphere meshes --------------------------------------------------------------

@pytest.mark.parametrize("frequency_hz", [100.0, 500.0, 1000.0, 2000.0])
def test_outgoing_power_equals_the_closed_forms(water_pml, outgoing, frequency_hz):
    """Sphere moving with ``P_n``, ``n = 0, 1, 2``, PML with BGT2 termination: ``W_out``
    on both spheres within :data:`TOL_DB` of the closed form. Measured (both spheres):
    -0.0009 .. -0.0012 dB (n = 0), -0.0015 .. -0.0017 dB (n = 1), -0.0040 .. -0.0050 dB
    (n = 2) at every frequency, where the wet-surface power is -0.001 dB (n = 0), -0.34,
    -0.014, -0.003, -0.004 dB (n = 1) and negative at 100 and 500 Hz, -0.064 and -0.012 dB
    at 1 and 2 kHz (n = 2). The flux of the projected field equals the wet-surface power
    (energy conservation, the discrete flux): measured within 0.003 dB, 0.01 dB allowed.
    The highest degree kept (10) holds < 1e-19 of ``W_out``."""
    omega = 2 * np.pi * frequency_hz
    for n, (x, vn) in _solve(water_pml, frequency_hz).items():
        exact = _exact_power(n, frequency_hz)
        wet = prescribed_velocity_power(water_pml, x, names.WET_SURFACE, vn)
        for surface in SURFACES:
            field = outgoing[surface].field(x, omega)
            assert field.power >= 0
            assert abs(_db(field.power, exact)) < TOL_DB, (surface, n)
            assert field.power == pytest.approx(outgoing[surface].power(x, omega), rel=1e-12)
            assert field.truncation < 1e-15
            if wet > 0:
                assert abs(_db(field.flux, wet)) < 0.01, (surface, n)
        assert outgoing[SURFACES[0]].degree == 10


@pytest.mark.parametrize("case", ["bgt2-quadrupole", "bgt1-dipole", "bgt1-quadrupole",
                                  "rigid-wall-monopole", "rigid-wall-dipole"])
def test_poor_truncation_leaves_the_outgoing_power(abc_mesh, pml_mesh, case):
    """At 100 Hz (``kR`` = 0.08), with a truncation that reflects or injects energy:
    BGT2 at ``R = 2a`` (active for ``n >= 2`` at small ``kR``), BGT1 at ``R = 2a`` (off
    by tens of dB for ``n >= 1``), a PML of absorption 1 neper with a rigid outer wall.
    ``W_out`` on the control sphere (BGT) or the fluid/PML interface (PML) against the
    closed form; the standing part ``b`` is 2 to 7e6 times the outgoing one.

    ====================  =============  ========  ==================  ===========
    case                  wet-surface    W_out     back-scatter off    ``|b / a|``
    ====================  =============  ========  ==================  ===========
    bgt2-quadrupole       negative       -0.034    -0.004              1.8e6
    bgt1-dipole           +25.3 dB       +0.27     -0.001              2.6e3
    bgt1-quadrupole       +57.2 dB       +0.12     -0.004              7.3e6
    rigid-wall-monopole   +13.2 dB       +0.14     +0.000              6.5e2
    rigid-wall-dipole     negative       +0.14     -0.001              1.3e3
    ====================  =============  ========  ==================  ===========

    Where ``W_out`` moves (0.1-0.3 dB) the outgoing wave itself has changed: the standing
    field ``b j_n`` hits the prescribed-velocity sphere, which scatters it back out as
    ``-b j_n'(ka) / h_n'(ka) h_n`` (for BGT1 and the dipole at low ``kR``, ``(a / R)^3 /
    4`` = 1/32 of ``a``: +0.27 dB). Removing that, ``a + b j_n'(ka) / h_n'(ka)`` gives
    the closed form within 0.005 dB in every case, 0.01 dB allowed; ``W_out`` itself is
    held to 0.05 dB where the scattering is negligible (the quadrupole on BGT2) and 0.3 dB
    elsewhere; the wet-surface power is off by more than 10 dB or negative."""
    frequency_hz = 100.0
    omega = 2 * np.pi * frequency_hz
    k = omega / WATER.sound_speed
    truncation, mode = case.rsplit("-", 1)
    n = {"monopole": 0, "dipole": 1, "quadrupole": 2}[mode]
    if truncation == "rigid-wall":
        model, surface = _pml_model(pml_mesh, absorption=1.0, rigid_wall=True), \
            names.FLUID_PML_INTERFACE
    else:
        model = AcousticModel(abc_mesh, WATER, FLUID, absorbing_boundary=ABSORBING_BOUNDARY,
                              abc_order=int(truncation[-1]))
        surface = CONTROL_SURFACE
    x, vn = _solve(model, frequency_hz, modes=(n,))[n]
    exact = _exact_power(n, frequency_hz)
    wet = prescribed_velocity_power(model, x, names.WET_SURFACE, vn)
    assert wet < 0 or abs(_db(wet, exact)) > 10.0
    field = OutgoingWavePower(model, surface, max_frequency_hz=frequency_hz).field(x, omega)
    assert field.power >= 0
    i = n * n + n  # the (n, 0) mode
    a, b = field.outgoing[i], field.standing[i]
    assert abs(b / a) > 1.0
    free = a + b * spherical_jn(n, k * A, True) / hankel2(n, k * A, True)
    scattered_off = field.power + (abs(free) ** 2 - abs(a) ** 2) / (
        2 * WATER.characteristic_impedance * k * k)
    assert abs(_db(scattered_off, exact)) < 0.01
    assert abs(_db(field.power, exact)) < (0.05 if case == "bgt2-quadrupole" else 0.3)


def test_straight_sided_sphere_needs_the_radial_correction(tmp_path):
    """Flat-faced layers (the glider's kind of mesh): the surfaces' points and edge nodes
    lie up to 3.2 % inside the sphere. At 1 and 2 kHz, where the PML reflects nothing
    measurable for ``n = 0, 1`` (``W_out`` and the wet-surface power then measure the same
    thing on the same solution), ``W_out`` with the first-order move onto ``r = R`` (of the
    pressure, and of the flux through the thin layer between) equals the wet-surface
    power: measured 0.001-0.005 dB on both spheres, 0.015 dB allowed; without it 0.007-0.13
    dB (the monopole at 1 kHz: 0.07 and 0.05 dB on the two spheres). Both
    differ from the closed form by the flat wet surface's own error (-0.13 .. -0.31 dB)."""
    mesh = _mesh(tmp_path / "straight.msh", curved=False)
    model = _pml_model(mesh)
    corrected = {s: OutgoingWavePower(model, s, degree=10) for s in SURFACES}
    plain = {s: OutgoingWavePower(model, s, degree=10, radial_correction=False)
             for s in SURFACES}
    assert 0.02 < corrected[SURFACES[0]].sphere_deviation < 0.05
    worst_plain = 0.0
    for frequency_hz in (1000.0, 2000.0):
        omega = 2 * np.pi * frequency_hz
        for n, (x, vn) in _solve(model, frequency_hz, modes=(0, 1)).items():
            wet = prescribed_velocity_power(model, x, names.WET_SURFACE, vn)
            for s in SURFACES:
                assert abs(_db(corrected[s].power(x, omega), wet)) < 0.015, (s, n)
                worst_plain = max(worst_plain, abs(_db(plain[s].power(x, omega), wet)))
    assert worst_plain > 0.05


def test_reduced_form_equals_the_full_one(water_pml, outgoing):
    """On reduced coordinates, ``W_out(V y)`` from the ``M x k`` modes of the basis alone
    (``ReducedOutgoingPower``) equals the full evaluation to round-off, for both ways of
    taking ``d_r p``; the moment matrices and the projector are real; the power of any
    field, random ones included, is >= 0."""
    rng = np.random.default_rng(7)
    basis = rng.standard_normal((water_pml.n_dofs, 5)) + 1j * rng.standard_normal(
        (water_pml.n_dofs, 5))
    y = rng.standard_normal((5, 3)) + 1j * rng.standard_normal((5, 3))
    omega = 2 * np.pi * 700.0
    gradient = OutgoingWavePower(water_pml, CONTROL_SURFACE, degree=6, derivative="gradient")
    for model in (outgoing[CONTROL_SURFACE], gradient):
        for matrix in (model.projector, model.pressure_moments, model.flux_stiffness,
                       model.flux_mass, model.gradient_moments):
            assert np.isrealobj(matrix)
        reduced = model.reduced(basis)
        full = np.asarray(model.power(basis @ y, omega))
        np.testing.assert_allclose(reduced(y, omega), full, rtol=1e-10)
        assert reduced(y[:, 0], omega) == pytest.approx(full[0], rel=1e-10)
        assert reduced.pressure_modes.shape == (model.degrees.size, 5)
        assert np.all(full >= 0)


def test_bad_input(water_pml, pml_mesh):
    """Errors name the parameter, the value and what is allowed."""
    with pytest.raises(ValueError, match=r"is not a sphere about centre=\[0.03, 0.0, 0.0\]"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, degree=4, centre=[0.03, 0.0, 0.0])
    with pytest.raises(ValueError, match="touch no physical fluid element"):
        OutgoingWavePower(water_pml, names.PML_OUTER, degree=4)
    with pytest.raises(ValueError, match="no element inside it"):
        OutgoingWavePower(water_pml, names.WET_SURFACE, degree=4)
    with pytest.raises(ValueError, match="boundary='hull' is not in the mesh"):
        OutgoingWavePower(water_pml, "hull", degree=4)
    with pytest.raises(ValueError, match="projection='lsq' is not allowed"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, projection="lsq")
    with pytest.raises(ValueError, match="derivative='normal' is not allowed"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, derivative="normal")
    with pytest.raises(ValueError, match="degree=-1 is not allowed"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, degree=-1)
    with pytest.raises(ValueError, match="degree=30 is not allowed"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, degree=30)
    with pytest.raises(ValueError, match="max_frequency_hz=-1.0 is not allowed"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, max_frequency_hz=-1.0)
    with pytest.warns(UserWarning, match="the outgoing power is truncated there"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, max_frequency_hz=2e4)
    model = OutgoingWavePower(water_pml, CONTROL_SURFACE, degree=2)
    with pytest.raises(ValueError, match="omega=-1.0 is not allowed"):
        model.power(np.zeros(water_pml.n_dofs), -1.0)
    with pytest.raises(ValueError, match="pressure_basis.shape"):
        model.reduced(np.zeros(water_pml.n_dofs))
    with pytest.raises(ValueError, match="sphere_tolerance=0.0 is not allowed"):
        OutgoingWavePower(water_pml, CONTROL_SURFACE, sphere_tolerance=0.0)
    assert pml_mesh is water_pml.mesh


# --- the glider (coarse mesh, configuration none) -------------------------------------

#: The compact-body grids of tests/test_low_frequency_power.py (``ka <= 0.3``).
GLIDER_GRID = {"water": (10.0, 20.0, 50.0, 100.0), "air": (10.0, 20.0, 30.0)}
#: The agreement that test asks of the FE power with the estimate, dB (the estimate's own
#: error is about ``(ka)^2 <= 0.08``).
GLIDER_TOL_DB = 0.5


@pytest.mark.slow
@pytest.mark.parametrize("medium", ["water", "air"])
def test_glider_outgoing_power_matches_the_compact_estimate(medium):
    """``GliderSweep(power_method="outgoing")``: the sweep's ``power`` (a direct run,
    drives x, y, z) is positive and within :data:`GLIDER_TOL_DB` of the compact-body
    estimate on the grid where the wet-surface power is negative. Measured (main after
    093eece, docs/low_frequency_power.md): in water x -0.00, -0.00, -0.01, -0.05 dB and y
    -0.00 .. +0.02 dB at 10, 20, 50, 100 Hz; z +0.00, +0.03, -0.30, -0.17 dB, where the
    rigid-motion estimate and its surface form (deformation included) differ by 0.3 dB:
    against the surface form all within 0.03 dB; in air -0.02 .. +0.01 dB at 10 and 20 Hz.
    The reduced form of the same output equals the full one on a random basis (1e-9). The
    metadata records the method."""
    from vibroacoustic.models.glider import GliderSweep
    from vibroacoustic.post import low_frequency_power

    sweep = GliderSweep(("none",), medium=medium, power_method="outgoing")
    grid = GLIDER_GRID[medium]
    low = low_frequency_power(sweep, grid)
    result = sweep.run(list(grid), progress=False, configurations=("none",),
                       method="direct")
    power = np.asarray(result.power["none"])
    assert power.shape == low.estimate.shape
    assert np.all(power > 0), f"W_out {power.tolist()} W"
    diff = 10 * np.log10(power / low.estimate)
    assert np.abs(diff).max() < GLIDER_TOL_DB, f"W_out - estimate {diff.tolist()} dB"
    assert sweep.metadata()["parameters"]["power_method"] == "outgoing"
    output = sweep.problem("none").outputs["power"]
    rng = np.random.default_rng(3)
    basis = rng.standard_normal((sweep.n_unknowns, 4)) + 1j * rng.standard_normal(
        (sweep.n_unknowns, 4))
    y = rng.standard_normal((4, 3)) + 0j
    omega = 2 * np.pi * grid[-1]
    np.testing.assert_allclose(output.reduced(basis)(y, omega),
                               output.evaluate(basis @ y, omega), rtol=1e-9)
