"""Rings: parameters, closed-form volumes, stand-alone meshes with named surfaces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import names
from geometry.rings import RingGeometry, build_ring_mesh
from vibroacoustic.mesh import boundary_areas, load_mesh, subdomain_volumes

O_RING = RingGeometry(inner_radius=0.076, thickness=0.008, width=0.04)
C_RING = RingGeometry(inner_radius=0.092, thickness=0.010, width=0.05, gap_angle=math.radians(30))


@pytest.fixture(scope="module")
def ring_meshes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rings")
    return {
        "o": load_mesh(build_ring_mesh(folder / "o.msh", O_RING, mesh_size=0.008)),
        "c": load_mesh(build_ring_mesh(folder / "c.msh", C_RING, mesh_size=0.01)),
    }


def test_closed_form_volume():
    """O-ring volume is pi (r_o^2 - r_i^2) b exactly (same formula, no tolerance beyond
    rounding); the C-ring's is the fraction (2 pi - g) / (2 pi) of it."""
    assert O_RING.volume == pytest.approx(math.pi * (0.084**2 - 0.076**2) * 0.04, rel=1e-12)
    full = math.pi * (0.102**2 - 0.092**2) * 0.05
    assert C_RING.volume == pytest.approx(full * (330.0 / 360.0), rel=1e-12)


@pytest.mark.parametrize("key,ring", [("o", O_RING), ("c", C_RING)])
def test_mesh_volume_and_areas_match_closed_form(ring_meshes, key, ring):
    """Quadratic (curved) tetrahedra reproduce the annulus volume and the inner/outer
    cylinder areas to ~1e-6; 0.5 % is the tolerance the issue sets for volumes."""
    mesh = ring_meshes[key]
    assert subdomain_volumes(mesh)[names.RING] == pytest.approx(ring.volume, rel=5e-3)
    areas = boundary_areas(mesh)
    assert areas[names.RING_INNER] == pytest.approx(ring.inner_area, rel=5e-3)
    assert areas[names.RING_OUTER] == pytest.approx(ring.outer_area, rel=5e-3)


def test_groups_present(ring_meshes):
    """Both rings carry ring/ring_inner/ring_outer/ring_sides; only the C-ring has gap
    faces. Every tetrahedron is in the ring volume (exact count comparison)."""
    o, c = ring_meshes["o"], ring_meshes["c"]
    for mesh in (o, c):
        assert set(mesh.subdomains) == {names.RING}
        assert len(mesh.subdomains[names.RING]) == mesh.t.shape[1]
        for s in names.RING_SURFACES:
            assert len(mesh.boundaries[s]) > 10
    assert names.RING_GAP_FACES not in o.boundaries
    assert len(c.boundaries[names.RING_GAP_FACES]) >= 4


def test_c_ring_gap_faces_at_the_bottom(ring_meshes):
    """The gap is centred on -z: the gap faces' vertices lie at z < 0 with |y| equal to
    r sin(g/2) for radius r in [r_i, r_o] (up to rounding, 1e-9 m)."""
    mesh = ring_meshes["c"]
    f = np.asarray(mesh.boundaries[names.RING_GAP_FACES])
    pts = mesh.p[:, np.unique(mesh.facets[:, f])]
    assert np.all(pts[2] < 0)
    r = np.hypot(pts[1], pts[2])
    assert np.allclose(np.abs(pts[1]), r * math.sin(C_RING.gap_angle / 2), atol=1e-9)


def test_ring_normals_point_out_of_the_ring(ring_meshes):
    """Inner-surface normals point towards the axis (n . e_r = -1 within the facet
    flatness of a coarse mesh, so just the sign), outer ones away from it."""
    from skfem import FacetBasis
    from skfem.element import ElementTetP0

    mesh = ring_meshes["o"]
    for name, sign in ((names.RING_INNER, -1.0), (names.RING_OUTER, 1.0)):
        fb = FacetBasis(mesh, ElementTetP0(), facets=mesh.boundaries[name])
        x = np.asarray(fb.global_coordinates())
        n = np.asarray(fb.normals)
        radial = (x[1] * n[1] + x[2] * n[2]) / np.hypot(x[1], x[2])
        assert np.all(sign * radial > 0.9)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(inner_radius=0.0, thickness=0.01, width=0.01), "inner_radius"),
        (dict(inner_radius=0.1, thickness=-0.01, width=0.01), "thickness"),
        (dict(inner_radius=0.1, thickness=0.01, width=float("nan")), "width"),
        (dict(inner_radius=0.1, thickness=0.01, width=0.01, gap_angle=1e-4), "gap_angle"),
        (dict(inner_radius=0.1, thickness=0.01, width=0.01, gap_angle=4.0), "gap_angle"),
    ],
)
def test_bad_ring_parameters_name_the_parameter(kwargs, name):
    """Each bad value raises ValueError whose message names the parameter."""
    with pytest.raises(ValueError, match=name):
        RingGeometry(**kwargs)


def test_bad_mesh_size():
    """A non-positive mesh size is refused before gmsh starts."""
    with pytest.raises(ValueError, match="mesh_size"):
        build_ring_mesh("unused.msh", O_RING, mesh_size=0.0)
