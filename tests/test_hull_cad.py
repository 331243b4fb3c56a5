"""Hulls from CAD files (``geometry.hull_cad.build_cad_hull_mesh``).

The CAD files are made as a hull designer's tool writes them: with OpenCASCADE (through
gmsh, in millimetres, the STEP default), a capsule of radius 95 mm and 900 mm between the
centres of its hemispherical ends, a hull of another radius, length and nose than the
built-in glider's. Exact: its volume ``pi r^2 L + 4/3 pi r^3`` = 0.029109 m^3 and its
extent in metres (the file is in millimetres: the importer converts). The straight-sided
mesh's volume is within 2 % of it (the builder's own check, ``VOLUME_TOLERANCE``;
measured -0.67 % at 20 mm elements, in vacuo and in water; -1.5 % at 30 mm).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import FluidDomain, names
from geometry.hull import HullError
from geometry.hull_cad import build_cad_hull_mesh
from hull_cases import L_MM, R_MM, capsule, hull_in_water, write_step
from vibroacoustic.materials import WATER
from vibroacoustic.mesh import boundary_areas, load_mesh, subdomain_volumes

VOLUME = math.pi * (R_MM / 1e3) ** 2 * L_MM / 1e3 + 4 / 3 * math.pi * (R_MM / 1e3) ** 3


@pytest.fixture(scope="module")
def capsule_step(tmp_path_factory):
    return write_step(tmp_path_factory.mktemp("cad") / "capsule.step", capsule)


def test_a_step_hull_in_millimetres_is_meshed_in_metres(capsule_step, tmp_path):
    mesh = load_mesh(build_cad_hull_mesh(capsule_step, tmp_path / "vacuo.msh",
                                         mesh_size=0.02))
    assert set(mesh.subdomains) >= {names.HULL} and names.WET_SURFACE in mesh.boundaries
    # the faceted ends' tips need not be nodes: 1 mm (the sagitta of 20 mm chords on r =
    # 95 mm is 0.53 mm; measured 0.38 mm)
    np.testing.assert_allclose(mesh.p.min(axis=1), [-0.095, -0.095, -0.095], atol=1e-3)
    np.testing.assert_allclose(mesh.p.max(axis=1), [0.995, 0.095, 0.095], atol=1e-3)
    assert subdomain_volumes(mesh)[names.HULL] == pytest.approx(VOLUME, rel=0.02)


def test_a_step_hull_in_water_gets_its_fluid_and_layer(capsule_step, tmp_path):
    fluid = FluidDomain(WATER)
    mesh = load_mesh(build_cad_hull_mesh(capsule_step, tmp_path / "water.msh",
                                         mesh_size=0.02, fluid=fluid))
    assert set(mesh.subdomains) >= {names.HULL, names.FLUID, names.PML}
    assert set(mesh.boundaries) >= {names.WET_SURFACE, names.FLUID_PML_INTERFACE,
                                    names.PML_OUTER}
    _, radius = fluid.sphere((-0.095, -0.095, -0.095), (0.995, 0.095, 0.095))
    assert subdomain_volumes(mesh)[names.HULL] == pytest.approx(VOLUME, rel=0.02)
    assert subdomain_volumes(mesh)[names.FLUID] == pytest.approx(
        4 / 3 * math.pi * radius ** 3 - VOLUME, rel=0.05)
    # the wet surface is the hull's whole outer surface: its area is the capsule's
    area = boundary_areas(mesh)[names.WET_SURFACE]
    exact_area = 2 * math.pi * 0.095 * 0.9 + 4 * math.pi * 0.095 ** 2
    assert area == pytest.approx(exact_area, rel=0.02)


def _surface_only(occ):
    occ.addRectangle(0, 0, 0, 500, 100)


def _hollow(occ):
    occ.cut([(3, occ.addSphere(0, 0, 0, 100))], [(3, occ.addSphere(0, 0, 0, 90))])


def _tiny(occ):  # a hull drawn in metres in a file that says millimetres
    occ.addBox(0, 0, 0, 1.1, 0.19, 0.19)


@pytest.mark.parametrize("build, kwargs, error, match", [
    (_surface_only, {}, HullError, "holds no solid"),
    (_tiny, {}, HullError, "outside the plausible range"),
    (capsule, {"mesh_size": -1.0}, ValueError, "mesh_size=-1.0 is not allowed"),
    (capsule, {"fluid": FluidDomain(WATER, shape="box")}, ValueError, "fluid.shape='box'"),
])
def test_bad_cad_input_is_named(tmp_path, build, kwargs, error, match):
    step = write_step(tmp_path / "bad.step", build)
    with pytest.raises(error, match=match):
        build_cad_hull_mesh(step, tmp_path / "x.msh", **{"mesh_size": 0.03, **kwargs})
    assert not (tmp_path / "x.msh").exists()


def test_wrong_files_are_named(tmp_path):
    with pytest.raises(ValueError, match=r"source='hull\.stl' is not allowed: must end in"):
        build_cad_hull_mesh("hull.stl", tmp_path / "x.msh", mesh_size=0.03)
    with pytest.raises(FileNotFoundError, match="No such file"):
        build_cad_hull_mesh(tmp_path / "missing.step", tmp_path / "x.msh", mesh_size=0.03)


def test_a_hollow_step_hull_is_meshed_in_vacuo(tmp_path):
    """A pressure hull exported as one solid with an inner void (a spherical shell, radii
    100 and 90 mm): the wall alone is meshed, its volume within 2 % of the exact."""
    step = write_step(tmp_path / "hollow.step", _hollow)
    mesh = load_mesh(build_cad_hull_mesh(step, tmp_path / "hollow.msh", mesh_size=0.01))
    exact = 4 / 3 * math.pi * (0.1 ** 3 - 0.09 ** 3)
    assert subdomain_volumes(mesh)[names.HULL] == pytest.approx(exact, rel=0.02)


CAD_CASE = """
[mesh]
file = "capsule_water.msh"
[mesh.build]
hull = "capsule.step"
mesh_size = 0.04
sizing = "coarse"
element_order = 2          # curved: straight sides at 40 mm would cut off 2.7 % of it
[frequencies]
values_hz = [200.0]
""" + hull_in_water("wet_surface")


def test_a_case_file_meshes_its_cad_hull_in_water(capsule_step, tmp_path):
    """One case file, no mesh made beforehand: ``[mesh.build]`` meshes the STEP hull, the
    water and the PML; the fluid's centre is the sphere's; the mesh is built once and
    rebuilt when an input changes; the structure's volume in the metadata is the CAD's."""
    from vibroacoustic.case import load_case, solve_case

    (tmp_path / "capsule.step").write_bytes(capsule_step.read_bytes())
    path = tmp_path / "case.toml"
    path.write_text(CAD_CASE)
    case = load_case(path)
    record = tmp_path / "capsule_water.msh.build.json"
    assert case.fluid.centre == pytest.approx((0.45, 0.0, 0.0), abs=1e-6)
    built_at = record.stat().st_mtime_ns
    # a Case made in Python (not through load_case) is meshed by solve_case: here the
    # record is current, so it is not rebuilt
    import tomllib

    from vibroacoustic.case import parse_case

    result = solve_case(parse_case(tomllib.loads(CAD_CASE), base_dir=tmp_path, source=path))
    assert record.stat().st_mtime_ns == built_at
    assert result.metadata["structure"]["volume_m3"] == pytest.approx(VOLUME, rel=1e-3)
    build = result.metadata["mesh"]["build"]
    assert build["element_order"] == 2 and build["sphere"]["radius"] > 0.5
    assert result.columns["sound_power_w"][0] > 0
    path.write_text(CAD_CASE.replace("mesh_size = 0.04", "mesh_size = 0.05"))
    load_case(path)
    assert record.stat().st_mtime_ns != built_at


@pytest.mark.parametrize("change, match", [
    (('hull = "capsule.step"', 'hull = "capsule.txt"'), r"mesh\.build\.hull='.*capsule\.txt' "
     r"is not allowed: must end in one of"),
    (('mesh_size = 0.04', 'mesh_size = 0.04\nunits = "mm"'),
     r"mesh\.build\.units is not allowed with a \.step file"),
    (('mesh_size = 0.04', 'mesh_size = 0.04\nremesh_surface = true'),
     r"mesh\.build\.remesh_surface is not allowed with a CAD file"),
    (('mesh_size = 0.04', 'mesh_size = -0.04'), r"mesh\.build\.mesh_size=-0\.04 is not allowed"),
    (('sizing = "coarse"', 'sizing = "rough"'), r"mesh\.build\.sizing='rough' is not allowed"),
    (('mesh_size = 0.04', 'mesh_size = 0.04\nshape = "box"'), r"mesh\.build\.shape: unknown key"),
    (('hull = "capsule.step"', 'hull = "missing.step"'),
     r"mesh\.build\.hull: '.*missing\.step' does not exist"),
])
def test_a_bad_mesh_build_is_named(capsule_step, tmp_path, change, match):
    from vibroacoustic.case import CaseError, load_case

    (tmp_path / "capsule.step").write_bytes(capsule_step.read_bytes())
    path = tmp_path / "case.toml"
    path.write_text(CAD_CASE.replace(*change))
    with pytest.raises(CaseError, match=match):
        load_case(path)
    assert not (tmp_path / "capsule_water.msh").exists()


def test_a_vacuum_case_builds_no_fluid(capsule_step, tmp_path):
    from vibroacoustic.case import CaseError, load_case

    (tmp_path / "capsule.step").write_bytes(capsule_step.read_bytes())
    path = tmp_path / "case.toml"
    vacuum = CAD_CASE.replace('kind = "water"', 'kind = "vacuum"')
    path.write_text(vacuum)
    with pytest.raises(CaseError, match=r"mesh\.build\.sizing is not allowed with "
                       r"medium\.kind='vacuum'"):
        load_case(path)


HOLLOW_CASE = """
[mesh]
file = "hollow_water.msh"
[mesh.build]
hull = "hollow.step"
mesh_size = 0.02
radius = 0.2
pml_thickness = 0.1
sizing = "reference"
element_order = 2
[frequencies]
values_hz = [1000.0]
""" + hull_in_water("hull_cavity")


def test_a_cad_pressure_hull_in_water_radiates_as_the_exact_shell(tmp_path):
    """A STEP pressure hull, one solid with a void (a spherical shell, radii 100 and 90 mm,
    in millimetres), meshed with curved elements (20 mm) by its case file in water
    (R = 0.2 m, 0.1 m PML, ``reference`` sizing: 39 k unknowns), loaded by 1 Pa on its
    void's surface (``hull_cavity``), against the exact breathing shell (Junger & Feit,
    ``exact.spheres``). Measured: power -0.003 / -0.038 / +0.053 dB at 100 / 1000 /
    2000 Hz (the same at 10 mm elements: the fluid and its PML set it), acceleration
    within 1.3e-4, the wall's volume within 1.2e-5. Tolerances at 1000 Hz: 0.1 dB,
    1e-3 and 1e-4, about twice to ten times those."""
    from hull_cases import A, H, breathing_shell
    from vibroacoustic.case import solve_case

    write_step(tmp_path / "hollow.step", _hollow)
    case = tmp_path / "case.toml"
    case.write_text(HOLLOW_CASE)
    result = solve_case(case)
    power, accel = breathing_shell(1000.0)
    assert abs(10 * np.log10(result.columns["sound_power_w"][0] / power)) < 0.1
    assert result.columns["wet_surface_accel_ms2"][0] / accel == pytest.approx(1.0, abs=1e-3)
    shell = 4 / 3 * np.pi * (A ** 3 - (A - H) ** 3)
    assert result.metadata["structure"]["volume_m3"] == pytest.approx(shell, rel=1e-4)
