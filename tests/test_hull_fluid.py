"""Fluid and a PML around a user's hull (``geometry.hull_fluid.build_hull_fluid_mesh``).

Exact solution: a hollow hull that is a spherical aluminium shell (outer radius a = 0.1 m,
wall 0.01 m) in water under 1 Pa inside, the breathing sphere of Junger & Feit ch. 6-7
(:func:`exact.spheres.elastic_shell_response`), radiating
``W = 1/2 Re(z0) |omega u_a|^2 4 pi a^2``. The hull is made outside the project as a user
would (two trimesh icospheres, the inner one inverted: a pressure hull), straight-sided
(13 mm facets), the fluid and the PML sized by the ``reference`` preset, and solved from a
case file with ``[mesh.build]``, at 1000 Hz (100 Hz, measured -0.077 dB, is left out
for time). Measured: power -0.110 dB, surface acceleration 0.997 of the exact. The
tolerance, 0.2 dB and 1 %, is about twice that: the faceted sphere and the PML's two
element layers (0.1 m thick) set the error, which falls to -0.02 / -0.06 dB at 100 /
1000 Hz with 6.6 mm facets (measured, not run here: 141 k unknowns).

Also: the groups and volumes of a capsule hull in water (a hull of its own radius,
length and nose), and the bad inputs.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

from hull_cases import A, H, breathing_shell, hull_in_water  # noqa: E402
from geometry import FluidDomain, names  # noqa: E402
from geometry.hull_fluid import build_hull_fluid_mesh  # noqa: E402
from vibroacoustic.case import solve_case  # noqa: E402
from vibroacoustic.materials import WATER  # noqa: E402
from vibroacoustic.mesh import load_mesh, subdomain_volumes  # noqa: E402

CASE = """
[case]
name = "hollow_sphere"
[mesh]
file = "hollow.msh"
[mesh.build]               # the case meshes the hull, the water and the PML itself
hull = "hollow.stl"
mesh_size = 0.02
radius = 0.2
pml_thickness = 0.1
sizing = "reference"
remesh_surface = false     # the file's own 13 mm triangles
[frequencies]
values_hz = [1000.0]
""" + hull_in_water("hull_cavity")


def _hollow_sphere():
    outer = trimesh.creation.icosphere(subdivisions=3, radius=A)
    inner = trimesh.creation.icosphere(subdivisions=3, radius=A - H)
    inner.invert()  # normals into the cavity
    return trimesh.util.concatenate([outer, inner])


def test_a_hollow_sphere_hull_in_water_radiates_as_the_exact_shell(tmp_path):
    """Through one case file with ``[mesh.build]``: no mesh is made beforehand."""
    _hollow_sphere().export(tmp_path / "hollow.stl")
    case = tmp_path / "case.toml"
    case.write_text(CASE)
    result = solve_case(case)
    record = json.loads((tmp_path / "hollow.msh.build.json").read_text())
    assert record["sphere"]["radius"] == pytest.approx(0.2, rel=1e-9)
    assert record["sphere"]["centre"] == pytest.approx([0, 0, 0], abs=1e-9)
    for i, f in enumerate(result.freq_hz):
        power, accel = breathing_shell(f)
        assert abs(10 * np.log10(result.columns["sound_power_w"][i] / power)) < 0.2, f
        assert result.columns["wet_surface_accel_ms2"][i] / accel == pytest.approx(
            1.0, abs=0.01), f


def test_a_capsule_hull_gets_its_fluid_and_layer(tmp_path):
    """A hull of radius 0.095 m and length 1.09 m with hemispherical ends, remeshed by gmsh:
    every group is there, and each region's tetrahedra fill its volume (the builder checks
    that too; here it is measured again on the file)."""
    hull = trimesh.creation.capsule(height=0.9, radius=0.095, count=[32, 32])
    fluid = FluidDomain(WATER)
    path = build_hull_fluid_mesh(hull, tmp_path / "capsule.msh", mesh_size=0.03, fluid=fluid)
    mesh = load_mesh(path)
    assert set(mesh.subdomains) >= {names.HULL, names.FLUID, names.PML}
    assert set(mesh.boundaries) >= {names.WET_SURFACE, names.FLUID_PML_INTERFACE,
                                    names.PML_OUTER}
    _, radius = fluid.sphere(*(tuple(b) for b in hull.bounds))
    filled = subdomain_volumes(mesh)
    assert filled[names.HULL] == pytest.approx(hull.volume, rel=0.02)
    assert filled[names.FLUID] == pytest.approx(4 / 3 * math.pi * radius ** 3 - hull.volume,
                                                rel=0.05)
    outer = radius + fluid.pml_thickness
    assert filled[names.PML] == pytest.approx(4 / 3 * math.pi * (outer ** 3 - radius ** 3),
                                              rel=0.05)


@pytest.mark.parametrize("kwargs, match", [
    ({"fluid": FluidDomain(WATER, shape="box")}, "fluid.shape='box' is not allowed"),
    ({"fluid": "water"}, "fluid of type str is not allowed"),
    ({"fluid": FluidDomain(WATER, radius=0.05)}, "radius"),
    ({"fluid": FluidDomain(WATER), "mesh_size": 0.0}, "mesh_size=0.0 is not allowed"),
    ({"fluid": FluidDomain(WATER), "sizing": "huge"}, "huge"),
])
def test_bad_input_is_named(tmp_path, kwargs, match):
    options = {"mesh_size": 0.03, **kwargs}
    with pytest.raises(ValueError, match=match):
        build_hull_fluid_mesh(trimesh.creation.icosphere(subdivisions=2, radius=0.1),
                              tmp_path / "x.msh", **options)
    assert not (tmp_path / "x.msh").exists()
