"""Benchmark: P1 against P2 pressure elements for Helmholtz + PML, accuracy per cost.

The radiating-sphere set-up of ``tests/test_acoustics_sphere.py``: sphere ``a = 0.1 m`` in
water, fluid to ``R = 0.2 m``, a PML ``L = 0.1 m`` (6 sub-layers of constant sigma,
absorption 4 nepers, frequency shift ``2 c / R``) with the Bayliss-Turkel termination on
its outer wall; the layered quadratic mesh of :func:`geometry.spheres.build_sphere_mesh`.
For the pulsating (``n = 0``) and the oscillating rigid (dipole, ``n = 1``) sphere it
solves with ``AcousticModel(..., element_order=1)`` and ``element_order=2`` on a few mesh
sizes at 100, 500 and 2000 Hz and prints, per run: element order, unknowns, nnz of the
factorised matrix, factor time (the first frequency's factorisation; the others are alike)
and the radiated-power error ``10 log10(W_fe / W_exact)`` in dB against the closed forms
of ``tests/exact/spheres.py``.

    python benchmarks/bench_fluid_element_order.py           # default sizes, < 3 min
    python benchmarks/bench_fluid_element_order.py --quick   # one size per order
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from exact.spheres import radiating_sphere_power  # noqa: E402
from geometry import names  # noqa: E402
from geometry.spheres import FLUID_INNER, build_sphere_mesh, sphere_normal_from  # noqa: E402
from vibroacoustic.materials import WATER  # noqa: E402
from vibroacoustic.mesh.loader import load_mesh  # noqa: E402
from vibroacoustic.physics.acoustics import PMLProfile  # noqa: E402
from vibroacoustic.post import prescribed_velocity_power  # noqa: E402
from vibroacoustic.solve.direct import factorize  # noqa: E402
from vibroacoustic.system import AcousticModel  # noqa: E402

A, R, L = 0.1, 0.2, 0.1
FLUID = [names.FLUID, FLUID_INNER]
FREQUENCIES_HZ = (100.0, 500.0, 2000.0)

#: (label, surface_size, fluid_layers, pml_layers) per element order. P1 meshes are the
#: P2 ones and finer, so that unknown counts overlap.
MESHES = {
    2: [("coarse", 0.5, 3, 6), ("test", 0.4, 4, 6), ("fine", 0.3, 5, 6)],
    1: [("test", 0.4, 4, 6), ("fine", 0.25, 7, 6), ("finer", 0.16, 10, 12)],
}
QUICK = {2: [MESHES[2][1]], 1: [MESHES[1][1]]}


def _z_velocity(x, n):
    return n[2]


def sphere_mesh(path: Path, surface_size: float, fluid_layers: int, pml_layers: int):
    build_sphere_mesh(path, radius=A, fluid_radius=R, surface_size=surface_size,
                      fluid_layers=fluid_layers, pml_thickness=L, pml_layers=pml_layers)
    return load_mesh(path, normal_from=sphere_normal_from())


def water_pml_model(mesh, element_order: int) -> AcousticModel:
    prof = PMLProfile(R, L, WATER.sound_speed, absorption=4.0, sublayers=6,
                      frequency_shift=2 * WATER.sound_speed / R)
    return AcousticModel(mesh, WATER, FLUID, pml_subdomains=[names.PML], pml=prof,
                         pml_outer=names.PML_OUTER, element_order=element_order)


def power_error_db(model: AcousticModel, n: int, frequency_hz: float):
    """``(error dB, nnz, factor time s)`` of the radiated power for mode ``n``."""
    vn = 1.0 if n == 0 else _z_velocity
    omega = 2 * np.pi * frequency_hz
    d = model.dofs
    a = model.operator()(omega)[d][:, d].tocsr()
    load = model.normal_velocity_load(names.WET_SURFACE, vn)
    start = time.perf_counter()
    lu = factorize(a)
    t_factor = time.perf_counter() - start
    x = np.zeros(model.n_dofs, dtype=complex)
    x[d] = lu.solve(load(omega)[d])
    w_fe = prescribed_velocity_power(model, x, names.WET_SURFACE, vn)
    w_ex = radiating_sphere_power(n=n, radius=A, omega=omega, density=WATER.density,
                                  sound_speed=WATER.sound_speed)
    err = 10 * np.log10(w_fe / w_ex) if w_fe > 0 else np.inf
    return err, a.nnz, t_factor


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="one mesh size per order")
    args = parser.parse_args()
    meshes = QUICK if args.quick else MESHES
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for order in (1, 2):
            for label, size, layers, pml_layers in meshes[order]:
                mesh = sphere_mesh(Path(tmp) / f"p{order}_{label}.msh", size, layers,
                                   pml_layers)
                model = water_pml_model(mesh, order)
                h = model.max_element_size()
                for f in FREQUENCIES_HZ:
                    for n in (0, 1):
                        err, nnz, tf = power_error_db(model, n, f)
                        rows.append((order, label, h, model.dofs.size, nnz, tf, f, n, err))
                        print(f"  P{order} {label:6s} f={f:6.0f} n={n}: {err:+.4f} dB "
                              f"({model.dofs.size} unknowns, factor {tf:.2f} s)",
                              file=sys.stderr, flush=True)
    print()
    print(f"{'order':>5} {'mesh':>6} {'h_max m':>8} {'unknowns':>9} {'nnz':>10} "
          f"{'factor s':>9} {'f Hz':>6} {'mode':>7} {'err dB':>9} {'|err| dB':>9}")
    for order, label, h, ndof, nnz, tf, f, n, err in sorted(
            rows, key=lambda r: (r[7], r[6], r[3], r[0])):
        mode = "pulsate" if n == 0 else "dipole"
        print(f"{'P' + str(order):>5} {label:>6} {h:8.4f} {ndof:9d} {nnz:10d} {tf:9.3f} "
              f"{f:6.0f} {mode:>7} {err:+9.4f} {abs(err):9.4f}")


if __name__ == "__main__":
    main()
