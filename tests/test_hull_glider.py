"""A user's hull as a glider (geometry.hull_glider.HullGlider): the section fitted to the
hull, the solids it makes, its mesh, and the free glider's rigid-body response.

The hull is one made outside the glider's parametric model
(:func:`geometry.hull.revolved_hull`): a body of revolution of radius 0.1 m and length
1.4 m with an ellipsoidal nose and a tapering tail (the built-in glider: a 0.11 m cylinder
with flat caps)."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
import trimesh

from geometry import GliderGeometry, names, part_geometry
from geometry.hull import HullError, revolved_hull
from geometry.hull_glider import HullGlider
from geometry.hull_glider_mesh import build_hull_glider_mesh
from hull_cases import L_MM, R_MM, capsule, write_step
from vibroacoustic.mesh import load_mesh

#: Facets of the tests' hull gliders, m: coarser than the default (25 mm), so the hull's
#: polyhedron has about 1,200 faces and the tests mesh it in seconds.
FACET = 0.04


def revolved(radius=0.1, length=1.4, nose=0.25, tail=0.35):
    """The tests' hull (geometry.hull.revolved_hull), m."""
    return revolved_hull(radius, length, nose, tail)


@pytest.fixture(scope="module")
def hull_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("hull") / "revolved.stl"
    revolved().export(path)
    return path


@pytest.fixture(scope="module")
def glider(hull_file):
    return HullGlider(str(hull_file), facet_size=FACET)


@pytest.fixture(scope="module")
def mesh_cache(tmp_path_factory):
    """One mesh cache for the module: the in-vacuo mesh is built once."""
    return tmp_path_factory.mktemp("mesh-cache")


def _cap_volume(piece: trimesh.Trimesh, x: float) -> float:
    """Volume of an open surface closed by the plane ``x``: the divergence theorem with
    the field ``(x' - x, 0, 0)``, which vanishes on the plane (exact on flat triangles)."""
    return abs(float(np.sum(piece.area_faces * piece.face_normals[:, 0]
                            * (piece.triangles_center[:, 0] - x))))


def test_the_section_is_fitted_to_the_hull(glider):
    """The bore's wall is hull_thickness where the hull is tightest: the fitted hull radius
    is the smallest distance from the axis to the hull's faceted surface over the
    section, checked against 400,000 points sampled on that surface (their minimum is
    above the true one by less than the 0.5 mm their spacing allows)."""
    g = glider.section
    x0, x1 = g.hull_extent
    points = trimesh.sample.sample_surface_even(glider.surface, 400_000, seed=1)[0]
    inside = points[(points[:, 0] >= x0) & (points[:, 0] <= x1)]
    sampled = float(np.min(np.hypot(inside[:, 1], inside[:, 2])))
    assert g.hull_radius <= sampled + 1e-9
    assert sampled - g.hull_radius < 5e-4
    # below the revolved profile's smallest radius over the section (the section's aft
    # end is on the tail, radius 0.1 (1 - s^2)), by at most the sagitta of the longest
    # facet edge and the depth of the 48 facets round
    s = (x1 - glider.shift[0] - 1.05) / 0.35
    profile = 0.1 * (1 - max(s, 0.0) ** 2)
    longest = float(glider.surface.edges_unique_length.max())
    depth = profile * (1 - math.cos(math.pi / 48)) + longest ** 2 / (8 * profile)
    assert profile - depth < g.hull_radius <= profile
    # the section is centred on the hull's length, on its axis
    lower, upper = glider.surface.bounds
    assert 0.5 * (lower[0] + upper[0]) == pytest.approx(0.5 * (x0 + x1), abs=1e-12)
    # (the remeshed tips may fall short of the file's 0..1.4 m by up to a facet)
    assert abs(glider.shift[0] - (0.5 * (x0 + x1) - 0.7)) < FACET
    # the other parts are the built-in stack, fitted from the new radius inwards
    assert g.power_module_radius == pytest.approx(
        g.hull_radius - g.hull_thickness - g.ring2_thickness - g.battery_sleeve_thickness
        - g.ring1_thickness, abs=1e-15)
    # it travels to a Dask worker whole: equal, and with its faceted surfaces
    copy = pickle.loads(pickle.dumps(glider))
    assert copy == glider and hash(copy) == hash(glider)
    np.testing.assert_array_equal(copy.surface.vertices, glider.surface.vertices)
    assert len(copy.cavities) == len(glider.cavities) == 2


def test_the_solids_are_the_hull_less_bore_and_hollow_ends(glider):
    """The frame is the hull's solid less the bore and the two end cavities (whose volumes
    the divergence theorem gives on their open surfaces); the internals are the built-in
    glider's solids of the fitted section; the wings are the plates outside the hull."""
    g = glider.section
    parts = part_geometry(glider)
    built_in = part_geometry(g)
    for name in (names.POWER_MODULE, names.RING1, names.BATTERY, names.RING2):
        assert parts[name].volume == pytest.approx(built_in[name].volume, rel=1e-9)
    x0, x1 = g.hull_extent
    xi0, xi1 = g.hull_inner_extent
    nose, tail = glider.cavities
    cavities = _cap_volume(nose, x0) + _cap_volume(tail, x1)
    bore = math.pi * g.hull_inner_radius ** 2 * (xi1 - xi0)
    assert parts[names.FRAME].volume == pytest.approx(
        glider.hull_volume - bore - cavities, rel=1e-7)
    lower, upper = glider.surface.bounds
    plates = 2 * g.wing_chord * g.wing_thickness * (glider.wing_tip - upper[1])
    assert plates < parts[names.WING].volume < plates + 2 * g.wing_chord * g.wing_thickness * (
        upper[1] - g.hull_inner_radius)
    assert glider.displaced_volume() == pytest.approx(
        glider.hull_volume + parts[names.WING].volume, rel=1e-12)


def test_the_hull_glider_mesh_has_the_glider_groups(glider, mesh_cache):
    from geometry import cached_glider_mesh

    mesh = load_mesh(cached_glider_mesh(glider, sizing="coarse", cache_dir=mesh_cache))
    assert set(mesh.subdomains) >= set(names.STRUCTURE_VOLUMES)
    assert set(mesh.boundaries) >= {names.WET_SURFACE, names.DRIVE, names.WING_FRONT,
                                    names.RING1_INNER, names.RING1_OUTER, names.RING2_INNER,
                                    names.RING2_OUTER, names.FRAME_WING}
    # the drive face is the power module's front: a disc of its radius
    from vibroacoustic.mesh import boundary_areas

    areas = boundary_areas(mesh)
    r = glider.section.power_module_radius
    # straight-sided triangles: the disc less the segments outside its boundary polygon
    # (12 sides on coarse: 4.5 % less; 0.95 allows 11)
    assert 0.95 * math.pi * r ** 2 < areas[names.DRIVE] <= math.pi * r ** 2
    g = glider.section
    assert areas[names.WING_FRONT] == pytest.approx(
        2 * g.wing_thickness * (glider.wing_tip - glider.surface.bounds[1][1]), rel=0.1)


def test_a_step_hull_is_read_in_metres(tmp_path):
    """A capsule in a STEP file (millimetres): its fitted radius is the capsule's, 95 mm,
    less at most the sagitta of the longest facet edge."""
    step = write_step(tmp_path / "capsule.step", capsule)
    glider = HullGlider(str(step), facet_size=FACET)
    radius = R_MM / 1e3
    longest = float(glider.surface.edges_unique_length.max())
    assert radius - longest ** 2 / (8 * radius) < glider.section.hull_radius <= radius
    # the facets' chords take a layer of at most that sagitta s off the surface: a
    # fraction below 2 s / R of a cylinder's volume (the capsule's ends lose less)
    exact = math.pi * radius ** 2 * L_MM / 1e3 + 4 / 3 * math.pi * radius ** 3
    sagitta = longest ** 2 / (8 * radius)
    assert exact * (1 - 2 * sagitta / radius) < glider.hull_volume < exact


@pytest.mark.parametrize("hull, kwargs, error, match", [
    (revolved(length=0.6, nose=0.1, tail=0.1), {}, HullError,
     r"the hull reaches x = .* \(length 0.5\d+ m\) and the section .* needs"),
    (revolved(radius=0.03), {}, HullError,
     r"do not fit in this hull: its inscribed radius about the axis .* is 0.0\d+ m.*"
     r"ring2_thickness"),
    (revolved(), {"internals": GliderGeometry(hull_thickness=0.05)}, HullError,
     "hull_thickness=0.05 m folds"),
    (revolved(), {"axis": (0.3, 0.0)}, HullError, "no cross-section|outside the hull"),
    (revolved(), {"units": "furlong"}, ValueError, "units='furlong' is not allowed"),
    (revolved(), {"internals": "default"}, ValueError, "internals of type str"),
    (revolved(), {"facet_size": 0.0}, ValueError, "facet_size=0.0 is not allowed"),
])
def test_bad_hulls_are_named(tmp_path, hull, kwargs, error, match):
    path = tmp_path / "hull.stl"
    hull.export(path)
    with pytest.raises(error, match=match):
        HullGlider(str(path), **{"facet_size": FACET, **kwargs})


def test_a_missing_hull_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.stl"):
        HullGlider(str(tmp_path / "nowhere.stl"))


def test_a_box_of_fluid_goes_round_a_hull_glider(glider, tmp_path):
    """The air sweeps' upper bands: a box of fluid and its Cartesian layer round the hull
    glider (in water here, whose coarse elements keep the test short), with the fluid's
    volume the box's less the structure's (the wet surface's enclosed volume)."""
    from geometry import FluidDomain
    from vibroacoustic.materials import WATER
    from vibroacoustic.mesh import subdomain_volumes

    fluid = FluidDomain(WATER, shape="box", clearance=0.1, pml_thickness=0.1)
    report = build_hull_glider_mesh(tmp_path / "box.msh", glider, fluid=fluid)
    lo, hi = report.box
    assert (lo, hi) == fluid.box(*glider.bounding_box)
    mesh = load_mesh(report.path)
    assert set(mesh.boundaries) >= {names.WET_SURFACE, names.FLUID_PML_INTERFACE,
                                    names.PML_OUTER, names.WING_FRONT}
    volumes = subdomain_volumes(mesh)
    box = math.prod(b - a for a, b in zip(lo, hi))
    assert volumes[names.FLUID] == pytest.approx(box - glider.displaced_volume(), rel=1e-6)
    outer = math.prod(b - a + 0.2 for a, b in zip(lo, hi))
    assert volumes[names.PML] == pytest.approx(outer - box, rel=1e-9)


def test_the_free_hull_glider_moves_as_a_rigid_body_at_low_frequency(glider, mesh_cache):
    """1 N along the axis on the power module of the free, unisolated hull glider at 5 Hz:
    far below its first elastic mode the structure translates as one rigid body, so the
    wing's acceleration is ``F / M`` with ``M`` the mesh's mass (``t^T M t``). The
    difference is the elastic part, ``(f / f_1)^2`` relative: below 1e-3 for a first
    elastic mode above 160 Hz (the unisolated built-in glider's is above 300 Hz)."""
    from vibroacoustic.models.glider import GliderSweep

    sweep = GliderSweep(("none",), glider=glider, drives=("x",), cache_dir=mesh_cache)
    mass = sweep.buoyancy_report()["mesh_mass_kg"]["none"]
    result = sweep.run([5.0], progress=False)
    accel = float(np.ravel(result.accel["none"])[0])
    assert accel == pytest.approx(1.0 / mass, rel=1e-3)
    parts = sweep.metadata()["parameters"]["parts"]
    for name in (names.POWER_MODULE, names.BATTERY, names.FRAME, names.WING):
        np.testing.assert_allclose(parts[name]["mesh_centre_m"], parts[name]["cad_centre_m"],
                                   atol=2e-3)
    assert parts[names.WING]["mesh_to_cad"] == pytest.approx(1.0, abs=1e-9)  # flat plates
    assert dataclasses.asdict(glider)["sha256"] == glider.sha256


def test_the_command_names_a_missing_hull_before_writing(tmp_path, capsys):
    """``study fig15 --hull`` of a file that is not there: exit status 2 and the file's
    name, nothing written."""
    from vibroacoustic.cli import main

    out = tmp_path / "out"
    assert main(["-q", "study", "fig15", "--hull", str(tmp_path / "nowhere.stl"), "--out",
                 str(out)]) == 2
    assert "nowhere.stl" in capsys.readouterr().err
    assert not out.exists()


def _section_case(path, hull_file, build: str, rest: str):
    """A case file in vacuo at 5 Hz whose ``[mesh.build]`` places the section in
    ``hull_file`` (facets of :data:`FACET`), with ``build`` added to that table."""
    path.write_text(f"""
[mesh]
file = "{path.stem}.msh"
[mesh.build]
hull = "{hull_file}"
mesh_size = {FACET}
section = true
{build}
[frequencies]
values_hz = [5.0]
[medium]
kind = "vacuum"
{rest}""")
    return path


def test_a_case_file_meshes_and_solves_a_hull_glider(hull_file, tmp_path):
    """``[mesh.build] section = true``: the case meshes the hull glider itself and solves
    it as a case; the free, unisolated section under 1 N along x at 5 Hz accelerates as a
    rigid body, ``F / M`` with ``M`` the mass its metadata reports (as above, 1e-3)."""
    from vibroacoustic.case import load_case, solve_case

    parts = "".join(f'[materials.{name}]\npreset = "aluminium"\n'
                    for name in names.STRUCTURE_VOLUMES)
    case = _section_case(tmp_path / "hull_glider.toml", hull_file, 'sizing = "coarse"', f"""
{parts}
[loads.drive]
force_n = [1.0, 0.0, 0.0]
[outputs]
responses = ["wing_front"]
""")
    result = solve_case(load_case(case), tmp_path / "out")
    mass = result.metadata["structure"]["mass_kg"]
    assert float(result["wing_front_accel_ms2"][0]) == pytest.approx(1.0 / mass, rel=1e-3)
    assert {"power_module", "ring2", "frame", "wing"} <= set(result.metadata["structure"]
                                                             ["parts"])


def test_a_case_section_refuses_the_hull_options(hull_file, tmp_path):
    from vibroacoustic.case import CaseError, load_case

    case = _section_case(tmp_path / "bad.toml", hull_file, "element_order = 2",
                         '[materials.frame]\npreset = "aluminium"\n')
    with pytest.raises(CaseError, match="mesh.build.element_order is not allowed with "
                                        "section = true"):
        load_case(case)


def _wings_and_fin(root: float) -> trimesh.Trimesh:
    """Two wings (chord 0.2 m, 12 mm thick, from ``|y| = root`` to 0.45 m) at x = 0.8 m and
    a vertical fin on the tail (x = 1.15..1.3 m, z from 0.03 to 0.2 m), hull coordinates."""
    bodies = [trimesh.creation.box(extents=[0.2, 0.45 - root, 0.012]).apply_translation(
        [0.8, sign * 0.5 * (0.45 + root), 0.0]) for sign in (1, -1)]
    bodies.append(trimesh.creation.box(extents=[0.15, 0.006, 0.17]).apply_translation(
        [1.225, 0.0, 0.115]))
    return trimesh.util.concatenate(bodies)


def test_your_own_wings_and_fin_replace_the_plates(hull_file, tmp_path):
    """Wing and fin bodies from a file: the wing group is their part outside the hull
    (less than the boxes' volume, more than their part outside the hull's 0.1 m radius),
    they are sized by their thinnest extent and the response is their whole wet surface."""
    wings = tmp_path / "wings.stl"
    _wings_and_fin(root=0.094).export(wings)
    glider = HullGlider(str(hull_file), facet_size=FACET, wings=str(wings))
    assert glider.section.wing_thickness == pytest.approx(0.006, abs=1e-9)
    mesh = load_mesh(build_hull_glider_mesh(tmp_path / "wings.msh", glider).path)
    volume = part_geometry(glider)[names.WING].volume  # from the mesh build's solids
    boxes = 2 * 0.2 * 0.356 * 0.012 + 0.15 * 0.006 * 0.17
    outside_radius = 2 * 0.2 * 0.35 * 0.012 + 0.15 * 0.006 * (0.2 - 0.0918)
    assert outside_radius < volume < boxes
    from vibroacoustic.mesh import boundary_areas

    areas = boundary_areas(mesh)
    assert areas[names.WING_FRONT] == pytest.approx(
        areas[names.WET_SURFACE] - glider.surface.area + areas[names.FRAME_WING], rel=0.02)


@pytest.mark.parametrize("wings, match", [
    (trimesh.creation.box(extents=[0.2, 0.2, 0.01]).apply_translation([0.8, 0.5, 0.0]),
     "body 0 .* does not reach into the hull"),
    (_wings_and_fin(root=0.03), "body 0: a wing or fin reaches into the internals"),
])
def test_bad_wings_are_named(hull_file, tmp_path, wings, match):
    path = tmp_path / "wings.stl"
    wings.export(path)
    with pytest.raises(HullError, match=match):
        HullGlider(str(hull_file), facet_size=FACET, wings=str(path))


def test_the_revolved_hull_is_closed_and_refuses_bad_dimensions():
    """The test hull: closed, outward, its volume within the 48 facets' chords of the
    profile's (nose: half an ellipsoid, 2/3 pi R^2 L_n; tail: pi R^2 L_t int (1-s^2)^2 ds
    = 8/15 pi R^2 L_t)."""
    hull = revolved()
    exact = math.pi * 0.1 ** 2 * (2 / 3 * 0.25 + (1.4 - 0.6) + 8 / 15 * 0.35)
    chords = 48 / (2 * math.pi) * math.sin(2 * math.pi / 48)  # the 48-gon's area fraction
    assert hull.is_watertight and hull.volume > 0
    # the profile's 16 and 12 straight segments cut a little more off the nose and tail
    assert exact * chords * 0.99 < hull.volume < exact * chords
    with pytest.raises(ValueError, match=r"nose \+ tail = 1.5 is not allowed"):
        revolved_hull(0.1, 1.4, 0.8, 0.7)
    with pytest.raises(ValueError, match="radius=-0.1 is not allowed"):
        revolved_hull(-0.1, 1.4, 0.25, 0.35)
