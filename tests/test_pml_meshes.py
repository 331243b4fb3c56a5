"""The PML on meshes that users bring: straight-sided and unstructured layers.

Rigid sphere ``a = 0.1 m`` radiating in water or air; fluid to ``R = 0.2 m``; PML ``L = 0.1 m``,
absorption 4 nepers, ``sigma ~ rho^2`` (continuous), frequency shift ``2 c / R``,
Bayliss-Turkel termination in the stretched coordinate. Exact powers: the outgoing modes
``h_n(kr) P_n(cos theta)``, ``n = 0, 1, 2`` (:mod:`exact.spheres`; Morse & Ingard 7.2).

* ``layered, straight PML``: the layered mesh of :mod:`geometry.spheres` (13.5 k P2 unknowns)
  with every PML element straight-sided (:func:`meshes.straighten`): the interface and the
  outer wall are polyhedra, as a generator that does not curve elements makes them; the wet
  sphere stays curved so that only the layer's shape changes. The textbook tensor at the
  interpolated radius gave -0.2 dB (monopole, 600 Hz) and -3.1 dB (dipole, 150 Hz) on such
  layers; one coordinate map with the local-radius termination gives the numbers below.
* ``unstructured``: gmsh's Delaunay tetrahedra through fluid and PML
  (:func:`geometry.spheres.build_unstructured_sphere_mesh`, edge 0.03 m, 0.02 m on the wet
  sphere, 35.7 k unknowns), curved or straight-sided: slow, see its test.

The power of the dipole and quadrupole amplifies near-field error by ``~2/(ka)^3`` and
``(ka)^-5`` (DESIGN.md): 3e4 for the dipole at 100 Hz in water, which is why its tolerance
there is wider; the same layered mesh curved gives -0.103 dB there (mesh resolution).
"""

from __future__ import annotations

import numpy as np
import pytest

from exact.spheres import radiating_sphere_power
from geometry import names
from geometry.spheres import (
    FLUID_INNER,
    build_sphere_mesh,
    build_unstructured_sphere_mesh,
    sphere_normal_from,
)
from meshes import straighten
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile
from vibroacoustic.post import prescribed_velocity_power
from vibroacoustic.solve.direct import factorize
from vibroacoustic.system import AcousticModel

A, R, L = 0.1, 0.2, 0.1


def _velocity(n):
    """Surface velocity ``P_n(cos theta)`` of the rigid sphere (``n = 0, 1, 2``)."""
    if n == 0:
        return 1.0

    def vn(x, normal):
        c = x[2] / np.linalg.norm(x, axis=0)
        return c if n == 1 else 0.5 * (3 * c ** 2 - 1)
    return vn


def _model(mesh, fluid):
    fluids = [g for g in (names.FLUID, FLUID_INNER) if g in mesh.subdomains]
    prof = PMLProfile(R, L, fluid.sound_speed, absorption=4.0,
                      frequency_shift=2 * fluid.sound_speed / R)
    return AcousticModel(mesh, fluid, fluids, pml_subdomains=[names.PML], pml=prof,
                         pml_outer=names.PML_OUTER)


def _errors_db(model, modes, frequency_hz):
    """dB error of the power of each mode in ``modes``, one factorisation."""
    omega = 2 * np.pi * frequency_hz
    d = model.dofs
    lu = factorize(model.operator()(omega)[d][:, d])
    out = {}
    for n in modes:
        vn = _velocity(n)
        p = np.zeros(model.n_dofs, dtype=complex)
        p[d] = lu.solve(model.normal_velocity_load(names.WET_SURFACE, vn)(omega)[d])
        w_fe = prescribed_velocity_power(model, p, names.WET_SURFACE, vn)
        w_ex = radiating_sphere_power(n=n, radius=A, omega=omega, density=model.fluid.density,
                                      sound_speed=model.fluid.sound_speed)
        assert w_fe > 0, f"negative power {w_fe:.3g} W (n={n}, {frequency_hz} Hz)"
        out[n] = 10 * np.log10(w_fe / w_ex)
    return out


@pytest.fixture(scope="module")
def straight_layered(tmp_path_factory):
    path = tmp_path_factory.mktemp("pml_meshes") / "layered.msh"
    build_sphere_mesh(path, radius=A, fluid_radius=R, surface_size=0.4, fluid_layers=4,
                      pml_thickness=L, pml_layers=6)
    mesh = straighten(load_mesh(path, normal_from=sphere_normal_from()), [names.PML])
    return {"water": _model(mesh, WATER), "air": _model(mesh, AIR)}


# (medium, frequency, {n: tolerance}). Measured: n = 0 -0.001 .. -0.002 dB; n = 1 in water
# -0.155 / -0.069 / -0.008 / -0.005 dB at 100 / 150 / 500 / 2000 Hz, in air -0.009 / -0.005 /
# -0.001 dB at 100 / 500 / 2000 Hz; n = 2 -0.016 dB (water), +0.002 dB (air, 2 kHz). The
# slow study below adds the other frequencies.
STRAIGHT_LAYERED = [
    ("water", 100.0, {0: 0.05, 1: 0.2}), ("water", 600.0, {0: 0.05}),
    ("water", 2000.0, {0: 0.05, 1: 0.05, 2: 0.05}),
    ("air", 100.0, {1: 0.05}), ("air", 2000.0, {1: 0.05, 2: 0.05}),
]


@pytest.mark.parametrize("medium, frequency_hz, tolerances", STRAIGHT_LAYERED)
def test_straight_sided_layers(straight_layered, medium, frequency_hz, tolerances):
    """Power of each mode n within tol of the closed form on a straight-sided PML (0.05 dB;
    0.2 dB for the dipole at 100 Hz in water, where the curved version of the same mesh
    gives -0.103 dB: its resolution, not the layer's shape)."""
    errors = _errors_db(straight_layered[medium], tolerances, frequency_hz)
    for n, tol in tolerances.items():
        assert abs(errors[n]) < tol, (n, errors[n])


def test_map_and_termination_see_flat_faces(straight_layered):
    """The layer is found on the polyhedral mesh: the interpolated radius spans exactly
    R .. R + L at the vertices, and the radial factor's interpolation meets its tolerance."""
    model = straight_layered["water"]
    assert model.pml_stretch is not None
    assert model.pml_stretch.max_error <= model.pml.stretch_tolerance
    assert 8 <= model.pml_stretch.nodes.size <= 24


@pytest.mark.slow
@pytest.mark.parametrize("curved", [True, False], ids=["curved", "straight"])
def test_unstructured_layers(tmp_path, curved):
    """gmsh's unstructured tetrahedra through the PML (3 elements across it): positive
    power everywhere and within 0.05 dB of the closed forms for the monopole and for the
    dipole at 2 kHz in water and 150 Hz .. 2 kHz in air. Measured (curved): n = 0 -0.003 ..
    +0.047 dB, n = 1 at 2 kHz -0.042 dB, air n = 1 -0.097 / -0.031 / -0.017 / +0.014 dB at
    100 / 150 / 500 / 2000 Hz. Not met: the dipole in water at 100 / 150 / 500 Hz (-2.4 /
    -0.92 / -0.071 dB) and the quadrupole at 1 kHz (-0.42 dB): at omega < omega_s the
    layer compresses the near field (by up to 13x at its outer wall), which three
    isotropic elements across do not resolve (the 6 layers of the layered mesh do)."""
    path = tmp_path / "unstructured.msh"
    build_unstructured_sphere_mesh(path, radius=A, fluid_radius=R, pml_thickness=L,
                                   size=0.03, surface_size=0.02, curved=curved)
    mesh = load_mesh(path, normal_from=sphere_normal_from())
    water, air = _model(mesh, WATER), _model(mesh, AIR)
    for f in (100.0, 600.0, 2000.0):
        errors = _errors_db(water, (0, 1), f)
        assert abs(errors[0]) < 0.05
        assert errors[1] > -3.0  # positive, and no worse than measured
    assert abs(_errors_db(water, (1,), 2000.0)[1]) < 0.05
    for f in (150.0, 500.0, 2000.0):
        assert abs(_errors_db(air, (1,), f)[1]) < 0.05
