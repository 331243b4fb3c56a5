"""Helmholtz + PML / Bayliss-Turkel on radiating spheres against closed forms.

Sphere ``a = 0.1 m`` (the glider hull's radius) in water or air, fluid to ``R = 0.2 m``,
then a PML ``L = 0.1 m`` in 6 element layers (= 6 sub-layers of constant sigma), absorption
4 nepers, ``sigma ~ r^2``, frequency shift ``2 c / R`` and a Bayliss-Turkel termination in
the stretched coordinate; or the Bayliss-Turkel condition itself at ``r = R``. Layered
quadratic mesh (:mod:`geometry.spheres`), 4 fluid layers, triangles of 0.4 a. P2 pressure.
Exact solutions: :mod:`exact.spheres` (Morse & Ingard 7.2; Junger & Feit ch. 6).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exact.spheres import (
    pulsating_sphere_impedance,
    radiating_sphere_power,
    radiating_sphere_pressure,
)
from geometry import names
from geometry.spheres import (
    ABSORBING_BOUNDARY,
    CONTROL_SURFACE,
    FLUID_INNER,
    build_sphere_mesh,
    sphere_normal_from,
)
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile, bayliss_turkel_residual, pml_stretch
from vibroacoustic.post import (
    closed_surface_power,
    far_field_pattern,
    kirchhoff_pressure,
    prescribed_velocity_power,
    pressure_at,
    sound_pressure_level_db,
    write_vtu,
)
from vibroacoustic.solve.direct import factorize
from vibroacoustic.system import AcousticModel

A, R, L = 0.1, 0.2, 0.1
FLUID = [names.FLUID, FLUID_INNER]


def _z_velocity(x, n):
    """Rigid translation along z with unit velocity: ``v_n = e_z . n``."""
    return n[2]


def _mesh(path, pml: bool, fluid_radius=R, fluid_layers=4, surface_size=0.4, pml_layers=6):
    build_sphere_mesh(path, radius=A, fluid_radius=fluid_radius, surface_size=surface_size,
                      fluid_layers=fluid_layers, pml_thickness=L if pml else 0.0,
                      pml_layers=pml_layers)
    return load_mesh(path, normal_from=sphere_normal_from())


def pml_model(mesh, fluid, fluid_radius=R, **profile):
    options = dict(absorption=4.0, sublayers=6, frequency_shift=2 * fluid.sound_speed
                   / fluid_radius)
    options.update(profile)
    prof = PMLProfile(fluid_radius, L, fluid.sound_speed, **options)
    return AcousticModel(mesh, fluid, FLUID, pml_subdomains=[names.PML], pml=prof,
                         pml_outer=names.PML_OUTER)


def solve(model, load, frequency_hz):
    omega = 2 * np.pi * frequency_hz
    d = model.dofs
    x = np.zeros(model.n_dofs, dtype=complex)
    x[d] = factorize(model.operator()(omega)[d][:, d]).solve(load(omega)[d])
    return x


def power_error_db(model, n, fluid, frequency_hz):
    vn = 1.0 if n == 0 else _z_velocity
    x = solve(model, model.normal_velocity_load(names.WET_SURFACE, vn), frequency_hz)
    w_fe = prescribed_velocity_power(model, x, names.WET_SURFACE, vn)
    w_ex = radiating_sphere_power(n=n, radius=A, omega=2 * np.pi * frequency_hz,
                                  density=fluid.density, sound_speed=fluid.sound_speed)
    return 10 * np.log10(w_fe / w_ex) if w_fe > 0 else np.inf, x


@pytest.fixture(scope="module")
def pml_mesh(tmp_path_factory):
    return _mesh(tmp_path_factory.mktemp("sph") / "pml.msh", pml=True)


@pytest.fixture(scope="module")
def abc_mesh(tmp_path_factory):
    return _mesh(tmp_path_factory.mktemp("sph") / "abc.msh", pml=False)


@pytest.fixture(scope="module")
def water_pml(pml_mesh):
    return pml_model(pml_mesh, WATER)


@pytest.fixture(scope="module")
def air_pml(pml_mesh):
    return pml_model(pml_mesh, AIR)


def test_sphere_meshes_carry_every_group_and_outward_normals(pml_mesh, abc_mesh):
    """The builder's contract: the named volumes and surfaces, every cell in one volume
    (the loader checks that), and +r normals on the interior spheres."""
    assert set(pml_mesh.subdomains) >= {names.FLUID, FLUID_INNER, names.PML}
    assert set(pml_mesh.boundaries) >= {names.WET_SURFACE, CONTROL_SURFACE,
                                        names.FLUID_PML_INTERFACE, names.PML_OUTER}
    assert set(abc_mesh.boundaries) >= {names.WET_SURFACE, CONTROL_SURFACE, ABSORBING_BOUNDARY}
    counts = sum(len(v) for k, v in pml_mesh.subdomains.items() if not k.startswith("gmsh:"))
    assert counts == pml_mesh.nelements
    from skfem import ElementTetP2, FacetBasis
    for name in (CONTROL_SURFACE, names.FLUID_PML_INTERFACE, names.PML_OUTER):
        fb = FacetBasis(pml_mesh, ElementTetP2(), facets=pml_mesh.boundaries[name])
        x = np.asarray(fb.global_coordinates())
        radial = np.einsum("ijk,ijk->jk", np.asarray(fb.normals), x / np.linalg.norm(x, axis=0))
        assert radial.min() > 0.99


# --- conventions, no FE -------------------------------------------------------------

def test_pml_stretch_attenuates_outgoing_waves_and_flipped_sign_amplifies():
    """exp(-i k r~) with r~ = R + int s dr, s = 1 - i sigma/omega: |.| = exp(-int sigma/c)
    exactly (exp(+i omega t)); the exp(-i omega t) stretch gives exp(+int sigma/c)."""
    prof = PMLProfile(R, L, WATER.sound_speed, absorption=4.0, sublayers=6)
    omega = 2 * np.pi * 500.0
    k = omega / WATER.sound_speed
    r = np.linspace(R, R + L, 2001)
    s = pml_stretch(prof.sigma_continuous(r), omega)
    rt = R + np.concatenate([[0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(r))])
    assert abs(np.exp(-1j * k * rt[-1])) == pytest.approx(np.exp(-4.0), rel=1e-5)
    wrong = pml_stretch(prof.sigma_continuous(r), omega, convention="exp(-iwt)")
    rw = R + np.concatenate([[0], np.cumsum(0.5 * (wrong[1:] + wrong[:-1]) * np.diff(r))])
    assert abs(np.exp(-1j * k * rw[-1])) == pytest.approx(np.exp(4.0), rel=1e-5)
    # The piecewise-constant sub-layers keep the total absorption exactly.
    assert prof.attenuation_nepers() == pytest.approx(4.0, rel=1e-12)


@pytest.mark.parametrize("n, order, exact", [(0, 1, True), (1, 1, False), (1, 2, True),
                                             (2, 2, False)])
def test_bayliss_turkel_sign_and_exactness(n, order, exact):
    """The outgoing mode h_n(kr) P_n satisfies BGT-order exactly iff n < order (BGT_m
    annihilates the first m terms of the Wilcox expansion; h_0 has one, h_1 two). The
    incoming wave (conjugate) violates the exact ones at O(k): the sign of the radiation
    condition for exp(+i omega t)."""
    from exact.spheres import hankel2
    k, rad = 2.0, 0.7
    p, dp = hankel2(n, k * rad), k * hankel2(n, k * rad, True)
    res = bayliss_turkel_residual(p, dp, -n * (n + 1) * p, k, rad, order)
    if not exact:
        assert abs(res) > 1e-3 * abs(dp)
    else:
        assert abs(res) < 1e-12 * abs(dp)
        incoming = bayliss_turkel_residual(np.conj(p), np.conj(dp), -n * (n + 1) * np.conj(p),
                                           k, rad, order)
        assert abs(incoming) > 0.5 * k * abs(p)  # ~ 2 k |p|


# --- pulsating sphere ---------------------------------------------------------------

@pytest.mark.parametrize("frequency_hz", [100.0, 300.0, 1000.0, 2000.0])
def test_pulsating_sphere_in_water_with_pml(water_pml, frequency_hz):
    """Surface pressure p(a) = rho c ika/(1+ika) U and power W = 1/2 rho c (ka)^2/(1+(ka)^2)
    |U|^2 4 pi a^2. Measured: power -0.0011, -0.0014, -0.0016, -0.0019 dB and mean surface
    pressure 1.9e-4 .. 2.6e-4 relative at 100, 300, 1000, 2000 Hz; tolerances 0.05 dB
    (half the issue's 0.1 dB target) and 1e-2."""
    err_db, x = power_error_db(water_pml, 0, WATER, frequency_hz)
    assert abs(err_db) < 0.05
    omega = 2 * np.pi * frequency_hz
    p_exact = pulsating_sphere_impedance(radius=A, omega=omega, density=WATER.density,
                                         sound_speed=WATER.sound_speed)
    fb = water_pml.facet_basis(names.WET_SURFACE)
    p_mean = np.sum(np.asarray(fb.interpolate(x)) * fb.dx) / np.sum(fb.dx)
    assert abs(p_mean / p_exact - 1) < 1e-2


def test_power_carries_the_half(water_pml):
    """W = 1/2 Re int p conj(v) dS with amplitudes: against the textbook formula written
    out here (not the exact module), 1/2 rho c (ka)^2/(1+(ka)^2) |U|^2 4 pi a^2; without
    the 1/2 it would be 3 dB off, far outside the 0.05 dB tolerance."""
    f = 1000.0
    err_db, _ = power_error_db(water_pml, 0, WATER, f)
    ka = 2 * np.pi * f / WATER.sound_speed * A
    textbook = 0.5 * WATER.characteristic_impedance * ka**2 / (1 + ka**2) * 4 * np.pi * A**2
    exact = radiating_sphere_power(n=0, radius=A, omega=2 * np.pi * f, density=WATER.density,
                                   sound_speed=WATER.sound_speed)
    assert exact == pytest.approx(textbook, rel=1e-12)
    assert abs(err_db) < 0.05


@pytest.mark.parametrize("frequency_hz", [100.0, 1000.0, 2000.0])
def test_pulsating_sphere_in_air_with_pml(air_pml, frequency_hz):
    """Same in air (ka up to 3.7 at 2 kHz). Measured -0.0016, -0.0004, -0.0007 dB;
    tolerance 0.05 dB."""
    err_db, _ = power_error_db(air_pml, 0, AIR, frequency_hz)
    assert abs(err_db) < 0.05


@pytest.mark.parametrize("fluid", [WATER, AIR], ids=["water", "air"])
@pytest.mark.parametrize("frequency_hz", [100.0, 2000.0])
def test_pulsating_sphere_with_first_order_abc(abc_mesh, frequency_hz, fluid):
    """BGT1 is exact for a monopole, so only discretisation error is left (measured
    -0.0004 and -0.0007 dB at 100 and 2000 Hz in water, -0.0005 and -0.0007 dB in air;
    0.02 dB bounds them). This proves nothing about the ABC (see the dipole test); it checks
    the load, the boundary terms and the power, in water and in air (ka up to 3.7)."""
    model = AcousticModel(abc_mesh, fluid, FLUID, absorbing_boundary=ABSORBING_BOUNDARY,
                          abc_order=1)
    assert abs(power_error_db(model, 0, fluid, frequency_hz)[0]) < 0.02


def test_wrong_pml_sign_amplifies_and_is_detected(pml_mesh):
    """With the exp(-i omega t) stretch (s = 1 + i sigma/omega) the layer amplifies: the
    field at the outer PML wall exceeds the field at the interface (correct sign: it is
    e^-4-ish smaller) and the power is off by decibels."""
    f = 1000.0

    def wall_ratio(model):
        x = solve(model, model.normal_velocity_load(names.WET_SURFACE, 1.0), f)
        inner = model.facet_basis(names.FLUID_PML_INTERFACE)
        outer = model.facet_basis(names.PML_OUTER)
        mean = [np.sum(np.abs(np.asarray(fb.interpolate(x))) * fb.dx) / np.sum(fb.dx)
                for fb in (inner, outer)]
        return mean[1] / mean[0]

    good = pml_model(pml_mesh, WATER, frequency_shift=0.0)
    bad = pml_model(pml_mesh, WATER, frequency_shift=0.0, convention="exp(-iwt)")
    assert wall_ratio(good) < 0.1
    assert wall_ratio(bad) > 1.0
    assert abs(power_error_db(bad, 0, WATER, f)[0]) > 1.0


# --- oscillating rigid sphere (dipole) ------------------------------------------------

@pytest.mark.parametrize("frequency_hz, tol_db", [(500.0, 0.05), (1000.0, 0.05),
                                                  (2000.0, 0.05)])
def test_oscillating_sphere_with_pml(water_pml, frequency_hz, tol_db):
    """Dipole: p = -i rho c U h_1(kr)/h_1'(ka) cos(theta). Its power amplifies near-field
    phase error by ~2/(ka)^3 (DESIGN.md): 1e3 at 500 Hz. Measured -0.014, -0.003, -0.004 dB
    at 500, 1000, 2000 Hz; tolerance 0.05 dB. At 100 Hz (2/(ka)^3 = 3e4) this mesh gives
    -0.35 dB and the next finer one (23.6 k unknowns) -0.07 dB: see the slow study."""
    err_db, _ = power_error_db(water_pml, 1, WATER, frequency_hz)
    assert abs(err_db) < tol_db


def _p2_velocity(x, n):
    """Surface velocity P_2(cos theta): a quadrupole, which the BGT termination of the PML
    does not absorb exactly, so it tests the layer's own absorption."""
    c = x[2] / np.linalg.norm(x, axis=0)
    return 0.5 * (3 * c**2 - 1)


@pytest.mark.parametrize("frequency_hz", [1000.0, 2000.0])
def test_quadrupole_tests_the_pml_absorption(water_pml, frequency_hz):
    """n = 2 mode, exact p ~ h_2(kr) P_2. Its power amplifies near-field error by ~(ka)^-5
    (3e2 at 1 kHz), and BGT2 at the outer wall is not exact for it, so this is where the
    layer's absorption shows: measured -0.063 / -0.011 dB at 1 / 2 kHz with absorption 4,
    -0.44 / +0.009 dB with 2 and -2.6 / +0.075 dB with 1 (the monopole and dipole cannot
    tell these apart). Tolerance 0.1 dB."""
    x = solve(water_pml, water_pml.normal_velocity_load(names.WET_SURFACE, _p2_velocity),
              frequency_hz)
    w_fe = prescribed_velocity_power(water_pml, x, names.WET_SURFACE, _p2_velocity)
    w_ex = radiating_sphere_power(n=2, radius=A, omega=2 * np.pi * frequency_hz,
                                  density=WATER.density, sound_speed=WATER.sound_speed)
    assert abs(10 * np.log10(w_fe / w_ex)) < 0.1


@pytest.mark.parametrize("frequency_hz", [100.0, 500.0, 2000.0])
def test_oscillating_sphere_second_order_abc_is_exact_first_order_is_not(abc_mesh,
                                                                          frequency_hz):
    """BGT2 annihilates the dipole's two expansion terms, so at R = 2a only discretisation
    is left (measured -0.07 dB at 100 Hz, the 2/(ka)^3 amplification, and 0.002 dB at
    2 kHz); BGT1 misses the 1/r^2 term: measured +25 dB at 100 Hz, +11 dB at 500 Hz,
    +0.6 dB at 2 kHz (the pitfall of DESIGN.md). Tolerances 0.1 dB / > 0.3 dB."""
    bgt2 = AcousticModel(abc_mesh, WATER, FLUID, absorbing_boundary=ABSORBING_BOUNDARY,
                         abc_order=2)
    bgt1 = AcousticModel(abc_mesh, WATER, FLUID, absorbing_boundary=ABSORBING_BOUNDARY,
                         abc_order=1)
    assert abs(power_error_db(bgt2, 1, WATER, frequency_hz)[0]) < 0.1
    assert power_error_db(bgt1, 1, WATER, frequency_hz)[0] > 0.3


# --- power through a closed surface, far field, VTU -----------------------------------

def test_power_through_control_surface_equals_wet_surface_power(water_pml):
    """Energy conservation in the lossless fluid: the flux through the control sphere
    (r = 0.15 m, from -grad p / (i omega rho)) equals the wet-surface power. The P2
    gradient there is one order less accurate than p: (h/r)^2 ~ 3 % for the 1/r near
    field with 0.025 m layers at r = 0.15 m, measured 1.4 % mean (p itself: 6e-4). Measured
    flux error 0.064 dB (monopole); tolerance 0.1 dB."""
    f = 1000.0
    for n, vn in ((0, 1.0), (1, _z_velocity)):
        x = solve(water_pml, water_pml.normal_velocity_load(names.WET_SURFACE, vn), f)
        wet = prescribed_velocity_power(water_pml, x, names.WET_SURFACE, vn)
        flux = closed_surface_power(water_pml, x, CONTROL_SURFACE, 2 * np.pi * f)
        assert abs(10 * np.log10(flux / wet)) < 0.1


def test_kirchhoff_helmholtz_field_and_far_field(water_pml):
    """The control-surface integral reproduces the exact dipole at 3 m and its far-field
    pattern F = lim r e^{ikr} p; pressure_at interpolates inside the mesh. The error is that of the P2 normal derivative on the
    control surface (see the flux test): measured 1.5 %; tolerance 3 %."""
    f = 1000.0
    omega = 2 * np.pi * f
    x = solve(water_pml, water_pml.normal_velocity_load(names.WET_SURFACE, _z_velocity), f)
    theta = np.array([0.0, 0.6, 1.2])
    pts = 3.0 * np.vstack([np.sin(theta), 0 * theta, np.cos(theta)])
    p_fe = kirchhoff_pressure(water_pml, x, CONTROL_SURFACE, pts, omega)
    p_ex = radiating_sphere_pressure(3.0, theta, n=1, radius=A, omega=omega,
                                     density=WATER.density, sound_speed=WATER.sound_speed)
    assert np.max(np.abs(p_fe / p_ex - 1)) < 3e-2
    far = far_field_pattern(water_pml, x, CONTROL_SURFACE, pts, omega)
    big_r = 1e4
    p_far = radiating_sphere_pressure(big_r, theta, n=1, radius=A, omega=omega,
                                      density=WATER.density, sound_speed=WATER.sound_speed)
    k = omega / WATER.sound_speed
    assert np.max(np.abs(far / (p_far * big_r * np.exp(1j * k * big_r)) - 1)) < 3e-2
    # Inside the mesh: P2 interpolation at field points, measured 0.05-0.18 %.
    r = np.array([0.12, 0.15, 0.18])
    inside = np.vstack([r * np.sin(theta + 0.3), 0 * r, r * np.cos(theta + 0.3)])
    p_in = pressure_at(water_pml, x, inside)
    p_in_ex = radiating_sphere_pressure(r, theta + 0.3, n=1, radius=A, omega=omega,
                                        density=WATER.density, sound_speed=WATER.sound_speed)
    assert np.max(np.abs(p_in / p_in_ex - 1)) < 1e-2
    # SPL (rms, re 1 uPa) at the hydrophone: a 1 Pa amplitude is 117.0 dB.
    assert sound_pressure_level_db(1.0) == pytest.approx(20 * np.log10(1 / np.sqrt(2) / 1e-6))
    assert np.all(np.isfinite(sound_pressure_level_db(p_fe)))


def test_vtu_output_round_trip(water_pml, tmp_path):
    """VTU with vertex values of the pressure (meshio reads back the same numbers)."""
    import meshio
    x = solve(water_pml, water_pml.normal_velocity_load(names.WET_SURFACE, 1.0), 500.0)
    path = write_vtu(tmp_path / "p.vtu", water_pml.mesh, pressure=x)
    back = meshio.read(path)
    nv = int(water_pml.mesh.t.max()) + 1
    assert np.allclose(back.point_data["pressure_real"], x[:nv].real)
    assert back.cells_dict["tetra"].shape == (water_pml.mesh.nelements, 4)


# --- affine form and bad input ---------------------------------------------------------

def test_operator_is_affine_in_frequency(water_pml):
    """The PML operator is a fixed sum f_j(omega) A_j: 6 + 3 per interpolation node of the
    radial factor + 7 termination terms; evaluating it twice gives the same matrix."""
    op = water_pml.operator()
    assert len(op.coefficients) == 4 + 2 + 3 * water_pml.pml_stretch.nodes.size + 7
    a1, a2 = op(1234.0), op(1234.0)
    assert abs(a1 - a2).max() == 0.0


def test_bad_input(pml_mesh, tmp_path):
    """Clear errors: fluid not enclosing the sphere, PML thickness 0, unknown groups,
    a boundary without fluid, too few elements per wavelength (a warning with the number)."""
    with pytest.raises(ValueError, match="fluid_radius"):
        build_sphere_mesh(tmp_path / "x.msh", radius=0.2, fluid_radius=0.1, surface_size=0.5,
                          fluid_layers=2)
    with pytest.raises(ValueError, match="thickness"):
        PMLProfile(R, 0.0, WATER.sound_speed)
    with pytest.raises(ValueError, match="not in the mesh"):
        AcousticModel(pml_mesh, WATER, ["water"])
    model = AcousticModel(pml_mesh, WATER, FLUID)
    with pytest.raises(ValueError, match="wet"):
        model.normal_velocity_load("wet", 1.0)
    with pytest.raises(ValueError, match="touch no fluid"):
        model.facet_basis(names.PML_OUTER)
    with pytest.warns(UserWarning, match="elements per wavelength"):
        model.check_resolution([2000.0, 50000.0])
    assert model.check_resolution([2000.0]) > 5.0
    with pytest.raises(ValueError, match="PML elements span r = 0.2 .. 0.3 m"):
        pml_model(pml_mesh, WATER, fluid_radius=0.15)
    with pytest.raises(ValueError, match="convention"):
        dataclasses.replace(PMLProfile(R, L, WATER.sound_speed), convention="exp(iwt)")
