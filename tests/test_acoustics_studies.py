"""Studies behind the tolerances (marked slow): convergence rates, the absorbing boundary
against the PML as a function of the domain radius, and the PML against its thickness,
absorption, sub-layer count and frequency shift. Run with ``-m slow -s`` to see the tables.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from exact.spheres import radiating_sphere_pressure
from geometry import names
from geometry.spheres import ABSORBING_BOUNDARY, FLUID_INNER, build_sphere_mesh, sphere_normal_from
from test_acoustics_sphere import A, power_error_db, solve
from vibroacoustic.materials import WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile
from vibroacoustic.system import AcousticModel

pytestmark = pytest.mark.slow
FLUID = [names.FLUID, FLUID_INNER]
FREQS = (100.0, 200.0, 500.0, 1000.0, 2000.0)


def _mesh(tmp, fluid_radius, fluid_layers, surface_size=0.4, pml_thickness=0.0,
          pml_layers=6):
    path = tmp / f"m{fluid_radius}_{fluid_layers}_{surface_size}_{pml_thickness}_{pml_layers}.msh"
    build_sphere_mesh(path, radius=A, fluid_radius=fluid_radius, surface_size=surface_size,
                      fluid_layers=fluid_layers, pml_thickness=pml_thickness,
                      pml_layers=pml_layers)
    return load_mesh(path, normal_from=sphere_normal_from())


def _pml(mesh, fluid_radius, thickness, layers, absorption=4.0, shift=None, sublayers=None):
    shift = 2 * WATER.sound_speed / fluid_radius if shift is None else shift
    prof = PMLProfile(fluid_radius, thickness, WATER.sound_speed, absorption=absorption,
                      sublayers=sublayers or layers, frequency_shift=shift)
    return AcousticModel(mesh, WATER, FLUID, pml_subdomains=[names.PML], pml=prof,
                         pml_outer=names.PML_OUTER)


def _surface_error(model, x, frequency_hz):
    """Relative L2 error of the monopole's pressure on the wet surface."""
    fb = model.facet_basis(names.WET_SURFACE)
    p = np.asarray(fb.interpolate(x))
    exact = radiating_sphere_pressure(A, 0.0, n=0, radius=A, omega=2 * np.pi * frequency_hz,
                                      density=WATER.density, sound_speed=WATER.sound_speed)
    return np.sqrt(np.sum(np.abs(p - exact) ** 2 * fb.dx) / np.sum(abs(exact) ** 2 * fb.dx))


def test_convergence_rate(tmp_path):
    """h-refinement (surface size and layers together, ratio 2) of the monopole with the
    exact BGT1 condition at R = 2a: only discretisation error, in the surface pressure.
    gmsh's surface triangulation does not halve exactly, so the mesh size is measured as
    h = N^(-1/3) (N unknowns: 1990, 5778, 27914). Measured L2 errors 1.7e-3, 4.0e-4, 7.5e-5
    (500 Hz): fitted slope 3.5 (local 4.1 then 3.2; 3.5 at 2 kHz too), the h^3 of P2 in
    L2; asserted within 3 +- 0.8 (the coarse mesh is pre-asymptotic)."""
    rows = []
    for size, layers in ((0.8, 2), (0.4, 4), (0.2, 8)):
        mesh = _mesh(tmp_path, 0.2, layers, size)
        model = AcousticModel(mesh, WATER, FLUID, absorbing_boundary=ABSORBING_BOUNDARY,
                              abc_order=1)
        err = []
        for f in (500.0, 2000.0):
            x = solve(model, model.normal_velocity_load(names.WET_SURFACE, 1.0), f)
            err.append(_surface_error(model, x, f))
        rows.append((size, model.dofs.size, *err))
    print("\nsize  dofs  L2(500 Hz)  L2(2000 Hz)")
    for r in rows:
        print("%.2f %6d  %.3e  %.3e" % r)
    h = np.array([r[1] for r in rows], dtype=float) ** (-1.0 / 3.0)
    for col in (2, 3):
        e = np.array([r[col] for r in rows])
        slope = np.polyfit(np.log(h), np.log(e), 1)[0]
        print("slope", slope)
        assert slope == pytest.approx(3.0, abs=0.8)


def test_dipole_power_convergence_with_pml(tmp_path):
    """Dipole power error with the PML under refinement (fluid layers and PML layers
    together). Measured (dB, 100/200/500/1000/2000 Hz): 9.6 k unknowns -1.80 -0.39 -0.06
    -0.01 -0.01; 13.5 k -0.35 -0.09 -0.01 -0.003 -0.004; 23.6 k -0.07 -0.02 -0.003 -0.001
    -0.002 (a factor 5 per refinement step at 100 Hz). Asserts the finest within 0.1 dB
    at every frequency: the issue's target, met by this mesh."""
    print("\nsize fluid pml dofs " + " ".join("%7g" % f for f in FREQS))
    last = None
    for size, layers, pml_layers in ((0.6, 3, 4), (0.4, 4, 6), (0.3, 6, 9)):
        mesh = _mesh(tmp_path, 0.2, layers, size, 0.1, pml_layers)
        model = _pml(mesh, 0.2, 0.1, pml_layers)
        errs = [power_error_db(model, 1, WATER, f)[0] for f in FREQS]
        print("%.2f %d %d %6d " % (size, layers, pml_layers, model.dofs.size)
              + " ".join("%7.3f" % e for e in errs))
        last = errs
    assert max(abs(e) for e in last) < 0.1


def test_abc_against_pml_versus_domain_radius(tmp_path):
    """Dipole power error (dB) for BGT1, BGT2 and the PML (L = 0.1 m, 6 layers) as the
    fluid radius R grows, fluid layers ~0.025 m. BGT1 improves like (kR)^-2 but stays off
    by dB at low frequency; BGT2 and the PML are at discretisation level."""
    print("\nR/a  method  dofs  time_s " + " ".join("%7g" % f for f in FREQS))
    results = {}
    for big_r in (0.15, 0.2, 0.3, 0.4):
        layers = max(2, round((big_r - A) / 0.025))
        abc_mesh = _mesh(tmp_path, big_r, layers)
        pml_mesh = _mesh(tmp_path, big_r, layers, pml_thickness=0.1)
        for label, build in (
                ("BGT1", lambda: AcousticModel(abc_mesh, WATER, FLUID,
                                               absorbing_boundary=ABSORBING_BOUNDARY,
                                               abc_order=1)),
                ("BGT2", lambda: AcousticModel(abc_mesh, WATER, FLUID,
                                               absorbing_boundary=ABSORBING_BOUNDARY,
                                               abc_order=2)),
                ("PML", lambda: _pml(pml_mesh, big_r, 0.1, 6))):
            start = time.perf_counter()
            model = build()
            errs = [power_error_db(model, 1, WATER, f)[0] for f in FREQS]
            elapsed = time.perf_counter() - start
            results[(big_r, label)] = errs
            print("%.1f  %s  %6d  %5.1f " % (big_r / A, label, model.dofs.size, elapsed)
                  + " ".join("%7.3f" % e for e in errs))
    assert results[(0.4, "BGT1")][0] > 1.0  # still wrong at 100 Hz at R = 4a
    assert results[(0.4, "BGT1")][0] < results[(0.15, "BGT1")][0]
    assert max(abs(e) for e in results[(0.2, "BGT2")]) < 0.1


def test_pml_thickness_absorption_sublayers_and_shift(tmp_path):
    """Dipole and monopole power error (dB) at R = 2a against the PML's thickness L,
    absorption, the number of constant-sigma sub-layers (the price of the affine split:
    sub-layers of 2 or 3 element layers against one per element layer) and the
    frequency shift."""
    print("\nL  layers  absorption  sublayers  shift  n  " + " ".join("%7g" % f for f in FREQS))
    cases = [(0.05, 3, 4.0, 3, None), (0.1, 6, 4.0, 6, None), (0.2, 12, 4.0, 12, None),
             (0.1, 6, 1.0, 6, None), (0.1, 6, 2.0, 6, None), (0.1, 6, 8.0, 6, None),
             (0.1, 6, 4.0, 3, None), (0.1, 6, 4.0, 2, None), (0.1, 6, 4.0, 1, None),
             (0.1, 6, 4.0, 6, 0.0), (0.1, 6, 4.0, 6, 3000.0)]
    meshes = {}
    table = {}
    for thickness, layers, absorption, sub, shift in cases:
        key = (thickness, layers)
        if key not in meshes:
            meshes[key] = _mesh(tmp_path, 0.2, 4, pml_thickness=thickness, pml_layers=layers)
        model = _pml(meshes[key], 0.2, thickness, layers, absorption, shift, sub)
        for n in (0, 1):
            errs = [power_error_db(model, n, WATER, f)[0] for f in FREQS]
            table[(thickness, absorption, sub, shift, n)] = errs
            print("%.2f  %2d  %4.1f  %2d  %7s  %d  " % (thickness, layers, absorption, sub,
                                                       shift, n)
                  + " ".join("%7.3f" % e for e in errs))
    assert max(abs(e) for e in table[(0.1, 4.0, 6, None, 0)]) < 0.05
