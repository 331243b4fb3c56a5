"""The Cartesian (box) PML: its map, its affine split, and radiation against closed forms.

The layer is ``x~_i = x_i + beta Sigma(d_i)`` (:mod:`vibroacoustic.physics.box_pml`).

* The weights of :meth:`BoxPMLProfile.weights` give ``Lambda = det J J^-1 J^-T`` and ``det J``
  of a central-difference Jacobian of :meth:`BoxPMLProfile.stretched` in a face, an edge
  and a corner region (relative 1e-6: the step 1e-6 m gives ~1e-9).
* The assembled affine operator at a frequency equals a direct complex assembly of ``int
  Lambda grad p . grad q - k^2 det J p q`` with the exact ``Lambda`` (relative 1e-5: the
  interpolation of ``1 / (1 + beta sigma)`` is fitted to 1e-6).
* A rigid sphere ``a = 0.1 m`` in air in the cube ``|x_i| <= 0.2 m`` with a 0.1 m layer,
  gmsh's unstructured straight-sided tetrahedra (edge 0.04 m, 0.02 m on the sphere): the
  power of the outgoing modes ``h_n(kr) P_n(cos theta)``, ``n = 0, 1, 2`` (Morse & Ingard 7.2,
  :mod:`exact.spheres`) within 0.05 dB at 1 kHz (measured -0.012 / +0.012 / -0.036 dB; the
  tolerance is the issue's target, 1.4x the worst measured). With the time convention's sign
  flipped the layer amplifies, and the same check fails: the power comes out negative.
"""

from __future__ import annotations

import numpy as np
import pytest
from skfem import Basis, BilinearForm, ElementTetP2
from skfem.helpers import grad

from exact.spheres import radiating_sphere_power
from geometry import names
from geometry.spheres import build_sphere_in_box_mesh, sphere_normal_from
from vibroacoustic.materials import AIR
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import helmholtz_mass_form, helmholtz_stiffness_form
from vibroacoustic.physics.box_pml import BoxPMLProfile
from vibroacoustic.post import prescribed_velocity_power
from vibroacoustic.solve.direct import factorize
from vibroacoustic.system import AcousticModel
from vibroacoustic.system.affine import AffineOperator

A, B, L = 0.1, 0.2, 0.1


def _profile(**kw):
    kw.setdefault("lowest_frequency_hz", 400.0)
    return BoxPMLProfile((-B, -B, -B), (B, B, B), L, AIR.sound_speed, **kw)


def _exact_tensors(prof, x, omega):
    beta = prof.alpha / (omega + prof.alpha * prof.frequency_shift)
    s = 1 + beta * prof.sigma(x)
    det = s.prod(axis=0)
    return np.stack([det / s[i] ** 2 for i in range(3)]), det


@pytest.mark.parametrize("point", [[0.25, 0.05, -0.1], [0.23, 0.27, 0.0],
                                   [-0.26, 0.22, -0.29]], ids=["face", "edge", "corner"])
def test_weights_give_the_jacobian_of_the_map(point):
    """Lambda and det J from the weights equal those of the map's finite-difference
    Jacobian (relative 1e-6)."""
    prof = _profile()
    omega = 2 * np.pi * 700.0
    beta = prof.alpha / omega
    x = np.asarray(point)
    step = 1e-6
    jac = np.column_stack([(prof.stretched(x + step * e, omega)
                            - prof.stretched(x - step * e, omega)) / (2 * step)
                           for e in np.eye(3)])
    det = np.linalg.det(jac)
    lam = det * np.linalg.inv(jac) @ np.linalg.inv(jac).T
    w = prof.weights(x[:, None])
    det_w = 1 + beta * w.det[0][0] + beta ** 2 * w.det[1][0] + beta ** 3 * w.det[2][0]
    lam_w = np.diag([(1 + 2 * beta * w.pair_sum[i, 0] + beta ** 2 * w.pair_product[i, 0])
                     / (1 + beta * w.sigma[i, 0]) for i in range(3)])
    assert abs(det_w - det) < 1e-6 * abs(det)
    assert np.abs(lam_w - lam).max() < 1e-6 * np.abs(lam).max()


@pytest.fixture(scope="module")
def box_mesh(tmp_path_factory):
    path = tmp_path_factory.mktemp("box_pml") / "sphere_in_box.msh"
    build_sphere_in_box_mesh(path, radius=A, clearance=B - A, pml_thickness=L, size=0.04,
                             surface_size=0.02)
    return load_mesh(path, normal_from=sphere_normal_from())


def _model(mesh, **kw):
    return AcousticModel(mesh, AIR, [names.FLUID], pml_subdomains=[names.PML],
                         pml=_profile(**kw), pml_outer=names.PML_OUTER)


@pytest.fixture(scope="module")
def box_model(box_mesh):
    return _model(box_mesh)


def test_affine_operator_is_the_exact_layer(box_mesh, box_model):
    """The sum of the stored terms at 600 Hz equals the complex form with the exact
    Lambda and det J (relative 1e-5), on the layer's elements."""
    model = box_model
    omega = 2 * np.pi * 600.0
    prof = model.pml
    basis = Basis(box_mesh, ElementTetP2(), intorder=model.intorder,
                  elements=model.pml_elements)
    lam, det = _exact_tensors(prof, np.asarray(basis.global_coordinates()), omega)

    @BilinearForm(dtype=np.complex128)
    def layer(p, q, w):
        gp, gq = grad(p), grad(q)
        return (sum(w.lam[i] * gp[i] * gq[i] for i in range(3))
                - (omega / AIR.sound_speed) ** 2 * w.det * p * q)

    direct = layer.assemble(basis, lam=lam, det=det)
    fluid = Basis(box_mesh, ElementTetP2(), intorder=model.intorder,
                  elements=model.fluid_elements)
    direct = (direct + helmholtz_stiffness_form.assemble(fluid)
              - (omega / AIR.sound_speed) ** 2 * helmholtz_mass_form.assemble(fluid))
    volume = AffineOperator(model.terms[:-3])(omega)  # the last three: the termination
    assert model.pml_stretch.max_error <= 1e-6
    assert abs(volume - direct).max() < 1e-5 * abs(direct).max()


def _errors_db(model, frequency_hz, modes=(0, 1, 2)):
    omega = 2 * np.pi * frequency_hz
    d = model.dofs
    lu = factorize(model.operator()(omega)[d][:, d])
    out = {}
    for n in modes:
        def vn(x, normal, n=n):
            c = x[2] / np.linalg.norm(x, axis=0)
            return np.ones_like(c) if n == 0 else c if n == 1 else 0.5 * (3 * c ** 2 - 1)
        p = np.zeros(model.n_dofs, dtype=complex)
        p[d] = lu.solve(model.normal_velocity_load(names.WET_SURFACE, vn)(omega)[d])
        w_fe = prescribed_velocity_power(model, p, names.WET_SURFACE, vn)
        w_ex = radiating_sphere_power(n=n, radius=A, omega=omega, density=AIR.density,
                                      sound_speed=AIR.sound_speed)
        out[n] = 10 * np.log10(w_fe / w_ex) if w_fe > 0 else -np.inf
    return out


def test_released_terms_are_assembled_again_as_they_were(box_model):
    """After :meth:`AcousticModel.release_terms` the terms are gone from the model and
    come back, on first use, equal to the first assembly (to the bit: the same forms on the
    same mesh) with the same coefficients. (The module's model: the other tests get the
    same terms back.)"""
    model = box_model
    first = [(c, m.copy()) for c, m in model.terms]
    model.release_terms()
    assert model._terms is None
    again = model.terms
    assert model._terms is again
    assert [c for c, _ in again] == [c for c, _ in first]
    for (_, a), (_, b) in zip(first, again):
        assert (a != b).nnz == 0


def test_sphere_in_a_box_radiates_the_closed_form_powers(box_mesh, box_model):
    """Monopole, dipole and quadrupole within 0.05 dB at 1 kHz in air; the flipped sign
    (an amplifying layer) is off by more than 1 dB (measured: a negative power)."""
    errors = _errors_db(box_model, 1000.0)
    assert max(abs(e) for e in errors.values()) < 0.05, errors
    wrong = _errors_db(_model(box_mesh, convention="exp(-iwt)"), 1000.0, modes=(0,))
    assert abs(wrong[0]) > 1.0, wrong


@pytest.mark.slow
def test_sphere_in_a_box_converges(tmp_path):
    """Edge 0.03 m (64 k unknowns): within 0.05 dB from 500 Hz to 2 kHz (measured -0.018 ..
    +0.040 dB at 500 Hz, <= 0.016 dB at 1 and 2 kHz; at 0.04 m 2 kHz gives +0.059 dB)."""
    path = tmp_path / "fine.msh"
    build_sphere_in_box_mesh(path, radius=A, clearance=B - A, pml_thickness=L, size=0.03,
                             surface_size=0.02)
    model = _model(load_mesh(path, normal_from=sphere_normal_from()), lowest_frequency_hz=50.0)
    for f, modes in ((500.0, (0, 1)), (1000.0, (0, 1, 2)), (2000.0, (0, 1, 2))):
        errors = _errors_db(model, f, modes)
        assert max(abs(e) for e in errors.values()) < 0.05, (f, errors)


@pytest.mark.parametrize("kwargs, match", [
    ({"lower": (0, 0, 0), "upper": (1, -1, 1)}, "lower must be below upper"),
    ({"lower": (0, 0), "upper": (1, 1, 1)}, "lower="),
    ({"termination": "bgt"}, "termination='bgt'"),
    ({"thickness": 0.0}, "thickness"),
    ({"lowest_frequency_hz": -1.0}, "lowest_frequency_hz"),
])
def test_bad_profiles_are_refused(kwargs, match):
    args = {"lower": (-B,) * 3, "upper": (B,) * 3, "thickness": L,
            "sound_speed": AIR.sound_speed, **kwargs}
    with pytest.raises(ValueError, match=match):
        BoxPMLProfile(**args)


def test_a_profile_that_is_not_the_mesh_is_refused(box_mesh):
    with pytest.raises(ValueError, match="do not fill the box layer"):
        AcousticModel(box_mesh, AIR, [names.FLUID], pml_subdomains=[names.PML],
                      pml=BoxPMLProfile((-0.3,) * 3, (0.3,) * 3, L, AIR.sound_speed),
                      pml_outer=names.PML_OUTER)
    with pytest.raises(ValueError, match="plane-wave termination needs"):
        AcousticModel(box_mesh, AIR, [names.FLUID], pml_subdomains=[names.PML],
                      pml=_profile())


BOX_CASE = """
[mesh]
file = "{mesh}"
[frequencies]
values_hz = [1000.0]
[medium]
kind = "air"
[fluid]
volumes = ["fluid"]
[pml]
shape = "box"
volumes = ["pml"]
outer_surface = "pml_outer"
lowest_frequency_hz = 400.0
[loads.wet_surface]
normal_velocity_ms = "0.01 * cos(theta)"
"""


@pytest.mark.slow
def test_box_layer_from_a_case_file(tmp_path):
    """``[pml] shape = "box"`` measures the layer from the mesh (interface 0.2 m, 0.1 m
    thick) and radiates the dipole's closed-form power at 1 kHz (0.05 dB, as above); a
    stated thickness that is not the mesh's, and a sphere-only key, are refused by name.
    Slow: 16-22 s, a second assembly of the layer the other tests check."""
    from vibroacoustic.case import CaseError, solve_case

    path = tmp_path / "sphere_in_box.msh"
    build_sphere_in_box_mesh(path, radius=A, clearance=B - A, pml_thickness=L, size=0.04,
                             surface_size=0.02)
    case = tmp_path / "box.toml"
    case.write_text(BOX_CASE.format(mesh=path.name))
    result = solve_case(case)
    pml = result.metadata["model"]["pml"]
    assert pml["shape"] == "box" and pml["termination"] == "plane_wave"
    assert pml["thickness_m"] == pytest.approx(L, rel=1e-9)
    assert pml["lower_m"] == pytest.approx([-B] * 3, rel=1e-9)
    exact = radiating_sphere_power(n=1, radius=A, omega=2 * np.pi * 1000.0,
                                   density=AIR.density, sound_speed=AIR.sound_speed,
                                   velocity=0.01)
    assert abs(10 * np.log10(result["sound_power_w"][0] / exact)) < 0.05
    bad = tmp_path / "bad.toml"
    bad.write_text(BOX_CASE.format(mesh=path.name).replace('shape = "box"',
                                                           'shape = "box"\nthickness = 0.2'))
    with pytest.raises(CaseError, match="pml.thickness=0.2 does not match the mesh"):
        solve_case(bad)
    bad.write_text(BOX_CASE.format(mesh=path.name).replace('shape = "box"',
                                                           'shape = "box"\ninner_radius = 0.2'))
    with pytest.raises(CaseError, match="inner_radius"):
        solve_case(bad)
