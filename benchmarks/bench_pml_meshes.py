"""The PML's deviation from the closed forms per mesh kind, medium, mode and frequency.

Reproduces the table of ``docs/pml.md``: a rigid sphere ``a = 0.1 m`` radiating the
outgoing modes ``h_n(kr) P_n(cos theta)`` (``n = 0, 1, 2``) into water and air, fluid to
``R = 0.2 m``, PML ``L = 0.1 m`` (absorption 4 nepers, frequency shift ``2 c / R``), on

* ``layered-curved``: :func:`geometry.spheres.build_sphere_mesh` (13.5 k P2 unknowns);
* ``layered-straight-pml``: the same with the PML elements straight-sided;
* ``unstructured-curved``, ``unstructured-straight-pml`` and ``unstructured-straight``:
  :func:`geometry.spheres.build_unstructured_sphere_mesh` (edge ``--size``, default
  0.03 m, 0.02 m on the sphere, 35.7 k unknowns), boundary faces curved, the PML's
  elements straight-sided, or every element straight-sided (the radiating sphere
  faceted too);
* ``box-0.04``, ``box-0.03`` and ``box-0.04-L0.2`` (air only): the sphere in the cube
  ``|x_i| <= R`` with a Cartesian PML ``L`` (or 0.2 m) thick (:class:`~vibroacoustic.physics.box_pml.BoxPMLProfile`, no
  frequency shift, plane-wave outer walls), :func:`geometry.spheres.build_sphere_in_box_mesh`
  with edges of 0.04 or 0.03 m (0.02 m on the sphere), straight-sided and unstructured; at
  100, 150, 200, 300, 500, 1000 and 2000 Hz.

Prints one line per mesh, medium, mode and frequency, each a deviation from the closed
form in dB:

* ``out``: the radiated (outgoing-wave) power on the fluid/PML interface sphere
  (:class:`~vibroacoustic.post.OutgoingWavePower`; spherical layers only);
* ``wet``: the wet-surface power ``1/2 Re oint p conj(v_n) dS`` (``neg.``: negative);
* ``p``: the wet-surface pressure's rms level, ``10 log10(oint |p|^2 / oint |p_exact|^2)``;

and the relative L2 error of the nodal pressures in the physical fluid. Usage::

    python3 benchmarks/bench_pml_meshes.py [--kinds layered-curved layered-straight-pml]
                                           [--size 0.03]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from exact.spheres import radiating_sphere_power, radiating_sphere_pressure  # noqa: E402
from geometry import names  # noqa: E402
from geometry.spheres import (  # noqa: E402
    FLUID_INNER,
    build_sphere_in_box_mesh,
    build_sphere_mesh,
    build_unstructured_sphere_mesh,
    sphere_normal_from,
)
from meshes import straighten  # noqa: E402
from test_pml_meshes import _surface_pressure_db, _velocity  # noqa: E402
from vibroacoustic.materials import AIR, WATER  # noqa: E402
from vibroacoustic.mesh.loader import load_mesh  # noqa: E402
from vibroacoustic.physics.acoustics import PMLProfile  # noqa: E402
from vibroacoustic.physics.box_pml import BoxPMLProfile  # noqa: E402
from vibroacoustic.post import OutgoingWavePower, prescribed_velocity_power  # noqa: E402
from vibroacoustic.solve.direct import factorize  # noqa: E402
from vibroacoustic.system import AcousticModel  # noqa: E402

A, R, L = 0.1, 0.2, 0.1
KINDS = ("layered-curved", "layered-straight-pml", "unstructured-curved",
         "unstructured-straight-pml", "unstructured-straight", "box-0.04", "box-0.03",
         "box-0.04-L0.2")
#: (mode n, frequencies in Hz)
CASES = ((0, (100.0, 600.0, 2000.0)), (1, (100.0, 150.0, 500.0, 2000.0)),
         (2, (1000.0, 2000.0)))
BOX_CASES = tuple((n, (100.0, 150.0, 200.0, 300.0, 500.0, 1000.0, 2000.0)) for n in (0, 1, 2))


def mesh_of(kind: str, folder: Path, size: float = 0.03):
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
                                   size=size, surface_size=min(0.02, size),
                                   curved=kind != "unstructured-straight")
    mesh = load_mesh(path, normal_from=sphere_normal_from())
    return straighten(mesh, [names.PML]) if kind == "unstructured-straight-pml" else mesh


def box_layer(kind: str) -> float:
    """The box layer's thickness of a ``box-...`` kind, m."""
    return 0.2 if kind.endswith("-L0.2") else L


def fluid_l2_error(model, p, n: int, omega: float) -> float:
    """Relative L2 error of the nodal pressures at ``r <= R`` (the physical fluid)."""
    x = model.basis.doflocs
    r = np.linalg.norm(x, axis=0)
    nodes = model.dofs[r[model.dofs] <= R * (1 + 1e-3)]
    theta = np.arccos(np.clip(x[2, nodes] / r[nodes], -1.0, 1.0))
    exact = radiating_sphere_pressure(r[nodes], theta, n=n, radius=A, omega=omega,
                                      density=model.fluid.density,
                                      sound_speed=model.fluid.sound_speed)
    return float(np.linalg.norm(p[nodes] - exact) / np.linalg.norm(exact))


def errors_db(mesh, fluid, box: float | None = None) -> list[str]:
    """``box``: the thickness of a box layer (None: the spherical one)."""
    fluids = [g for g in (names.FLUID, FLUID_INNER) if g in mesh.subdomains]
    prof: PMLProfile | BoxPMLProfile = (
        BoxPMLProfile((-R,) * 3, (R,) * 3, box, fluid.sound_speed, lowest_frequency_hz=50.0)
        if box is not None else PMLProfile(R, L, fluid.sound_speed, absorption=4.0,
                               frequency_shift=2 * fluid.sound_speed / R))
    model = AcousticModel(mesh, fluid, fluids, pml_subdomains=[names.PML], pml=prof,
                          pml_outer=names.PML_OUTER)
    outgoing = (None if box is not None
                else OutgoingWavePower(model, names.FLUID_PML_INTERFACE, degree=10))
    d = model.dofs
    out = [f"{d.size} unknowns, {model.pml_stretch.nodes.size} nodes"]
    for f in sorted({f for _, freqs in (CASES if box is None else BOX_CASES) for f in freqs}):
        omega = 2 * np.pi * f
        lu = factorize(model.operator()(omega)[d][:, d])
        for n, freqs in CASES if box is None else BOX_CASES:
            if f not in freqs:
                continue
            vn = _velocity(n)
            p = np.zeros(model.n_dofs, dtype=complex)
            p[d] = lu.solve(model.normal_velocity_load(names.WET_SURFACE, vn)(omega)[d])
            exact = radiating_sphere_power(n=n, radius=A, omega=omega, density=fluid.density,
                                           sound_speed=fluid.sound_speed)
            w = prescribed_velocity_power(model, p, names.WET_SURFACE, vn)
            wet = f"{10 * np.log10(w / exact):+.3f}" if w > 0 else "neg."
            out_db = ("-" if outgoing is None
                      else f"{10 * np.log10(outgoing.power(p, omega) / exact):+.3f}")
            out.append(f"  n={n} {f:6g} Hz: out {out_db} wet {wet} "
                       f"p {_surface_pressure_db(model, p, n, omega):+.3f} "
                       f"L2 {fluid_l2_error(model, p, n, omega):.1e}")
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    parser.add_argument("--size", type=float, default=0.03,
                        help="element edge of the unstructured meshes, m (default 0.03)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.kinds:
            mesh = mesh_of(kind, Path(tmp), args.size)
            box = box_layer(kind) if kind.startswith("box") else None
            for fluid in (WATER, AIR) if box is None else (AIR,):
                start = time.perf_counter()
                head, *rows = errors_db(mesh, fluid, box)
                print(f"{kind} {fluid.name}: {head} ({time.perf_counter() - start:.0f} s)")
                print("\n".join(rows), flush=True)


if __name__ == "__main__":
    main()
