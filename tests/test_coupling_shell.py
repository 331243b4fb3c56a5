"""The unsymmetric u-p system of Eq. (21) on a submerged elastic spherical shell.

Aluminium shell, outer radius a = 0.1 m, thickness h = 0.01 m (one P2 element layer),
uniform internal pressure 1 Pa, water to R = 0.2 m then the PML of
``test_acoustics_sphere`` (6 layers, shifted, BGT-terminated). Exact: the spherically
symmetric elastodynamic solution u_r = A j1(k_L r) + B y1(k_L r) with the fluid's radiation
impedance z0 = rho c ika/(1+ika) on r = a (:func:`exact.spheres.elastic_shell_response`;
Junger & Feit ch. 6-7 for the fluid loading, Graff 8.4 for the sphere's radial motion).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp

from exact.spheres import elastic_shell_response, pulsating_sphere_impedance
from geometry import names
from geometry.spheres import (
    CONTROL_SURFACE,
    FLUID_INNER,
    SHELL,
    SHELL_INNER,
    build_sphere_mesh,
    sphere_normal_from,
)
from vibroacoustic.materials import ALUMINIUM, WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile
from vibroacoustic.post import closed_surface_power, wet_surface_power, write_vtu
from vibroacoustic.solve.harmonic import HarmonicProblem
from vibroacoustic.system import AcousticModel, CoupledModel, StructuralModel
from vibroacoustic.system.affine import MINUS_OMEGA_SQUARED, AffineOperator

A, H, R, L = 0.1, 0.01, 0.2, 0.1
FLUID = [names.FLUID, FLUID_INNER]


def _exact(frequency_hz):
    return elastic_shell_response(
        inner_radius=A - H, outer_radius=A, omega=2 * np.pi * frequency_hz,
        internal_pressure=1.0, solid_density=ALUMINIUM.density,
        youngs_modulus=ALUMINIUM.youngs_modulus, poisson_ratio=ALUMINIUM.poisson_ratio,
        fluid_density=WATER.density, sound_speed=WATER.sound_speed)


def _coupled(mesh, materials):
    structure = StructuralModel(mesh, materials)
    prof = PMLProfile(R, L, WATER.sound_speed, absorption=4.0, sublayers=6,
                      frequency_shift=2 * WATER.sound_speed / R)
    fluid = AcousticModel(mesh, WATER, FLUID, pml_subdomains=[names.PML], pml=prof,
                          pml_outer=names.PML_OUTER)
    return CoupledModel(structure, fluid, names.WET_SURFACE)


@pytest.fixture(scope="module")
def mesh(tmp_path_factory):
    path = tmp_path_factory.mktemp("shell") / "shell.msh"
    build_sphere_mesh(path, radius=A, fluid_radius=R, surface_size=0.4, fluid_layers=4,
                      pml_thickness=L, pml_layers=6, shell_thickness=H, shell_layers=1)
    return load_mesh(path, normal_from=sphere_normal_from(shell=True))


@pytest.fixture(scope="module")
def model(mesh):
    return _coupled(mesh, {SHELL: ALUMINIUM})


class _CachedProblem(HarmonicProblem):
    """Solves each frequency once for the whole module (the tests share frequencies)."""

    def solve(self, frequency_hz, **kw):
        cache = self.__dict__.setdefault("_cache", {})
        if frequency_hz not in cache:
            cache[frequency_hz] = super().solve(frequency_hz, **kw)
        return cache[frequency_hz]


@pytest.fixture(scope="module")
def problem(model):
    return _CachedProblem(model.operator(), model.pressure_load(SHELL_INNER, 1.0),
                          active_dofs=model.dofs)


def wet_surface_means(model, x):
    """Mean radial displacement and mean pressure over the wet-surface nodes."""
    u, p = model.split(x)
    st = model.structure
    dofs = [st.boundary_dofs(names.WET_SURFACE, (c,)) for c in range(3)]
    loc = st.basis.doflocs[:, dofs[0]]
    ur = sum(u[d] * loc[c] for c, d in enumerate(dofs)) / np.linalg.norm(loc, axis=0)
    fb = model.acoustic.basis
    pd = fb.get_dofs(model.acoustic.facets(names.WET_SURFACE)).flatten()
    return ur.mean(), p[pd].mean()


@pytest.mark.parametrize("frequency_hz", [100.0, 1000.0, 2000.0])
def test_shell_displacement_and_surface_pressure(model, problem, frequency_hz):
    """Mean radial displacement within 1e-3 (measured 1.0e-4 at 100-2000 Hz: P2 across the
    wall, curved elements) and mean surface pressure within 5e-3 (measured 3.7e-4 ..
    5.5e-4) of the exact solution."""
    ur, p = wet_surface_means(model, problem.solve(frequency_hz).x)
    u_exact, p_exact = _exact(frequency_hz)
    assert abs(ur / u_exact - 1) < 1e-3
    assert abs(p / p_exact - 1) < 5e-3


def test_added_mass_sign_at_low_frequency(model, problem):
    """At 100 Hz (ka = 0.04) the fluid is an added mass: p(a) = -omega^2 rho a u /
    (1 + ika), so Re p / u < 0 (opposite to the outward displacement) and within 1 % of
    the incompressible -omega^2 rho a; measured 0.2 %. The flipped coupling sign (M_as =
    +rho K_as^T, built here) makes the fluid a negative mass: p / u > 0, and the test sees
    it."""
    f = 100.0
    omega = 2 * np.pi * f
    ur, p = wet_surface_means(model, problem.solve(f).x)
    assert (p / ur).real < 0
    assert (p / ur).real == pytest.approx(-omega**2 * WATER.density * A, rel=1e-2)
    assert abs((p / ur).imag) < 0.1 * abs((p / ur).real)
    mas = model.blocks()["Mas"]
    n_u, n_p = model.n_u, model.acoustic.n_dofs
    flip = sp.bmat([[sp.csr_matrix((n_u, n_u)), sp.csr_matrix((n_u, n_p))],
                    [-2.0 * mas, sp.csr_matrix((n_p, n_p))]])
    wrong = model.operator() + AffineOperator([(MINUS_OMEGA_SQUARED, flip)])
    x = HarmonicProblem(wrong, problem.load, active_dofs=model.dofs).solve(f).x
    ur_w, p_w = wet_surface_means(model, x)
    assert (p_w / ur_w).real > 0


@pytest.mark.parametrize("frequency_hz", [100.0, 2000.0])
def test_radiated_power_wet_surface_and_control_surface(model, problem, frequency_hz):
    """W = 1/2 Re(z0) |omega u_a|^2 4 pi a^2. Wet surface (Eq. 22, i omega u.n from the
    structure side): measured -0.0018 / -0.0026 dB at 100 / 2000 Hz; tolerance 0.05 dB.
    Control sphere r = 0.15 m (P2 gradient; see the sphere tests): measured -0.069 /
    -0.056 dB; tolerance 0.1 dB."""
    omega = 2 * np.pi * frequency_hz
    x = problem.solve(frequency_hz).x
    u_exact, _ = _exact(frequency_hz)
    z0 = pulsating_sphere_impedance(radius=A, omega=omega, density=WATER.density,
                                    sound_speed=WATER.sound_speed)
    exact = 0.5 * z0.real * abs(omega * u_exact) ** 2 * 4 * np.pi * A**2
    wet = wet_surface_power(model, x, omega)
    assert abs(10 * np.log10(wet / exact)) < 0.05
    flux = closed_surface_power(model.acoustic, model.split(x)[1], CONTROL_SURFACE, omega)
    assert abs(10 * np.log10(flux / exact)) < 0.1


def test_operator_is_eq21_unsymmetric(model):
    """M_as = -rho K_as^T exactly; A(omega) is not symmetric (nor is it made so); the
    u-p blocks sit where Eq. (21) puts them; K_as integrates n over the wet sphere to ~0
    per component (a closed surface) and n . x to 4 pi a^3 (checks the normal's sign)."""
    blocks = model.blocks()
    kas, mas = blocks["Kas"], blocks["Mas"]
    assert abs(mas + WATER.density * kas.T).max() == 0.0
    omega = 2 * np.pi * 500.0
    a = model.operator()(omega)
    n_u = model.n_u
    a_up, a_pu = a[:n_u, n_u:], a[n_u:, :n_u]
    assert abs(a_up - kas).max() < 1e-9 * abs(kas).max()  # K_as, coefficient 1
    assert abs(a_pu - omega**2 * WATER.density * kas.T).max() < 1e-9 * abs(a_pu).max()
    assert abs(a_up - a_pu.T).max() > 0.5 * abs(a_up).max()  # unsymmetric
    st = model.structure
    x = np.zeros(st.n_dofs)
    comp = np.arange(st.basis.N) % 3
    x[: st.basis.N] = st.basis.doflocs[comp, np.arange(st.basis.N)]  # u = x
    ones = np.ones(model.acoustic.n_dofs)
    assert x @ (kas @ ones) == pytest.approx(4 * np.pi * A**3, rel=2e-3)


@pytest.mark.parametrize("coupling", ["two_way", "one_way"])
def test_operator_on_active_unknowns_is_the_restriction(model, coupling):
    """``operator(active=...)`` restricts every block before embedding it: equal to the
    whole operator's ``submatrix(active, active)`` at 100, 700 and 2000 Hz (to rounding,
    1e-14 relative: duplicate entries may be summed in another order), for an arbitrary
    increasing subset of the unknowns. Two materials' operators built with one
    ``fluid_blocks`` and ``shared`` hold the same fluid terms, union and positions."""
    coupled = CoupledModel(model.structure, model.acoustic, names.WET_SURFACE,
                           coupling=coupling)
    rng = np.random.default_rng(7)
    active = np.sort(rng.choice(coupled.dofs, size=int(0.8 * coupled.dofs.size),
                                replace=False))
    whole = coupled.operator().submatrix(active, active)
    blocks: dict = {}
    shared: dict = {}
    direct = coupled.operator(fluid_blocks=blocks, active=active, shared=shared)
    assert direct.shape == (active.size, active.size)
    for f in (100.0, 700.0, 2000.0):
        a, b = whole(2 * np.pi * f), direct(2 * np.pi * f)
        assert abs(a - b).max() <= 1e-14 * abs(a).max()
    softer_shell = dataclasses.replace(ALUMINIUM, youngs_modulus=0.5 * ALUMINIUM.youngs_modulus)
    softer = coupled.operator({SHELL: softer_shell}, blocks, active=active,
                              shared=shared)
    pml = [q for q, c in enumerate(direct.coefficients) if c.name.startswith("omega^/")]
    assert pml
    for q in pml:
        r = softer.coefficients.index(direct.coefficients[q])
        assert np.shares_memory(softer.matrices[r].data, direct.matrices[q].data)
        assert softer._positions[r] is direct._positions[q]
    assert softer._pattern is direct._pattern
    with pytest.raises(ValueError, match="active of shape"):
        coupled.operator(active=active[::-1])


def test_any_number_of_solid_subdomains(mesh, model, problem):
    """Splitting the shell into two volume groups with the same material changes
    nothing (to round-off)."""
    shell = np.asarray(mesh.subdomains[SHELL])
    z = mesh.p[2, mesh.t[:, shell]].mean(axis=0)
    groups = {k: v for k, v in mesh.subdomains.items() if k != SHELL}
    groups.update(top=shell[z >= 0], bottom=shell[z < 0])
    split = mesh.with_subdomains(groups).with_boundaries(mesh.boundaries)
    other = _coupled(split, {"top": ALUMINIUM, "bottom": ALUMINIUM})
    x2 = HarmonicProblem(other.operator(), other.pressure_load(SHELL_INNER, 1.0),
                         active_dofs=other.dofs).solve(1000.0).x
    x1 = problem.solve(1000.0).x
    assert np.max(np.abs(x2 - x1)) < 1e-8 * np.max(np.abs(x1))


def test_vtu_with_displacement_and_pressure(model, problem, tmp_path):
    """The coupled fields write to one VTU."""
    import meshio
    u, p = model.split(problem.solve(500.0).x)
    path = write_vtu(tmp_path / "shell.vtu", model.structure.mesh, pressure=p, displacement=u)
    back = meshio.read(path)
    assert back.point_data["displacement_real"].shape[1] == 3
    assert set(back.point_data) >= {"pressure_abs", "displacement_imag"}


@pytest.mark.parametrize("frequency_hz", [100.0, 1000.0])
def test_one_way_coupling_is_the_in_vacuo_shell_radiating(model, frequency_hz):
    """coupling='one_way' drops the fluid's load on the shell: its radial displacement is
    the in-vacuo solution (the exact response with the fluid's density set to 0; within
    1e-3, as the coupled test) and the surface pressure is the radiation of that wall
    velocity, p = z0 i omega u with z0 = rho c ika / (1 + ika) (within 5e-3). At 1 kHz the
    water changes the exact displacement by more than 1 % (two-way against in vacuo), so
    the first check would fail for a two-way operator; at 100 Hz only by 1.8e-4."""
    one_way = CoupledModel(model.structure, model.acoustic, names.WET_SURFACE,
                           coupling="one_way")
    x = HarmonicProblem(one_way.operator(), one_way.pressure_load(SHELL_INNER, 1.0),
                        active_dofs=one_way.dofs).solve(frequency_hz).x
    ur, p = wet_surface_means(one_way, x)
    omega = 2 * np.pi * frequency_hz
    u_vacuo, _ = elastic_shell_response(
        inner_radius=A - H, outer_radius=A, omega=omega, internal_pressure=1.0,
        solid_density=ALUMINIUM.density, youngs_modulus=ALUMINIUM.youngs_modulus,
        poisson_ratio=ALUMINIUM.poisson_ratio, fluid_density=0.0,
        sound_speed=WATER.sound_speed)
    z0 = pulsating_sphere_impedance(radius=A, omega=omega, density=WATER.density,
                                    sound_speed=WATER.sound_speed)
    assert abs(ur / u_vacuo - 1) < 1e-3
    assert abs(p / (z0 * 1j * omega * ur) - 1) < 5e-3
    if frequency_hz >= 1000.0:
        assert abs(_exact(frequency_hz)[0] / u_vacuo - 1) > 1e-2
    with pytest.raises(ValueError, match="coupling='none' is not allowed"):
        CoupledModel(model.structure, model.acoustic, names.WET_SURFACE, coupling="none")


def test_bad_input(mesh, model):
    """A wet surface that is missing, or that does not separate structure from fluid, and
    models on different mesh objects, are refused with the name."""
    st, ac = model.structure, model.acoustic
    with pytest.raises(ValueError, match="hull_surface"):
        CoupledModel(st, ac, "hull_surface")
    with pytest.raises(ValueError, match="do not separate"):
        CoupledModel(st, ac, CONTROL_SURFACE)
    other = StructuralModel(mesh.with_subdomains(mesh.subdomains), {SHELL: ALUMINIUM})
    with pytest.raises(ValueError, match="same mesh"):
        CoupledModel(other, ac, names.WET_SURFACE)
