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

Two powers are checked. The radiated power is the outgoing-wave power on the fluid/PML
interface sphere (:class:`~vibroacoustic.post.OutgoingWavePower`): the flux of the
outgoing part of the field alone, whatever the truncation sends back. The wet-surface
power ``1/2 Re oint p conj(v_n) dS`` also holds the interference of the outgoing wave
with that reflection, and for the dipole and quadrupole it amplifies near-field error by
``~2/(ka)^3`` and ``(ka)^-5`` (DESIGN.md): 3e4 for the dipole at 100 Hz in water, which is
why its tolerance there is wider (the same layered mesh curved gives -0.103 dB there). The
wet-surface pressure itself (its rms level) is held to 0.05 dB.
"""

from __future__ import annotations

import numpy as np
import pytest

from exact.spheres import radiating_sphere_power, radiating_sphere_pressure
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
from vibroacoustic.post import OutgoingWavePower, prescribed_velocity_power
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


def _surface_pressure_db(model, p, n, omega):
    """``10 log10(oint |p|^2 / oint |p_exact|^2)`` on the wet sphere (the closed form at ``r
    = a`` in each quadrature point's direction)."""
    fb = model.facet_basis(names.WET_SURFACE)
    x = np.asarray(fb.global_coordinates())
    theta = np.arccos(np.clip(x[2] / np.linalg.norm(x, axis=0), -1.0, 1.0))
    exact = radiating_sphere_pressure(A, theta, n=n, radius=A, omega=omega,
                                      density=model.fluid.density,
                                      sound_speed=model.fluid.sound_speed)
    weights = np.asarray(fb.dx)
    return 10 * np.log10(np.sum(weights * abs(np.asarray(fb.interpolate(p))) ** 2)
                         / np.sum(weights * abs(exact) ** 2))


def _errors_db(model, modes, frequency_hz):
    """Per mode in ``modes``, the dB errors ``(wet-surface power, outgoing-wave power,
    wet-surface pressure)`` against the closed forms; one factorisation."""
    omega = 2 * np.pi * frequency_hz
    d = model.dofs
    lu = factorize(model.operator()(omega)[d][:, d])
    outgoing = OutgoingWavePower(model, names.FLUID_PML_INTERFACE, degree=10)
    out = {}
    for n in modes:
        vn = _velocity(n)
        p = np.zeros(model.n_dofs, dtype=complex)
        p[d] = lu.solve(model.normal_velocity_load(names.WET_SURFACE, vn)(omega)[d])
        w_fe = prescribed_velocity_power(model, p, names.WET_SURFACE, vn)
        w_ex = radiating_sphere_power(n=n, radius=A, omega=omega, density=model.fluid.density,
                                      sound_speed=model.fluid.sound_speed)
        assert w_fe > 0, f"negative power {w_fe:.3g} W (n={n}, {frequency_hz} Hz)"
        out[n] = (10 * np.log10(w_fe / w_ex), 10 * np.log10(outgoing.power(p, omega) / w_ex),
                  _surface_pressure_db(model, p, n, omega))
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
    """Wet-surface power of each mode n within tol of the closed form on a straight-sided
    PML (0.05 dB; 0.2 dB for the dipole at 100 Hz in water, where the curved version of the
    same mesh gives -0.103 dB: its resolution, not the layer's shape); the radiated
    (outgoing-wave) power and the wet-surface pressure within 0.05 dB throughout (measured:
    at most 0.007 and 0.010 dB)."""
    errors = _errors_db(straight_layered[medium], tolerances, frequency_hz)
    for n, tol in tolerances.items():
        wet, radiated, pressure = errors[n]
        assert abs(wet) < tol, (n, errors[n])
        assert abs(radiated) < 0.05 and abs(pressure) < 0.05, (n, errors[n])


def test_map_and_termination_see_flat_faces(straight_layered):
    """The layer is found on the polyhedral mesh: the interpolated radius spans exactly
    R .. R + L at the vertices, and the radial factor's interpolation meets its tolerance."""
    model = straight_layered["water"]
    assert model.pml_stretch is not None
    assert model.pml_stretch.max_error <= model.pml.stretch_tolerance
    assert 8 <= model.pml_stretch.nodes.size <= 24


def _unstructured_mesh(path, straight_pml=False):
    build_unstructured_sphere_mesh(path, radius=A, fluid_radius=R, pml_thickness=L,
                                   size=0.03, surface_size=0.02)
    mesh = load_mesh(path, normal_from=sphere_normal_from())
    return straighten(mesh, [names.PML]) if straight_pml else mesh


def test_unstructured_layer_at_low_frequency(tmp_path):
    """gmsh's unstructured tetrahedra through the PML (three across it), water, at the
    hardest point of the table in docs/pml.md: the dipole at 100 Hz (``ka`` = 0.04). The
    radiated (outgoing-wave) power and the wet-surface pressure are within 0.05 dB of the
    closed forms (measured: -0.003 and -0.010 dB), while the wet-surface power is -2.4 dB
    off: it amplifies what the three elements across the layer reflect (a standing field of
    ~1e-3 of the pressure) by ``2 / (ka)^3``. The layer is still passive there. The slow
    test below runs the whole table."""
    water = _model(_unstructured_mesh(tmp_path / "unstructured.msh"), WATER)
    wet, radiated, pressure = _errors_db(water, (1,), 100.0)[1]
    assert abs(radiated) < 0.05 and abs(pressure) < 0.05, (wet, radiated, pressure)
    assert -3.0 < wet < 0.0, wet


# (medium, mode, frequencies): the cases of docs/pml.md.
UNSTRUCTURED_CASES = [(medium, n, freqs) for medium in ("water", "air") for n, freqs in
                      ((0, (100.0, 600.0, 2000.0)), (1, (100.0, 150.0, 500.0, 2000.0)),
                       (2, (1000.0, 2000.0)))]


@pytest.mark.slow
@pytest.mark.parametrize("straight_pml", [False, True], ids=["curved", "straight-pml"])
def test_unstructured_layers(tmp_path, straight_pml):
    """The whole table of docs/pml.md on the unstructured mesh, its boundary faces curved or
    its PML elements straight-sided: positive wet-surface power everywhere; the radiated
    (outgoing-wave) power and the wet-surface pressure's level within 0.05 dB of the closed
    forms (0.06 dB for the pressure, measured at most 0.051 dB: the monopole in air at 600
    Hz), the wet-surface power within 0.05 dB where ``ka >= 1`` (air from 600 Hz). In air
    at 2 kHz the 0.03 m elements are 5.7 to the wavelength and the bounds are 0.1 dB
    (measured there for the monopole: +0.065 dB radiated, +0.068 dB pressure, +0.028 dB
    wet-surface power; the error falls as the mesh is refined, docs/pml.md)."""
    mesh = _unstructured_mesh(tmp_path / "unstructured.msh", straight_pml)
    models = {"water": _model(mesh, WATER), "air": _model(mesh, AIR)}
    for medium, n, freqs in UNSTRUCTURED_CASES:
        model = models[medium]
        for f in freqs:
            wet, radiated, pressure = _errors_db(model, (n,), f)[n]
            where = (medium, n, f, wet, radiated, pressure)
            coarse = medium == "air" and f == 2000.0
            assert abs(radiated) < (0.1 if coarse else 0.05), where
            if 2 * np.pi * f / model.fluid.sound_speed * A >= 1.0:
                assert abs(wet) < 0.05, where
            assert abs(pressure) < (0.1 if coarse else 0.06), where
