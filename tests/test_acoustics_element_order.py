"""P1 against P2 pressure elements (``AcousticModel(element_order=...)``) on the PML sphere.

The water/PML set-up of :mod:`test_acoustics_sphere` (sphere ``a = 0.1 m``, fluid to
``R = 0.2 m``, PML ``L = 0.1 m`` in 6 layers, absorption 4, Bayliss-Turkel termination).
Oscillating rigid sphere (dipole, ``n = 1``) at 500 Hz, radiated-power error
``10 log10(W_fe / W_exact)``, measured (SuperLU/MUMPS alike):

* P2 on the coarse mesh (surface 0.5 a, 3 fluid layers): 12 198 unknowns, -0.0155 dB;
* P1 on a finer mesh (surface 0.16 a, 10 fluid layers, 12 PML layers): 14 329 unknowns,
  -0.0769 dB.

P2 is five times more accurate with fewer unknowns (its matrix has ~1.6x the nonzeros:
338 706 against 209 411; factor times were alike, 0.65 s against 0.6 s). The full table
(pulsating and dipole, 100/500/2000 Hz, three sizes each) is
``benchmarks/bench_fluid_element_order.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from exact.spheres import radiating_sphere_power
from geometry import names
from geometry.spheres import FLUID_INNER, build_sphere_mesh, sphere_normal_from
from vibroacoustic.materials import WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile
from vibroacoustic.post import prescribed_velocity_power
from vibroacoustic.solve.direct import factorize
from vibroacoustic.system import AcousticModel

A, R, L = 0.1, 0.2, 0.1
FLUID = [names.FLUID, FLUID_INNER]


def _model(path, element_order, surface_size, fluid_layers, pml_layers):
    build_sphere_mesh(path, radius=A, fluid_radius=R, surface_size=surface_size,
                      fluid_layers=fluid_layers, pml_thickness=L, pml_layers=pml_layers)
    mesh = load_mesh(path, normal_from=sphere_normal_from())
    prof = PMLProfile(R, L, WATER.sound_speed, absorption=4.0, sublayers=6,
                      frequency_shift=2 * WATER.sound_speed / R)
    return AcousticModel(mesh, WATER, FLUID, pml_subdomains=[names.PML], pml=prof,
                         pml_outer=names.PML_OUTER, element_order=element_order)


def _dipole_power_error_db(model, frequency_hz):
    omega = 2 * np.pi * frequency_hz

    def vn(x, n):
        return n[2]

    d = model.dofs
    x = np.zeros(model.n_dofs, dtype=complex)
    load = model.normal_velocity_load(names.WET_SURFACE, vn)
    x[d] = factorize(model.operator()(omega)[d][:, d]).solve(load(omega)[d])
    w_fe = prescribed_velocity_power(model, x, names.WET_SURFACE, vn)
    w_ex = radiating_sphere_power(n=1, radius=A, omega=omega, density=WATER.density,
                                  sound_speed=WATER.sound_speed)
    assert w_fe > 0
    return 10 * np.log10(w_fe / w_ex)


def test_element_order_is_validated():
    with pytest.raises(ValueError, match="element_order=3"):
        AcousticModel(None, WATER, FLUID, element_order=3)


def test_p2_beats_p1_per_unknown_on_the_dipole_at_500_hz(tmp_path):
    p2 = _model(tmp_path / "p2.msh", 2, surface_size=0.5, fluid_layers=3, pml_layers=6)
    p1 = _model(tmp_path / "p1.msh", 1, surface_size=0.16, fluid_layers=10, pml_layers=12)
    assert p2.basis.elem.__class__.__name__ == "ElementTetP2"
    assert p1.basis.elem.__class__.__name__ == "ElementTetP1"
    assert p2.dofs.size <= p1.dofs.size  # 12 198 <= 14 329
    e2 = _dipole_power_error_db(p2, 500.0)  # -0.0155 dB
    e1 = _dipole_power_error_db(p1, 500.0)  # -0.0769 dB
    assert abs(e2) < 0.03
    assert 0.04 < abs(e1) < 0.15
    assert abs(e2) < abs(e1) / 3
