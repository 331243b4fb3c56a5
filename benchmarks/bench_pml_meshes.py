"""The PML's deviation from the closed forms per mesh kind, medium, mode and frequency.

Reproduces the table of ``docs/pml.md``: a rigid sphere ``a = 0.1 m`` radiating the
outgoing modes ``h_n(kr) P_n(cos theta)`` (``n = 0, 1, 2``) into water and air, fluid to
``R = 0.2 m``, PML ``L = 0.1 m`` (absorption 4 nepers, frequency shift ``2 c / R``), on

* ``layered-curved``: :func:`geometry.spheres.build_sphere_mesh` (13.5 k P2 unknowns);
* ``layered-straight-pml``: the same with the PML elements straight-sided;
* ``unstructured-curved`` and ``unstructured-straight``:
  :func:`geometry.spheres.build_unstructured_sphere_mesh` (edge 0.03 m, 0.02 m on the
  sphere, 35.7 k unknowns), boundary faces curved or every element straight-sided;
* ``box-0.04``, ``box-0.03`` and ``box-0.04-L0.2`` (air only): the sphere in the cube
  ``|x_i| <= R`` with a Cartesian PML ``L`` (or 0.2 m) thick (:class:`~vibroacoustic.physics.box_pml.BoxPMLProfile`, no
  frequency shift, plane-wave outer walls), :func:`geometry.spheres.build_sphere_in_box_mesh`
  with edges of 0.04 or 0.03 m (0.02 m on the sphere), straight-sided and unstructured; at
  100, 150, 200, 300, 500, 1000 and 2000 Hz.

Prints one line per mesh and medium: ``n@f:error_dB`` (the wet-surface power against the
exact one). Usage::

    python3 benchmarks/bench_pml_meshes.py [--kinds layered-curved layered-straight-pml]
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
from geometry.spheres import (  # noqa: E402
    FLUID_INNER,
    build_sphere_in_box_mesh,
    build_sphere_mesh,
    build_unstructured_sphere_mesh,
    sphere_normal_from,
)
from meshes import straighten  # noqa: E402
from test_pml_meshes import _velocity  # noqa: E402
from vibroacoustic.materials import AIR, WATER  # noqa: E402
from vibroacoustic.mesh.loader import load_mesh  # noqa: E402
from vibroacoustic.physics.acoustics import PMLProfile  # noqa: E402
from vibroacoustic.physics.box_pml import BoxPMLProfile  # noqa: E402
from vibroacoustic.post import prescribed_velocity_power  # noqa: E402
from vibroacoustic.solve.direct import factorize  # noqa: E402
from vibroacoustic.system import AcousticModel  # noqa: E402

A, R, L = 0.1, 0.2, 0.1
KINDS = ("layered-curved", "layered-straight-pml", "unstructured-curved",
         "unstructured-straight", "box-0.04", "box-0.03", "box-0.04-L0.2")
#: (mode n, frequencies in Hz)
CASES = ((0, (100.0, 600.0, 2000.0)), (1, (100.0, 150.0, 500.0, 2000.0)),
         (2, (1000.0, 2000.0)))
BOX_CASES = tuple((n, (100.0, 150.0, 200.0, 300.0, 500.0, 1000.0, 2000.0)) for n in (0, 1, 2))


def mesh_of(kind: str, folder: Path):
    path = folder / f"{kind}.msh"
    if kind.startswith("box"):
        build_sphere_in_box_mesh(path, radius=A, clearance=R - A, pml_thickness=box_layer(kind),
                                 size=float(kind.split("-")[1]), surface_size=0.02)
        return load_mesh(path, normal_from=sphere_normal_from())
    if kind.startswith("layered"):
        build_sphere_mesh(path, radius=A, fluid_radius=R, surface_size=0.4, fluid_layers=4,
                          pml_thickness=L, pml_layers=6)
        mesh = load_mesh(path, normal_from=sphere_normal_from())
        return straighten(mesh, [names.PML]) if kind == "layered-straight-pml" else mesh
    build_unstructured_sphere_mesh(path, radius=A, fluid_radius=R, pml_thickness=L,
                                   size=0.03, surface_size=0.02,
                                   curved=kind == "unstructured-curved")
    return load_mesh(path, normal_from=sphere_normal_from())


def box_layer(kind: str) -> float:
    """The box layer's thickness of a ``box-...`` kind, m."""
    return 0.2 if kind.endswith("-L0.2") else L


def errors_db(mesh, fluid, box: float | None = None) -> list[str]:
    """``box``: the thickness of a box layer (None: the spherical one)."""
    fluids = [g for g in (names.FLUID, FLUID_INNER) if g in mesh.subdomains]
    prof: PMLProfile | BoxPMLProfile = (
        BoxPMLProfile((-R,) * 3, (R,) * 3, box, fluid.sound_speed, lowest_frequency_hz=50.0)
        if box is not None else PMLProfile(R, L, fluid.sound_speed, absorption=4.0,
                               frequency_shift=2 * fluid.sound_speed / R))
    model = AcousticModel(mesh, fluid, fluids, pml_subdomains=[names.PML], pml=prof,
                          pml_outer=names.PML_OUTER)
    d = model.dofs
    out = []
    for n, freqs in CASES if box is None else BOX_CASES:
        vn = _velocity(n)
        for f in freqs:
            omega = 2 * np.pi * f
            p = np.zeros(model.n_dofs, dtype=complex)
            load = model.normal_velocity_load(names.WET_SURFACE, vn)(omega)
            p[d] = factorize(model.operator()(omega)[d][:, d]).solve(load[d])
            w = prescribed_velocity_power(model, p, names.WET_SURFACE, vn)
            exact = radiating_sphere_power(n=n, radius=A, omega=omega, density=fluid.density,
                                           sound_speed=fluid.sound_speed)
            out.append(f"n{n}@{f:g}:" + (f"{10 * np.log10(w / exact):+.3f}" if w > 0
                                         else "negative"))
    return [f"{d.size} unknowns, {model.pml_stretch.nodes.size} nodes"] + out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.kinds:
            mesh = mesh_of(kind, Path(tmp))
            box = box_layer(kind) if kind.startswith("box") else None
            for fluid in (WATER, AIR) if box is None else (AIR,):
                start = time.perf_counter()
                row = errors_db(mesh, fluid, box)
                print(f"{kind:22s} {fluid.name:6s} " + " ".join(row)
                      + f"  ({time.perf_counter() - start:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
