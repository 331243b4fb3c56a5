r"""The compact-body estimate of radiated power (:mod:`vibroacoustic.post.low_frequency`).

Closed forms first, on the layered sphere meshes of :mod:`geometry.spheres` (as
tests/test_acoustics_sphere.py builds them): sphere ``a = 0.1 m`` in water or air, fluid
to ``R = 0.2 m``, 4 layers, triangles of 0.4 a, P2; the potential problem solved on the
fluid with the dipole condition ``d_r phi = -2 phi / r`` at ``R`` (the first-order
absorbing boundary is there only to make an acoustic model; the potential problem uses
its mesh, not its operator). Exact solutions: the pulsating and the oscillating sphere
(:mod:`exact.spheres`), the sphere's added mass ``rho V / 2`` and the prolate spheroid's
(Lamb, *Hydrodynamics*, Sec. 373).

Error budget of the estimate against the exact power:

* the compact-source limit: relative ``(ka)^2`` for the monopole (exactly: the exact
  power is the estimate over ``1 + (ka)^2``) and ``(ka)^4 / 4`` for the sphere's dipole
  (checked in closed form below); in general ``O((ka)^2)``;
* the mesh: the P2-curved sphere holds 1.5e-4 less volume (and area) than the sphere,
  the added mass is 3.4e-4 low; the power is quadratic in ``Q`` and ``D``, so twice that.

Then the glider (``coarse`` mesh, configuration ``none``), marked slow: the FE power
against the estimate on a grid of ``ka <= 0.3`` in water and in air.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exact.spheres import radiating_sphere_power
from geometry import names
from geometry.spheres import (
    ABSORBING_BOUNDARY,
    FLUID_INNER,
    build_sphere_mesh,
    sphere_normal_from,
)
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.post import (
    COMPACT_KA,
    compact_body,
    dipole_power,
    low_frequency_power,
    monopole_power,
)
from vibroacoustic.system import AcousticModel

A, R = 0.1, 0.2
FLUID = [names.FLUID, FLUID_INNER]
VOLUME = 4.0 / 3.0 * np.pi * A**3
#: Mesh error of the sphere's added mass (measured -3.4e-4 on the diagonal, 1.6e-5 off it)
#: and volume (-1.5e-4): 1e-3 allowed.
MESH_TOL = 1e-3


def _sphere_mesh(path, fluid_radius=R, fluid_layers=4, fluid_grading=1.0):
    build_sphere_mesh(path, radius=A, fluid_radius=fluid_radius, surface_size=0.4,
                      fluid_layers=fluid_layers, fluid_grading=fluid_grading)
    return load_mesh(path, normal_from=sphere_normal_from())


def _model(mesh, fluid):
    return AcousticModel(mesh, fluid, FLUID, absorbing_boundary=ABSORBING_BOUNDARY,
                         abc_order=1)


@pytest.fixture(scope="module")
def sphere_mesh(tmp_path_factory):
    return _sphere_mesh(tmp_path_factory.mktemp("lf") / "sphere.msh")


@pytest.fixture(scope="module")
def bodies(sphere_mesh):
    return {fluid.name: compact_body(_model(sphere_mesh, fluid), names.WET_SURFACE,
                                     ABSORBING_BOUNDARY) for fluid in (WATER, AIR)}


def _frequency(ka, fluid):
    return ka * fluid.sound_speed / (2 * np.pi * A)


# --- closed forms, no FE ------------------------------------------------------------

@pytest.mark.parametrize("fluid", [WATER, AIR], ids=["water", "air"])
def test_radiation_resistances_are_the_spheres_low_ka_limits(fluid):
    """``W_0(Q = 4 pi a^2 U) = 2 pi rho c a^2 (ka)^2 |U|^2`` and ``W_1(D = 2 pi a^3 U) =
    pi rho c a^2 (ka)^4 |U|^2 / 6`` (round-off), and the exact sphere powers are these
    over ``1 + (ka)^2`` and ``1 + (ka)^4 / 4``: the compact limit's error, relative
    ``(ka)^2`` for the monopole (2.5e-3 at ka = 0.05, 0.09 at 0.3) and ``(ka)^4 / 4`` for
    the sphere's dipole (2e-3 at 0.3). Checked to 1e-9 against Hankel functions."""
    for ka in (0.01, 0.05, 0.1, 0.3):
        omega = 2 * np.pi * _frequency(ka, fluid)
        rc = fluid.characteristic_impedance
        w0 = monopole_power(4 * np.pi * A**2, omega, fluid)
        w1 = dipole_power([0.0, 0.0, 2 * np.pi * A**3], omega, fluid)
        assert w0 == pytest.approx(2 * np.pi * rc * A**2 * ka**2, rel=1e-12)
        assert w1 == pytest.approx(np.pi * rc * A**2 * ka**4 / 6, rel=1e-12)
        exact = [radiating_sphere_power(n=n, radius=A, omega=omega, density=fluid.density,
                                        sound_speed=fluid.sound_speed) for n in (0, 1)]
        assert w0 / exact[0] == pytest.approx(1 + ka**2, rel=1e-9)
        assert w1 / exact[1] == pytest.approx(1 + ka**4 / 4, rel=1e-9)
    # a complex dipole: |D|^2 = sum |D_i|^2
    assert dipole_power([1j, 1.0, 0.0], 100.0, WATER) == pytest.approx(
        2 * dipole_power([1.0, 0.0, 0.0], 100.0, WATER))


# --- potential flow on the sphere mesh --------------------------------------------------

def test_sphere_added_mass_is_half_the_displaced_mass(bodies):
    """``M_a = rho V / 2 I`` (Lamb Sec. 92) in water and air, with ``V``, the centroid
    and the radius of the mesh's sphere. Tolerance :data:`MESH_TOL` (mesh error
    measured -3.4e-4). ``M_a`` scales with ``rho`` alone."""
    for fluid in (WATER, AIR):
        body = bodies[fluid.name]
        assert body.volume == pytest.approx(VOLUME, rel=MESH_TOL)
        assert np.linalg.norm(body.centre) < 1e-5 * A
        assert body.radius == pytest.approx(A, rel=1e-5)
        assert body.wet_area == pytest.approx(4 * np.pi * A**2, rel=MESH_TOL)
        np.testing.assert_allclose(body.added_mass_coefficients, 0.5 * np.eye(3),
                                   atol=MESH_TOL * 0.5)
        assert body.asymmetry < 1e-12
        # the sphere about its centre: no translation-rotation coupling
        assert np.abs(body.coupling_added_mass).max() < 1e-4 * fluid.density * VOLUME * A
    np.testing.assert_allclose(bodies["air"].added_mass / AIR.density,
                               bodies["water"].added_mass / WATER.density, rtol=1e-10)


def test_dirichlet_exterior_has_the_closed_form_truncation_error(sphere_mesh):
    """``phi = 0`` at ``R`` instead of the dipole condition: for the sphere ``phi =
    (A r + B / r^2) cos(theta)`` gives ``M / M_exact = (1 - e) / (1 + e/2)``, ``e = (a /
    R)^3`` = 1/8: -17.6 %, measured -17.7 % (the same mesh error as above: 1e-3 allowed).
    The dipole condition is exact for the sphere at any ``R``."""
    body = compact_body(_model(sphere_mesh, WATER), names.WET_SURFACE, ABSORBING_BOUNDARY,
                        exterior="dirichlet")
    e = (A / R) ** 3
    np.testing.assert_allclose(np.diag(body.added_mass_coefficients),
                               0.5 * (1 - e) / (1 + e / 2), rtol=MESH_TOL)
    assert body.outer_radius == pytest.approx(R, rel=1e-9)


@pytest.mark.parametrize("fluid", [WATER, AIR], ids=["water", "air"])
@pytest.mark.parametrize("ka", [0.05, 0.1, COMPACT_KA])
def test_estimate_against_the_exact_pulsating_sphere(bodies, fluid, ka):
    """``v_n = U`` (1 m/s): ``Q = oint v_n dS = 4 pi a^2 U`` on the mesh (its area is
    1.5e-4 short), no dipole moment, and ``W_0 / W_exact = 1 + (ka)^2`` (the compact
    limit: 0.011 dB at ka = 0.05, 0.37 dB at 0.3) up to the mesh's ``2 x 1.5e-4``:
    ``MESH_TOL`` allowed on the ratio."""
    body = bodies[fluid.name]
    omega = 2 * np.pi * _frequency(ka, fluid)
    q = body.volume_velocity(1.0)
    assert q == pytest.approx(4 * np.pi * A**2, rel=MESH_TOL)
    d = body.surface_dipole_moment(1.0)
    assert np.linalg.norm(d) < 1e-4 * 2 * np.pi * A**3
    estimate = monopole_power(q, omega, fluid) + dipole_power(d, omega, fluid)
    exact = radiating_sphere_power(n=0, radius=A, omega=omega, density=fluid.density,
                                   sound_speed=fluid.sound_speed)
    assert estimate / exact == pytest.approx(1 + ka**2, abs=MESH_TOL)
    assert body.ka(omega) == pytest.approx(ka, rel=1e-5)


@pytest.mark.parametrize("fluid", [WATER, AIR], ids=["water", "air"])
@pytest.mark.parametrize("ka", [0.05, 0.1, COMPACT_KA])
def test_estimate_against_the_exact_oscillating_sphere(bodies, fluid, ka):
    """Rigid translation ``U e_z`` (1 m/s): ``D = -(V + M_a / rho) U = -2 pi a^3 U`` from
    the added mass and from the surface form ``oint (phi_i - y_i) v_n dS`` with ``v_n =
    n_z`` (the same to round-off on the sphere), ``Q = 0``; ``W_1 / W_exact = 1 + (ka)^4
    / 4`` (2e-3 at 0.3) up to the mesh's ``2 x 3e-4`` (``D`` from ``V`` and ``M_a``):
    ``MESH_TOL`` allowed, 0.004 dB."""
    body = bodies[fluid.name]
    omega = 2 * np.pi * _frequency(ka, fluid)
    u = np.array([0.0, 0.0, 1.0])
    rigid = body.dipole_moment(u)
    surface = body.surface_dipole_moment(lambda x, n: n[2])
    np.testing.assert_allclose(rigid, [0, 0, -2 * np.pi * A**3], atol=MESH_TOL * 2 * np.pi * A**3)
    np.testing.assert_allclose(surface, rigid, atol=1e-6 * 2 * np.pi * A**3)
    assert abs(body.volume_velocity(lambda x, n: n[2])) < 1e-12 * 4 * np.pi * A**2
    exact = radiating_sphere_power(n=1, radius=A, omega=omega, density=fluid.density,
                                   sound_speed=fluid.sound_speed)
    assert dipole_power(rigid, omega, fluid) / exact == pytest.approx(1 + ka**4 / 4,
                                                                      abs=MESH_TOL)


def test_rigid_fit_recovers_a_rigid_motion(bodies):
    """``v = U + Omega x y`` on the sphere's quadrature points is fitted exactly (residual
    0, round-off); a radial (pulsating) field is not rigid at all (residual 1)."""
    body = bodies["water"]
    u, w = np.array([1.0, -2.0, 0.5j]), np.array([3.0, 0.0, -1.0])
    v = u[:, None, None] + np.cross(w, body.points - body.centre[:, None, None], axis=0)
    fit_u, fit_w, residual = body.rigid_fit(v)
    np.testing.assert_allclose(fit_u, u, atol=1e-10)
    np.testing.assert_allclose(fit_w, w, atol=1e-8)
    assert residual < 1e-10
    assert body.rigid_fit(body.normals)[2] == pytest.approx(1.0, abs=1e-6)


def _lamb_prolate(aspect):
    """Added-mass coefficients ``(k_transverse, k_axial)`` of a prolate spheroid with
    axis ratio ``aspect`` (Lamb Sec. 373: ``alpha_0``, ``beta_0``, ``k = x / (2 - x)``)."""
    e = np.sqrt(1 - 1 / aspect**2)
    log = np.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e**2) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e**2) / (2 * e**3) * log
    return beta0 / (2 - beta0), alpha0 / (2 - alpha0)


def test_prolate_spheroid_added_mass_against_lamb(tmp_path):
    """Semi-axes ``(a, a, 2a)``: the sphere mesh (fluid to 0.4 m, 6 layers graded 1.3)
    stretched along ``z`` by ``1 + w(r)``, ``w`` falling linearly from 1 at ``r = a`` to 0
    at ``R`` (every P2 node moved, so the wet surface is the spheroid's P2
    interpolant). Lamb: ``k = 0.7042`` transverse, ``0.2100`` axial (the sphere's 0.5
    between). Measured errors -8.7e-4, -7.3e-4, -5.7e-4 (this mesh) and -2.5e-4 .. 3.3e-4
    (triangles of 0.3 a, 8 layers); 3e-3 allowed. The dipole condition at 0.4 m is not
    exact here (the spheroid's potential has ``1/r^4`` terms too), which this bounds."""
    big_r = 0.4
    mesh = _sphere_mesh(tmp_path / "spheroid.msh", fluid_radius=big_r, fluid_layers=6,
                        fluid_grading=1.3)
    x = mesh.doflocs
    w = np.clip((big_r - np.linalg.norm(x, axis=0)) / (big_r - A), 0.0, 1.0)
    stretched = x.copy()
    stretched[2] = x[2] * (1 + w)
    spheroid = dataclasses.replace(mesh, doflocs=stretched)
    body = compact_body(_model(spheroid, WATER), names.WET_SURFACE, ABSORBING_BOUNDARY)
    assert body.volume == pytest.approx(2 * VOLUME, rel=MESH_TOL)
    k_t, k_a = _lamb_prolate(2.0)
    np.testing.assert_allclose(np.diag(body.added_mass_coefficients), [k_t, k_t, k_a],
                               rtol=3e-3)
    assert body.radius == pytest.approx(2 * A, rel=1e-5)


def test_bad_input(bodies, sphere_mesh):
    """Errors name the parameter, the value and what is allowed."""
    model = _model(sphere_mesh, WATER)
    with pytest.raises(ValueError, match="exterior='robin' is not allowed"):
        compact_body(model, names.WET_SURFACE, ABSORBING_BOUNDARY, exterior="robin")
    with pytest.raises(ValueError, match="domain='pml' is not allowed"):
        compact_body(model, names.WET_SURFACE, ABSORBING_BOUNDARY, domain="pml")
    with pytest.raises(ValueError, match="boundary='hull' is not in the mesh"):
        compact_body(model, "hull", ABSORBING_BOUNDARY)
    with pytest.raises(ValueError, match="outer_boundary='control_surface' does not bound"):
        compact_body(model, names.WET_SURFACE, "control_surface")
    body = bodies["water"]
    with pytest.raises(ValueError, match=r"velocity.shape=\(2,\)"):
        body.dipole_moment([1.0, 0.0])
    with pytest.raises(ValueError, match="normal_velocity has shape"):
        body.volume_velocity(np.ones(3))
    with pytest.raises(ValueError, match="omega=-1.0 is not allowed"):
        monopole_power(1.0, -1.0, WATER)
    with pytest.raises(ValueError, match=r"dipole_moment.shape=\(2,\)"):
        dipole_power([1.0, 2.0], 1.0, WATER)
    with pytest.raises(ValueError, match="ka=0.0 is not allowed"):
        body.compact_limit_hz(0.0)

    class Vacuum:
        coupled = None

    with pytest.raises(ValueError, match="sweep.coupled=None is not allowed"):
        low_frequency_power(Vacuum(), [10.0])  # type: ignore[arg-type]


# --- the glider (coarse mesh, configuration none) -------------------------------------

#: Low-frequency grids with ``ka <= COMPACT_KA`` (``a`` = 0.512 m, the wing tips from the
#: displaced volume's centroid): to 140 Hz in water, 32 Hz in air.
GLIDER_GRID = {"water": (10.0, 20.0, 50.0, 100.0), "air": (10.0, 20.0, 30.0)}
#: Agreement asked of the FE power with the estimate, dB: the estimate's own error is
#: about (ka)^2 <= 0.08 (0.35 dB) on these grids, and its rigid-motion part against the
#: surface form within 0.3 dB (measured).
GLIDER_TOL_DB = 0.5


@pytest.fixture(scope="module")
def glider():
    """``medium -> (sweep, LowFrequencyPower)`` on :data:`GLIDER_GRID`, built on first use:
    about 30 s to set each sweep up and 10-15 s per frequency (three drives) on the
    2-core machine."""
    from vibroacoustic.models.glider import GliderSweep

    built = {}

    def get(medium):
        if medium not in built:
            sweep = GliderSweep(("none",), medium=medium)
            built[medium] = sweep, low_frequency_power(sweep, GLIDER_GRID[medium])
        return built[medium]

    return get


@pytest.mark.slow
@pytest.mark.parametrize("medium", ["water", "air"])
def test_glider_compact_body_is_consistent(glider, medium):
    """What the estimate rests on, on the glider (none of it uses the FE pressure except
    the apparent mass):

    * the potential-flow added mass along the axis, ``M_a,xx = 4.72 kg`` in water
      (0.160 rho V; 0.78 and 1.29 rho V across), against the coupled FE's apparent mass
      ``Re F / (i omega U_m) - m`` at 10 Hz (drive x, ``U_m`` the centre-of-mass
      velocity): measured 4.706 kg (-0.4 %), 1 % allowed (the FE pressure's reactive
      part, where the PML's error is 2e-4 to 1e-3 of it: docs/glider_findings.md,
      section 3; the rigid-body mass ``m`` is the FE mass matrix's);
    * the exterior condition: the fluid alone (to 0.81 m) instead of fluid and PML (to
      1.06 m) changes ``M_a`` by 9e-4, ``phi = 0`` at 1.06 m by -1.7 % (x) and -0.8 %
      (z): 0.3 % and 3 % allowed;
    * the motion is rigid: the rigid-motion estimate and the surface form (deformation
      included) within 0.35 dB (measured 0.30 dB, drive z at 50 Hz in water, where 6.7 %
      of the wet-surface velocity is not rigid); the monopole is negligible (``W_0 / W <
      1e-3``; a rigid motion has ``Q = 0``);
    * mass-controlled below the first resonance: ``W ~ f^2`` at constant force (drive x,
      10 to 20 Hz: 4.00, 1 % allowed).
    """
    from vibroacoustic.post.low_frequency import compact_body as body_of

    sweep, low = glider(medium)
    body = low.body
    assert low.drives == ("x", "y", "z")
    np.testing.assert_allclose(np.diag(body.added_mass_coefficients), [0.160, 0.776, 1.290],
                               rtol=0.01)
    if medium == "water":
        t = sweep.structure.rigid_body_modes()[:, 0]
        mass = float(t @ (sweep.structure.mass(sweep.materials["none"]) @ t))
        omega = 2 * np.pi * low.frequencies_hz[0]
        apparent = float(np.real(1.0 / (1j * omega * low.momentum_velocity[0, 0, 0])))
        assert apparent - mass == pytest.approx(body.added_mass[0, 0], rel=0.01)
    fluid_only = body_of(sweep.acoustic, names.WET_SURFACE, names.FLUID_PML_INTERFACE,
                         domain="fluid")
    dirichlet = body_of(sweep.acoustic, names.WET_SURFACE, names.PML_OUTER,
                        exterior="dirichlet")
    diag = np.diag(body.added_mass)
    np.testing.assert_allclose(np.diag(fluid_only.added_mass), diag, rtol=3e-3)
    np.testing.assert_allclose(np.diag(dirichlet.added_mass), diag, rtol=3e-2)
    assert np.all(np.diag(dirichlet.added_mass) < diag)
    assert body.volume == pytest.approx(0.02955, rel=1e-3)  # the mesh's hull and wings
    gap = np.abs(10 * np.log10(low.estimate / low.surface_estimate))
    assert gap.max() < 0.35
    assert np.all(low.monopole < 1e-3 * low.estimate)
    assert np.all(low.compact)
    assert low.estimate[1, 0] / low.estimate[0, 0] == pytest.approx(4.0, rel=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("medium", ["water", "air"])
def test_glider_radiated_power_matches_the_compact_estimate(glider, medium):
    """The FE radiated power of the free glider at low frequency (the sweep's default,
    the outgoing-wave power on the fluid/PML interface) is positive at every frequency of
    :data:`GLIDER_GRID` and within :data:`GLIDER_TOL_DB` of the compact-body estimate
    (rigid motion fitted to the FE wet-surface velocity, the potential-flow added mass),
    for the drives x, y and z. Measured: within 0.05 dB at 10-100 Hz in water and 10-20
    Hz in air, except drive z in water at 50 / 100 Hz (-0.30 / -0.17 dB: the rigid fit
    misses 6.7 % of the wet-surface velocity there). The wet-surface power of the same
    solutions is negative up to 50 Hz in water and 20 Hz in air (the truncation's active
    response to the n >= 2 near field, docs/pml.md): the second assertion keeps that
    visible."""
    _, low = glider(medium)
    assert np.all(low.fe_power > 0), f"FE power {low.fe_power.tolist()} W"
    diff = low.difference_db()
    assert np.nanmax(np.abs(diff)) < GLIDER_TOL_DB, f"FE - estimate {diff.tolist()} dB"
    assert low.power_method == "outgoing"
    assert np.any(low.wet_surface_power[0] < 0)  # 10 Hz: what the outgoing split removes


@pytest.mark.slow
def test_glider_fe_power_is_the_sweeps(glider):
    """The FE power next to the estimate is the sweep's own ``power`` output (the same
    direct solve): 50 Hz in water, 1e-6 relative allowed (the factorisation's round-off,
    amplified by the reactive-to-active power ratio, 1e4 at 50 Hz)."""
    sweep, low = glider("water")
    i = GLIDER_GRID["water"].index(50.0)
    result = sweep.run([50.0], progress=False, configurations=("none",), method="direct")
    np.testing.assert_allclose(result.power["none"][0], low.fe_power[i], rtol=1e-6)
