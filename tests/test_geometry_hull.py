"""Hull surfaces from files: checks with clear errors, mass properties, STL round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from geometry import names
from geometry.hull import HullError, build_hull_mesh, hull_properties, load_hull
from vibroacoustic.materials import ALUMINIUM
from vibroacoustic.mesh import load_mesh, subdomain_volumes

R, L, N = 0.11, 0.8, 64


def prism_volume() -> float:
    """Exact volume of the 64-sided prism trimesh builds for a cylinder."""
    return 0.5 * N * R * R * math.sin(2 * math.pi / N) * L


@pytest.fixture()
def stl_mm(tmp_path):
    m = trimesh.creation.cylinder(radius=R, height=L, sections=N)
    m.apply_scale(1000.0)
    path = tmp_path / "hull_mm.stl"
    m.export(path)
    return path


def test_properties_of_a_cylinder_in_mm(stl_mm):
    """A file in mm read with units='mm': volume equals the prism's to 1e-6 (STL stores
    single-precision coordinates, ~1e-7 relative each), and
    the 64-gon is within 0.5 % of the true cylinder pi R^2 L; mass = rho V; the centre
    of gravity is the origin; I_zz (axis) = m R^2 / 2 within 0.5 % (polygon)."""
    hull = load_hull(stl_mm, units="mm")
    p = hull_properties(hull, ALUMINIUM)
    assert p.volume == pytest.approx(prism_volume(), rel=1e-6)
    assert p.volume == pytest.approx(math.pi * R * R * L, rel=5e-3)
    assert p.mass == pytest.approx(ALUMINIUM.density * p.volume, rel=1e-12)
    assert p.centre_of_gravity == pytest.approx((0, 0, 0), abs=1e-9)
    assert p.inertia[2][2] == pytest.approx(0.5 * p.mass * R * R, rel=5e-3)
    assert hull_properties(hull, ALUMINIUM.density) == p  # a number or a material
    with pytest.raises(ValueError, match="density=-1.0 is not allowed"):
        hull_properties(hull, -1.0)


def test_wrong_units_are_caught(stl_mm):
    """The same file read as metres is 800 m long: refused, pointing at the units."""
    with pytest.raises(HullError, match="units"):
        load_hull(stl_mm, units="m")


def test_open_surface_is_refused(tmp_path):
    """A cylinder with one triangle removed is not watertight: HullError says so."""
    m = trimesh.creation.cylinder(radius=R, height=L, sections=N)
    m.update_faces(np.arange(len(m.faces)) != 0)
    path = tmp_path / "open.stl"
    m.export(path)
    with pytest.raises(HullError, match="not watertight"):
        load_hull(path)


def test_inward_normals(tmp_path):
    """An inverted surface is refused unless fix_orientation=True, which flips it."""
    m = trimesh.creation.box((0.6, 0.2, 0.2))
    m.invert()
    path = tmp_path / "inverted.ply"
    m.export(path)
    with pytest.raises(HullError, match="inward"):
        load_hull(path)
    assert load_hull(path, fix_orientation=True).volume == pytest.approx(0.6 * 0.2 * 0.2)


def test_self_intersecting_surface_is_refused(tmp_path):
    """Two interpenetrating closed boxes in one file form one mesh: refused as
    self-intersecting (checked directly; the file loader refuses it earlier as two bodies)."""
    from geometry.hull import check_hull

    a = trimesh.creation.box((0.5, 0.2, 0.2))
    b = a.copy()
    b.apply_translation((0.2, 0.05, 0.05))
    both = trimesh.util.concatenate([a, b])
    with pytest.raises(HullError, match="intersects itself"):
        check_hull(both)
    path = tmp_path / "two.stl"
    both.export(path)
    with pytest.raises(HullError):
        load_hull(path)


def test_self_intersection_check_in_chunks_or_refused(monkeypatch):
    """The two boxes' crossing found with one candidate pair per chunk (the chunks add
    up); with fewer candidate pairs allowed than the surface has, refused naming them
    rather than skipped."""
    import geometry.hull as hull

    a = trimesh.creation.box((0.5, 0.2, 0.2))
    b = a.copy()
    b.apply_translation((0.2, 0.05, 0.05))
    both = trimesh.util.concatenate([a, b])
    whole = hull.self_intersections(both)
    monkeypatch.setattr(hull, "PAIR_CHUNK", 1)
    assert whole > 0 and hull.self_intersections(both) == whole
    with pytest.raises(HullError, match=r"candidate pairs of triangles for the "
                                        r"self-intersection check, more than max_pairs=3"):
        hull.self_intersections(both, max_pairs=3)


def test_long_thin_triangles_keep_the_check_small():
    """A capsule of 8192 triangles whose cylinder is strips 0.9 m long and 9 mm wide: the
    boxes of its triangles overlap in 58 k pairs, so the check passes with max_pairs
    = 200 000 (one radius common to all triangles, the longest one's, gave 33 M pairs and
    48 s); a second capsule through it is found."""
    import geometry.hull as hull

    capsule = trimesh.creation.capsule(height=0.9, radius=0.095, count=[64, 64])
    assert hull.self_intersections(capsule, max_pairs=200_000) == 0
    other = capsule.copy()
    other.apply_translation((0.1, 0.0, 0.3))  # axes 0.1 m apart: the surfaces cross
    both = trimesh.util.concatenate([capsule, other])
    assert hull.self_intersections(both, max_pairs=600_000) > 0


def test_stl_round_trip_to_tetrahedra(stl_mm, tmp_path):
    """STL (mm) -> checked surface -> gmsh tetrahedra (boundary triangles kept) ->
    scikit-fem: the tetrahedral volume equals the surface's enclosed volume to 1e-6 and
    the groups hull / wet_surface arrive."""
    hull = load_hull(stl_mm, units="mm")
    path = build_hull_mesh(hull, tmp_path / "hull.msh", mesh_size=0.08, remesh_surface=False)
    mesh = load_mesh(path)
    assert set(mesh.subdomains) == {names.HULL}
    assert len(mesh.boundaries[names.WET_SURFACE]) == len(hull.faces)
    assert subdomain_volumes(mesh)[names.HULL] == pytest.approx(hull.volume, rel=1e-6)


def test_unreadable_file(tmp_path):
    """A file that is not a surface gives HullError, not a trimesh or gmsh crash."""
    path = tmp_path / "junk.stl"
    path.write_bytes(b"not an stl at all")
    with pytest.raises(HullError):
        load_hull(path)


def test_bad_units():
    """Unknown units name the parameter."""
    with pytest.raises(ValueError, match="units"):
        load_hull("x.stl", units="furlong")


def test_the_hull_functions_are_exported_by_the_package():
    """``from geometry import load_hull`` (imported on first use: trimesh is not loaded by
    ``import geometry``)."""
    import geometry
    from geometry import hull

    for name in ("HullError", "HullProperties", "load_hull", "check_hull", "hull_properties",
                 "build_hull_mesh"):
        assert getattr(geometry, name) is getattr(hull, name) and name in geometry.__all__
    with pytest.raises(AttributeError, match="no attribute 'load_hul'"):
        geometry.load_hul


def test_a_checked_surface_is_not_checked_again_until_it_changes(monkeypatch):
    """check_hull records the surface it passed; the same surface is not tested again
    (the self-intersection test is the slow part), a changed one is."""
    import geometry.hull as hull

    box = trimesh.creation.box((0.5, 0.2, 0.2))
    calls = []
    real = hull.self_intersections
    monkeypatch.setattr(hull, "self_intersections", lambda m: calls.append(1) or real(m))
    hull.check_hull(box)
    hull.check_hull(box)
    assert calls == [1]
    box.vertices[0] += 0.01  # still closed and outward: checked again
    hull.check_hull(box)
    assert calls == [1, 1]


def test_tetrahedra_that_miss_part_of_the_body_are_refused(tmp_path, monkeypatch):
    """The volume the tetrahedra fill is compared with the surface's (a box: the same
    to round-off); with no difference allowed at all the build is refused, naming both."""
    import geometry.hull as hull
    from geometry._gmsh import GmshError

    box = trimesh.creation.box((0.5, 0.2, 0.2))
    hull.build_hull_mesh(box, tmp_path / "box.msh", mesh_size=0.1, remesh_surface=False)
    monkeypatch.setattr(hull, "VOLUME_TOLERANCE", -1.0)
    with pytest.raises(GmshError, match=r"the tetrahedra of the hull fill .* m\^3, the "
                                        r"surface encloses 0\.02 m\^3"):
        hull.build_hull_mesh(box, tmp_path / "again.msh", mesh_size=0.1,
                             remesh_surface=False)
    assert not (tmp_path / "again.msh").exists()


@pytest.mark.parametrize("remesh", [False, True])
def test_a_hollow_hull_is_a_solid_with_a_cavity(tmp_path, remesh):
    """A pressure hull: a closed cylinder (R 0.1 m, 1 m) with a closed cavity (R 0.09 m,
    0.98 m) whose surface faces into it. Loaded from one file; its tetrahedra fill the
    wall alone (the volume difference, 2 % allowed by the build's own check, here within
    1e-6 without remeshing), and ``wet_surface`` is the outer surface only. Two bodies
    side by side are still refused."""
    outer = trimesh.creation.cylinder(radius=0.1, height=1.0, sections=32)
    inner = trimesh.creation.cylinder(radius=0.09, height=0.98, sections=32)
    inner.invert()
    path = tmp_path / "hollow.stl"
    trimesh.util.concatenate([outer, inner]).export(path)
    shell = load_hull(path)
    wall = outer.volume + inner.volume  # inner.volume < 0: its normals face the cavity
    assert shell.volume == pytest.approx(wall, rel=1e-6)  # STL stores float32
    msh = build_hull_mesh(shell, tmp_path / "hollow.msh", mesh_size=0.02,
                          remesh_surface=remesh)
    mesh = load_mesh(msh)
    assert subdomain_volumes(mesh)[names.HULL] == pytest.approx(
        shell.volume, rel=0.02 if remesh else 1e-6)
    outer_faces = mesh.facets[:, mesh.boundaries[names.WET_SURFACE]]
    radius = np.hypot(*mesh.p[:2, outer_faces.ravel()])
    ends = np.abs(mesh.p[2, outer_faces.ravel()]) > 0.5 - 1e-9
    assert np.all((radius > 0.1 - 1e-3) | ends)  # nothing of the cavity's surface
    side = trimesh.creation.cylinder(radius=0.1, height=1.0, sections=32)
    side.apply_translation((0.5, 0.0, 0.0))
    trimesh.util.concatenate([outer, side]).export(tmp_path / "two.stl")
    with pytest.raises(HullError, match="disconnected bodies"):
        load_hull(tmp_path / "two.stl")


def test_a_failed_remesh_falls_back_to_the_files_triangles(tmp_path, monkeypatch, caplog):
    """gmsh's reparametrisation can fail on a valid surface (seen: "PLC Error: A segment
    and a facet intersect" on a trimesh capsule): the build then meshes the file's own
    triangles, with a warning that names the first error; if that fails too, both are
    named."""
    import logging

    import geometry.hull as hull
    from geometry._gmsh import GmshError

    real = hull.add_hull_shells

    def failing_remesh(outer, cavities, folder, remesh, angle):
        if remesh:
            raise GmshError("PLC Error: A segment and a facet intersect")
        return real(outer, cavities, folder, remesh, angle)

    monkeypatch.setattr(hull, "add_hull_shells", failing_remesh)
    box = trimesh.creation.box((0.5, 0.2, 0.2))
    with caplog.at_level(logging.WARNING, logger="geometry.hull"):
        path = hull.build_hull_mesh(box, tmp_path / "box.msh", mesh_size=0.1)
    assert path.exists() and "PLC Error: A segment and a facet intersect" in caplog.text
    assert "remesh_surface=False" in caplog.text
    monkeypatch.setattr(hull, "VOLUME_TOLERANCE", -1.0)
    with pytest.raises(GmshError, match=r"hull: meshing the remeshed surface failed \(PLC "
                       r"Error.*\), and so did meshing on the file's own triangles \(the "
                       r"tetrahedra of the hull fill"):
        hull.build_hull_mesh(box, tmp_path / "again.msh", mesh_size=0.1)
