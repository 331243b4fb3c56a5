"""P2 elasticity against closed forms: bar (EA/L and axial waves), Lamé ring including
nu -> 0.5, Timoshenko beam modes, rigid-body modes, and convergence rates."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from skfem import Functional

from exact.timoshenko import natural_frequencies as timoshenko_frequencies
from meshes import box, quarter_annulus
from vibroacoustic.materials import ALUMINIUM, SolidMaterial
from vibroacoustic.solve.harmonic import HarmonicProblem, combine_prescribed
from vibroacoustic.system import StructuralModel


def _roller_bar(model, traction_force):
    """Bar on rollers: u_x = 0 at x = 0, u_y = 0 on y = 0, u_z = 0 on z = 0; force on x = L.
    The exact uniaxial-stress solution is linear in x, y, z and these supports do not
    disturb it."""
    dofs, values = combine_prescribed((model.boundary_dofs("left", (0,)), 0.0),
                                      (model.boundary_dofs("bottom", (1,)), 0.0),
                                      (model.boundary_dofs("front", (2,)), 0.0))
    load = model.surface_load("right", np.array([traction_force, 0.0, 0.0]))
    return HarmonicProblem(model.operator(), load, prescribed_dofs=dofs,
                           prescribed_values=values)


def _mean_ux(model, x, boundary):
    dofs = model.boundary_dofs(boundary, (0,))
    return x[dofs].real.mean()


def test_static_axial_stiffness_ea_over_l():
    """k = F / u(L) = E A / L exactly: the uniaxial solution is linear, which P2 contains,
    so only round-off remains (1e-9). The reactions at x = 0 balance the load."""
    length, side, force = 0.3, 0.02, 1e3
    model = StructuralModel(box((length, side, side), (6, 2, 2)), {"all": ALUMINIUM})
    problem = _roller_bar(model, force)
    sol = problem.solve_static()
    k = force / _mean_ux(model, sol.x, "right")
    assert k == pytest.approx(ALUMINIUM.youngs_modulus * side**2 / length, rel=1e-9)
    left = np.searchsorted(problem.prescribed_dofs, model.boundary_dofs("left", (0,)))
    assert -sol.reactions[left].real.sum() == pytest.approx(force, rel=1e-9)


@pytest.mark.parametrize("frequency_hz", [300.0, 2000.0])
def test_axial_waves_in_a_bar(frequency_hz):
    """nu = 0 makes the 3-D bar exactly 1-D: u(L) = F tan(kL) / (E A k), k = omega/c, the
    fixed-free rod (first resonance c/4L = 1272 Hz, so 2000 Hz lies above it). P2 with
    20 elements has phase error ~ (kh)^4 / 1e3; 1e-4 relative is ten times what it gives."""
    mat = SolidMaterial("nu0", 2780.0, 7.2e10, 0.0)
    length, side, force = 1.0, 0.05, 1.0
    model = StructuralModel(box((length, side, side), (20, 1, 1)), {"all": mat})
    sol = _roller_bar(model, force).solve(frequency_hz)
    k = 2 * np.pi * frequency_hz / mat.bar_wave_speed
    exact = force * np.tan(k * length) / (mat.youngs_modulus * side**2 * k)
    assert _mean_ux(model, sol.x, "right") == pytest.approx(exact, rel=1e-4)


def _lame_ring(mat, n_radial, inner=0.05, outer=0.08, height=0.01, delta=1e-4, mixed=False):
    """Quarter ring in plane strain: u_r(a) = delta, u(b) = 0. Exact: u_r = A r + B / r with
    A = delta a / (a^2 - b^2), B = -A b^2; sigma_rr(a) = 2 (lambda + mu) A - 2 mu B / a^2."""
    model = StructuralModel(quarter_annulus(inner, outer, height, n_radial), {"all": mat},
                            mixed=("all",) if mixed else ())
    loc = model.basis.doflocs
    radius = np.hypot(loc[0], loc[1])
    ring = model.boundary_dofs("inner")
    comp = ring % 3
    radial = np.where(comp == 2, 0.0, delta * loc[comp, ring] / radius[ring])
    dofs, values = combine_prescribed(
        (ring, radial), (model.boundary_dofs("outer"), 0.0),
        (model.boundary_dofs("bottom", (2,)), 0.0), (model.boundary_dofs("top", (2,)), 0.0),
        (model.boundary_dofs("theta0", (1,)), 0.0), (model.boundary_dofs("theta90", (0,)), 0.0))
    sol = HarmonicProblem(model.operator(), prescribed_dofs=dofs, prescribed_values=values,
                          active_dofs=model.dofs).solve_static()
    lam, mu = (v.real for v in mat.lame_parameters)
    a_coef = delta * inner / (inner**2 - outer**2)
    b_coef = -a_coef * outer**2

    @Functional
    def error_sq(w):
        r = np.hypot(w.x[0], w.x[1])
        ur = a_coef * r + b_coef / r
        u = w["u"]
        return (u[0] - ur * w.x[0] / r) ** 2 + (u[1] - ur * w.x[1] / r) ** 2 + u[2] ** 2

    u_h = model.basis.interpolate(sol.x.real[: model.basis.N])
    l2 = np.sqrt(error_sq.assemble(model.basis, u=u_h))
    # Radial reaction on the inner face: consistent nodal forces dotted with e_r.
    react = sol.reactions[np.searchsorted(dofs, ring)].real
    in_plane = comp < 2
    force = np.sum(react[in_plane] * loc[comp[in_plane], ring[in_plane]]
                   / radius[ring[in_plane]])
    sigma_a = 2 * (lam + mu) * a_coef - 2 * mu * b_coef / inner**2
    exact_force = -sigma_a * (np.pi / 2) * inner * height
    return (outer - inner) / n_radial, l2, force / exact_force - 1.0


@pytest.mark.parametrize("nu, mixed", [(0.3, False), (0.49, False), (0.49, True),
                                       (0.4999, True)])
def test_lame_ring_convergence_rates(nu, mixed):
    """Displacement L2 error falls as h^3 (P2 on curved P2 geometry, also in the mixed
    P2/P1 form) and the reaction force (a functional) as h^4. Fitted slopes over
    h = (b - a) / 2, 4, 8; measured 2.97 / 3.16 (L2) and 3.9-4.0 (force) in displacement
    form: +-0.3 allows the pre-asymptotic coarsest mesh."""
    mat = SolidMaterial("solid", 1100.0, 1e7, nu)
    h, l2, force = np.array([_lame_ring(mat, n, mixed=mixed) for n in (2, 4, 8)]).T
    assert np.polyfit(np.log(h), np.log(l2), 1)[0] == pytest.approx(3.0, abs=0.3)
    assert np.polyfit(np.log(h), np.log(np.abs(force)), 1)[0] == pytest.approx(4.0, abs=0.3)
    assert abs(force[-1]) < 1e-6


def test_nearly_incompressible_ring_does_not_lock():
    """nu = 0.4999 (lambda / mu = 5000): a locking discretisation is off by O(1); P2 gives
    the Lamé reaction within 3e-6 on 4 elements through the thickness (measured 2.4e-6)
    and within 3e-5 on 2 (measured 3.3e-5 at nu = 0.4999, 7.3e-5 at nu = 0.49). Hence no
    mixed u-p formulation for the rubber (Table 1: nu = 0.49)."""
    mat = SolidMaterial("rubber", 1100.0, 1e7, 0.4999)
    assert abs(_lame_ring(mat, 4)[2]) < 5e-6
    assert abs(_lame_ring(mat, 2)[2]) < 5e-5


def _lowest_frequencies(model, count, fixed=None):
    k = model.stiffness().real.tocsc()
    m = model.mass().tocsc()
    if fixed is not None:
        free = np.setdiff1d(np.arange(k.shape[0]), fixed)
        k, m = k[free][:, free], m[free][:, free]
    w2 = spla.eigsh(k, k=count, M=m, sigma=-1e3, which="LM", return_eigenvectors=False)
    return np.sqrt(np.abs(np.sort(w2))) / (2 * np.pi)


BEAM = dict(length=1.0, side=0.05)  # L/h = 20


def test_free_free_beam_against_timoshenko():
    """Square aluminium beam, L/h = 20, free-free: the first three bending pairs against
    the Timoshenko beam with Cowper's shear coefficient. Measured on 40x2x2 P2 cells:
    +0.02, +0.06, +0.13 %; converged (60x3x3) +0.01, +0.04, +0.09 % (the beam theory's
    own error). 0.25 % bounds both."""
    length, side = BEAM["length"], BEAM["side"]
    model = StructuralModel(box((length, side, side), (40, 2, 2)), {"all": ALUMINIUM})
    f = _lowest_frequencies(model, 12)
    assert np.all(f[:6] < 1e-3 * f[6])  # six rigid-body modes
    exact = timoshenko_frequencies(length, 7.2e10, 0.3, 2780.0, side, side,
                                   ("free", "free"), 3, 3000.0)
    np.testing.assert_allclose(f[6::2], exact, rtol=2.5e-3)
    np.testing.assert_allclose(f[7::2], exact, rtol=2.5e-3)  # the other bending plane


def test_cantilever_beam_against_timoshenko():
    """Same beam clamped at x = 0 (all DOFs of the end face fixed). Measured +0.37, +0.37,
    +0.41 % on 40x2x2 cells and +0.28-0.32 % converged: a fully clamped 3-D face also
    stops the Poisson contraction that beam theory leaves free, which stiffens the root.
    0.6 % bounds it."""
    length, side = BEAM["length"], BEAM["side"]
    model = StructuralModel(box((length, side, side), (40, 2, 2)), {"all": ALUMINIUM})
    f = _lowest_frequencies(model, 6, fixed=model.boundary_dofs("left"))
    exact = timoshenko_frequencies(length, 7.2e10, 0.3, 2780.0, side, side,
                                   ("clamped", "free"), 3, 3000.0)
    np.testing.assert_allclose(f[0::2], exact, rtol=6e-3)
    np.testing.assert_allclose(f[1::2], exact, rtol=6e-3)


def test_rigid_body_modes_and_mass():
    """A free body: K annihilates the six rigid-body fields (to round-off relative to
    ||K||), and the consistent mass gives r^T M r = rho V for a unit translation and the
    exact moment of inertia for a unit rotation about z: rho V (Lx^2 + Ly^2) / 12 about
    the centroid, + rho V d^2 off it (parallel axes)."""
    lx, ly, lz = 0.4, 0.2, 0.1
    model = StructuralModel(box((lx, ly, lz), (4, 2, 1)), {"all": ALUMINIUM})
    modes = model.rigid_body_modes()
    k = model.stiffness().real
    assert np.abs(k @ modes).max() < 1e-9 * abs(k).max()
    m = model.mass()
    mass = ALUMINIUM.density * lx * ly * lz
    assert modes[:, 0] @ m @ modes[:, 0] == pytest.approx(mass, rel=1e-12)
    # rotation about the z axis through the origin (a corner): I = m (lx^2 + ly^2) / 3
    assert modes[:, 5] @ m @ modes[:, 5] == pytest.approx(mass * (lx**2 + ly**2) / 3,
                                                          rel=1e-12)


def test_materials_change_without_reassembly():
    """K is linear in (lambda, mu) and M in rho: doubling E doubles K exactly, and the loss
    factor multiplies K by (1 + i eta)."""
    model = StructuralModel(box((0.1, 0.1, 0.1), (1, 1, 1)), {"all": ALUMINIUM})
    k = model.stiffness()
    stiffer = SolidMaterial("al2", 2780.0, 1.44e11, 0.3, loss_factor=0.1)
    k2 = model.stiffness({"all": stiffer})
    assert abs(k2 - 2 * (1 + 0.1j) * k).max() < 1e-12 * abs(k).max()


def test_per_subdomain_materials():
    """Two halves of a bar in series: k = 1 / (L1/(E1 A) + L2/(E2 A)). With nu = 0 in both
    (so the halves' lateral strains cannot clash at the interface) u is piecewise linear
    with a kink on a mesh plane, which P2 holds exactly: 1e-9."""
    mesh = box((0.2, 0.02, 0.02), (4, 1, 1))
    mid = mesh.p[0, mesh.t].mean(axis=0)
    mesh = mesh.with_subdomains({"soft": np.flatnonzero(mid < 0.1),
                                 "stiff": np.flatnonzero(mid > 0.1)})
    soft = SolidMaterial("soft", 1100.0, 1e9, 0.0)
    stiff = SolidMaterial("stiff", 2780.0, 7.2e10, 0.0)
    model = StructuralModel(mesh, {"soft": soft, "stiff": stiff})
    sol = _roller_bar(model, 10.0).solve_static()
    k = 10.0 / _mean_ux(model, sol.x, "right")
    area = 0.02**2
    assert k == pytest.approx(1 / (0.1 / (1e9 * area) + 0.1 / (7.2e10 * area)), rel=1e-9)


def test_bad_structure_input():
    mesh = box((0.1, 0.1, 0.1), (1, 1, 1))
    with pytest.raises(ValueError, match=r"subdomain\(s\) \['wing'\] given in materials are "
                       r"not in the mesh: it has \['all'\]"):
        StructuralModel(mesh, {"wing": ALUMINIUM})
    with pytest.raises(ValueError, match=r"materials\['all'\]='steel' is not allowed"):
        StructuralModel(mesh, {"all": "steel"})
    model = StructuralModel(mesh, {"all": ALUMINIUM})
    with pytest.raises(ValueError, match=r"boundary='inner' is not in the mesh: it has"):
        model.boundary_dofs("inner")
    with pytest.raises(ValueError, match=r"frequency_hz=0.0 is not allowed"):
        HarmonicProblem(model.operator()).solve(0.0)
    with pytest.raises(ValueError, match=r"DOF 0 is prescribed twice with different values"):
        combine_prescribed(([0, 1], 0.0), ([0], 1.0))


def test_load_cases_share_one_factorisation():
    """Prescribed values with k columns solve k load cases at once; each column equals the
    single-case solve (same factorisation, so to round-off)."""
    model = StructuralModel(box((0.2, 0.02, 0.02), (4, 1, 1)), {"all": ALUMINIUM})
    left, right = model.boundary_dofs("left"), model.boundary_dofs("right")
    dofs = np.concatenate([left, right])
    order = np.argsort(dofs)
    cases = np.zeros((dofs.size, 2))
    cases[left.size:, 0] = 1e-6 * (right % 3 == 0)  # pull the end along x
    cases[left.size:, 1] = 1e-6 * (right % 3 == 1)  # push it along y
    both = HarmonicProblem(model.operator(), prescribed_dofs=dofs[order],
                           prescribed_values=cases[order]).solve(500.0)
    assert both.x.shape == (model.n_dofs, 2) and both.reactions.shape == (dofs.size, 2)
    for j in range(2):
        one = HarmonicProblem(model.operator(), prescribed_dofs=dofs[order],
                              prescribed_values=cases[order, j]).solve(500.0)
        np.testing.assert_allclose(both.x[:, j], one.x, rtol=1e-10, atol=1e-18)
        np.testing.assert_allclose(both.reactions[:, j], one.reactions, rtol=1e-8,
                                   atol=1e-8 * np.abs(one.reactions).max())


def test_hanging_bar_under_gravity():
    """A nu = 0 bar fixed at x = 0 (rollers) under gravity g along +x: u(L) = rho g L^2 / (2E)
    (quadratic in x, which P2 holds: 1e-9) and the support carries the weight rho V g."""
    mat = SolidMaterial("nu0", 2780.0, 7.2e10, 0.0)
    length, side, g = 2.0, 0.05, 9.81
    model = StructuralModel(box((length, side, side), (4, 1, 1)), {"all": mat})
    problem = _roller_bar(model, 0.0)
    problem = HarmonicProblem(model.operator(), model.gravity_load([g, 0.0, 0.0]),
                              prescribed_dofs=problem.prescribed_dofs,
                              prescribed_values=problem.prescribed_values)
    sol = problem.solve_static()
    tip = _mean_ux(model, sol.x, "right")
    assert tip == pytest.approx(mat.density * g * length**2 / (2 * mat.youngs_modulus), rel=1e-9)
    left = np.searchsorted(problem.prescribed_dofs, model.boundary_dofs("left", (0,)))
    weight = mat.density * length * side**2 * g
    assert -sol.reactions[left].real.sum() == pytest.approx(weight, rel=1e-9)


def test_point_load_is_work_equivalent_and_balanced():
    """A point force F at an interior point: the load vector does work F . u for any P2
    field u (here a rigid translation and rotation, exactly), and on the bar the supports
    react with -F in total."""
    model = StructuralModel(box((0.3, 0.02, 0.02), (6, 2, 2)), {"all": ALUMINIUM})
    point, force = np.array([0.3, 0.013, 0.007]), np.array([2.0, -1.0, 0.5])
    load = model.point_load(point, force)
    modes = model.rigid_body_modes()
    assert load @ modes[:, 0] == pytest.approx(force[0], rel=1e-12)
    # rotation about z: u = (-y, x, 0) at the point
    assert load @ modes[:, 5] == pytest.approx(-point[1] * force[0] + point[0] * force[1],
                                               rel=1e-12)
    problem = _roller_bar(model, 0.0)
    problem = HarmonicProblem(model.operator(), load, prescribed_dofs=problem.prescribed_dofs,
                              prescribed_values=problem.prescribed_values)
    sol = problem.solve_static()
    comp = problem.prescribed_dofs % 3
    assert -sol.reactions[comp == 0].real.sum() == pytest.approx(force[0], rel=1e-9)
