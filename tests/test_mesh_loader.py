"""vibroacoustic.mesh.load_mesh: names, cell counts, tagging checks, orientation."""

from __future__ import annotations

import meshio
import numpy as np
import pytest
from skfem import MeshTet1, MeshTet2

from geometry import names
from geometry.rings import RingGeometry, build_ring_mesh
from vibroacoustic.mesh import MeshTagError, load_mesh, mesh_from_meshio

RING = RingGeometry(0.05, 0.01, 0.02)


@pytest.fixture(scope="module")
def ring_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("loader")
    return {
        1: build_ring_mesh(folder / "p1.msh", RING, mesh_size=0.01, element_order=1),
        2: build_ring_mesh(folder / "p2.msh", RING, mesh_size=0.01, element_order=2),
    }


@pytest.mark.parametrize("order,cls", [(1, MeshTet1), (2, MeshTet2)])
def test_counts_match_the_file(ring_files, order, cls):
    """Every tagged tetrahedron and every tagged triangle of the file arrives, by name:
    the counts equal meshio's exactly. gmsh: bookkeeping sets are not subdomains."""
    path = ring_files[order]
    raw = meshio.read(path)
    ctype, ftype = ("tetra", "triangle") if order == 1 else ("tetra10", "triangle6")
    mesh = load_mesh(path)
    assert type(mesh) is cls
    assert not any(k.startswith("gmsh:") for k in mesh.subdomains)
    assert not any(k.startswith("gmsh:") for k in mesh.boundaries)
    sets = raw.cell_sets_dict
    assert len(mesh.subdomains[names.RING]) == len(sets[names.RING][ctype]) == mesh.t.shape[1]
    for s in names.RING_SURFACES:
        assert len(mesh.boundaries[s]) == len(sets[s][ftype])


def test_linear_and_quadratic_share_vertices(ring_files):
    """The quadratic mesh's vertices are the corner nodes only (skfem keeps edge nodes in
    doflocs): t indexes p within its vertex count."""
    m2 = load_mesh(ring_files[2])
    assert m2.t.max() + 1 <= m2.p.shape[1]
    assert m2.doflocs.shape[1] == m2.t.max() + 1 + m2.t2e.max() + 1


def test_untagged_cells_are_refused(ring_files):
    """A tetrahedron in no volume group raises MeshTagError (count check is exact)."""
    raw = meshio.read(ring_files[1])
    blocks = raw.cell_sets[names.RING]
    i = next(i for i, c in enumerate(raw.cells) if c.type == "tetra")
    blocks[i] = blocks[i][1:]
    with pytest.raises(MeshTagError, match="1 cells are in none"):
        mesh_from_meshio(raw)


def test_doubly_tagged_cells_are_refused(ring_files):
    """A tetrahedron in two volume groups raises MeshTagError."""
    raw = meshio.read(ring_files[1])
    i = next(i for i, c in enumerate(raw.cells) if c.type == "tetra")
    raw.cell_sets["second"] = [None] * len(raw.cells)
    raw.cell_sets["second"] = [
        (np.arange(3) if j == i else np.zeros(0, dtype=int)) for j in range(len(raw.cells))
    ]
    raw.field_data["second"] = np.array([99, 3])
    with pytest.raises(MeshTagError, match="3 in several"):
        mesh_from_meshio(raw)


def test_missing_required_name(ring_files):
    """require= names a group the file lacks: MeshTagError naming it."""
    with pytest.raises(MeshTagError, match="wet_surface"):
        load_mesh(ring_files[1], require=[names.WET_SURFACE])


def test_orientation_rule_that_cannot_hold(ring_files):
    """Orienting an exterior surface away from a volume that is not beside it fails
    loudly instead of silently giving inward normals."""
    with pytest.raises(MeshTagError, match="ring_inner"):
        load_mesh(ring_files[1], normal_from={names.RING_INNER: ("nothing",)})


def test_oriented_boundaries_are_outward(ring_files):
    """Exterior groups are OrientedBoundary with ori selecting the only element (0)."""
    mesh = load_mesh(ring_files[1])
    b = mesh.boundaries[names.RING_OUTER]
    assert hasattr(b, "ori") and np.all(b.ori == 0)
