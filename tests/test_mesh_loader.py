"""vibroacoustic.mesh.load_mesh: names, cell counts, tagging checks, orientation, and the
element checks (straight-sided orientation, curved Jacobians)."""

from __future__ import annotations

import re

import meshio
import numpy as np
import pytest
from skfem import MeshTet1, MeshTet2
from skfem.quadrature import get_quadrature
from skfem.refdom import RefTet

from geometry import names
from geometry.rings import RingGeometry, build_ring_mesh
from vibroacoustic.mesh import MeshTagError, load_mesh, mesh_from_meshio
from vibroacoustic.mesh.loader import (jacobian_ratios, jacobian_sample_points,
                                        straight_determinants)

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


def test_oriented_boundaries_survive_pickling(ring_files):
    """A mesh sent to a Dask worker keeps each facet's side: the unpickled boundaries carry
    the same ori (the skfem array alone loses it), and a facet basis built from them has
    the same outward normals."""
    import pickle

    from skfem import ElementTetP1, FacetBasis
    from skfem.generic_utils import OrientedBoundary

    mesh = load_mesh(ring_files[1], normal_from={names.RING_OUTER: ("ring",)})
    copy = pickle.loads(pickle.dumps(mesh))
    for name, facets in mesh.boundaries.items():
        if isinstance(facets, OrientedBoundary):
            np.testing.assert_array_equal(copy.boundaries[name].ori, facets.ori)
    bare = pickle.loads(pickle.dumps(OrientedBoundary(np.arange(2), [0, 1])))
    assert not hasattr(bare, "ori")  # what the package's own arrays guard against
    normals = [np.asarray(FacetBasis(m, ElementTetP1(), facets=m.boundaries[names.RING_OUTER])
                          .normals) for m in (mesh, copy)]
    np.testing.assert_array_equal(normals[0], normals[1])


# --- Element geometry: straight-sided orientation and curved (tetra10) Jacobians ------------
#
# Two tetrahedra sharing the face (v0, v1, v2): A = (v0, v1, v2, v3), the unit corner
# tetrahedron, and B = (v0, v2, v1, v4). w = m23 - m01 = (-1/2, 1/2, 1/2) joins the midpoints
# of A's opposite edges v0-v1 and v2-v3 (a bimedian); v4 = v2 - w puts B's edge v2-v4 along w.
# Written as tetrahedra 0 = B (volume group "frame") and 1 = A (volume group "ring").

_V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0],
               [0.5, 0.5, -0.5]])
_BIMEDIAN = np.array([-0.5, 0.5, 0.5])
_TETS = np.array([[0, 2, 1, 4], [0, 1, 2, 3]])  # B, A; both positively oriented
_GROUPS = (("frame", [0]), ("ring", [1]))
_VTK_EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))  # meshio's tetra10 edge order


def _quadratic(vertices: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
    """Vertices plus one node at the midpoint of each edge; tetra10 connectivity (meshio
    order) and the node of each edge {a, b} (vertex numbers)."""
    points = [*vertices]
    node: dict[frozenset, int] = {}
    conn = []
    for tet in tets:
        row = list(tet)
        for a, b in _VTK_EDGES:
            key = frozenset((int(tet[a]), int(tet[b])))
            if key not in node:
                node[key] = len(points)
                points.append(0.5 * (vertices[tet[a]] + vertices[tet[b]]))
            row.append(node[key])
        conn.append(row)
    return np.array(points), np.array(conn), node


def _write_msh(path, points: np.ndarray, conn: np.ndarray, groups=_GROUPS):
    """MSH 4.1 through meshio: one volume entity and physical group per named group (one
    cell block each, so that meshio writes the element blocks with their entity); each node
    belongs to the entity of the last element that uses it."""
    ctype = "tetra10" if conn.shape[1] == 10 else "tetra"
    dim_tags = np.zeros((len(points), 2), dtype=int)
    dim_tags[:, 0] = 3
    for tag, (_, elements) in enumerate(groups, start=1):
        dim_tags[conn[elements].ravel(), 1] = tag
    assert set(dim_tags[:, 1]) == set(range(1, len(groups) + 1)), "a group owns no node"
    raw = meshio.Mesh(
        points,
        [(ctype, conn[elements]) for _, elements in groups],
        cell_data={key: [np.full(len(e), tag) for tag, (_, e) in enumerate(groups, start=1)]
                   for key in ("gmsh:physical", "gmsh:geometrical")},
        field_data={name: np.array([tag, 3]) for tag, (name, _) in enumerate(groups, start=1)},
        point_data={"gmsh:dim_tags": dim_tags},
    )
    meshio.write(path, raw, file_format="gmsh", binary=False)
    return path


def _pair(t: float = 0.0, quarter: float | None = None):
    """The two-tetrahedron mesh, quadratic. ``t``: A's mid-edge nodes of v0-v1 and v2-v3
    moved towards each other by ``t w`` each (t = 1 exchanges them). ``quarter``: the node
    of the shared edge v0-v1 put at the fraction ``quarter`` of the way from v0 to v1."""
    points, conn, node = _quadratic(_V, _TETS)
    points[node[frozenset((0, 1))]] += t * _BIMEDIAN
    points[node[frozenset((2, 3))]] -= t * _BIMEDIAN
    if quarter is not None:
        points[node[frozenset((0, 1))]] = _V[0] + quarter * (_V[1] - _V[0])
    return points, conn


def _closed_form_ratio(t: float) -> np.ndarray:
    """det J / det J0 of (B, A) for :func:`_pair` (t): A's map is
    x = L(xi) + 4 t w (l0 l1 - l2 l3), a rank-one change of the affine map L, so
    det J / det J0 = 1 + 4 t w . grad(l0 l1 - l2 l3) = 1 - 2 t, the same at every point
    (w . grad(l0 l1 - l2 l3) = -1/2 identically on the unit corner tetrahedron). In B the
    node of v0-v1 moves along B's edge v2-v4, along which B's l0 and l1 are constant: B keeps
    det J / det J0 = 1."""
    return np.array([1.0, 1.0 - 2.0 * t])


@pytest.mark.parametrize("t", [0.0, 0.25])
def test_valid_curved_elements_are_accepted(tmp_path, t):
    """Straight-sided (t = 0) and curved (t = 1/4: A bent, det J / det J0 = 1/2 throughout)
    quadratic tetrahedra load, and the Jacobian ratio the check samples equals the closed
    form of :func:`_closed_form_ratio` at its sample points and at random points (exact up
    to rounding: the map is a polynomial evaluated exactly)."""
    mesh = load_mesh(_write_msh(tmp_path / "pair.msh", *_pair(t)))
    assert type(mesh) is MeshTet2
    assert list(mesh.subdomains["frame"]) == [0] and list(mesh.subdomains["ring"]) == [1]
    rng = np.random.default_rng(0)
    lam = rng.dirichlet(np.ones(4), size=50).T  # random points of the reference tetrahedron
    for xi in (jacobian_sample_points(), lam[1:]):
        ratio = jacobian_ratios(mesh, xi)
        np.testing.assert_allclose(ratio, np.repeat(_closed_form_ratio(t)[:, None],
                                                    xi.shape[1], axis=1), atol=1e-12)


@pytest.mark.parametrize("t", [0.5, 0.75, 1.0])
def test_curved_element_inverted_everywhere_is_refused(tmp_path, t):
    """A's vertices are unchanged, but its mid-edge nodes of the opposite edges v0-v1 and
    v2-v3 are moved towards each other by t w: det J / det J0 = 1 - 2t at every point
    (:func:`_closed_form_ratio`), 0 (singular: both nodes at A's centroid) for t = 1/2 and
    -1 for t = 1, where the two nodes are simply exchanged, a connectivity slip. det J then
    has one sign inside A, so a test for a sign change passes it, and |det J| hides it from
    the quadrature. Refused, naming element 1, its group 'ring', the count and the remedy;
    the neighbour B (ratio 1) is not counted."""
    path = _write_msh(tmp_path / "pair.msh", *_pair(t))
    with pytest.raises(MeshTagError) as err:
        load_mesh(path)
    msg = str(err.value)
    assert "1 of 2 curved tetrahedra are inverted or singular" in msg
    assert "element 1 (volume group 'ring'" in msg and "element 0" not in msg
    assert "'ring': 1" in msg and "mid-edge nodes" in msg and "optimisation" in msg
    low, high = map(float, re.search(r"det J / det J0 from (\S+) to (\S+)\)", msg).groups())
    assert low == pytest.approx(1 - 2 * t, abs=1e-9) and high == pytest.approx(low, abs=1e-9)


@pytest.mark.parametrize("quarter", [0.2, 0.25])
def test_curved_jacobian_changing_sign_inside_is_refused(tmp_path, quarter):
    """The node of the shared edge v0-v1 at the fraction q of the way from v0: in both
    tetrahedra x = L(xi) + 4 (q - 1/2) l0 l1 (v1 - v0), so det J / det J0 =
    1 + (4q - 2)(l0 - l1): 4q - 1 at v0 and 3 - 4q at v1. For q = 0.2 det J is negative near
    v0 only (where l0 - l1 > 1/(2 - 4q) = 0.83), which the order-4 quadrature points (l0 - l1
    at most 0.71) miss and the vertex samples catch; q = 1/4 (the quarter point) makes it
    vanish at v0. Both elements are affected and counted."""
    points, conn = _pair(quarter=quarter)
    order4 = get_quadrature(RefTet, 4)[0]
    assert jacobian_ratios(MeshTet2(points.T, conn.T), order4).min() > 0.0
    with pytest.raises(MeshTagError) as err:
        load_mesh(_write_msh(tmp_path / "pair.msh", points, conn))
    msg = str(err.value)
    assert "2 of 2 curved tetrahedra" in msg
    assert "element 0 (volume group 'frame'" in msg and "element 1 (volume group 'ring'" in msg
    assert f"from {4 * quarter - 1:.3g}" in msg


def test_linear_mesh_is_unaffected(tmp_path):
    """A straight-sided (tetra) mesh has det J = det J0 and is only checked for orientation:
    the linear mesh on the vertices of the refused curved meshes above loads (only their
    mid-edge nodes were wrong), with det J0 = 1/2 (B) and 1 (A)."""
    mesh = load_mesh(_write_msh(tmp_path / "pair.msh", _V, _TETS))
    assert type(mesh) is MeshTet1 and mesh.nelements == 2
    np.testing.assert_allclose(straight_determinants(mesh), [0.5, 1.0])


@pytest.mark.parametrize("case", ["mirrored", "flat"])
def test_mirrored_or_flat_straight_tetrahedron_is_refused(tmp_path, case):
    """det J0 of the straight-sided tetrahedron must be positive (gmsh's orientation) and not
    vanish: B with two vertices exchanged (det J0 = -1/2) or with v4 moved into the plane of
    the shared face (det J0 = 0) is refused, in a linear and in a quadratic mesh."""
    tets, vertices = _TETS.copy(), _V.copy()
    if case == "mirrored":
        tets[0] = tets[0][[0, 2, 1, 3]]
    else:
        vertices[4, 2] = 0.0
    for points, conn in ((vertices, tets), _quadratic(vertices, tets)[:2]):
        with pytest.raises(MeshTagError) as err:
            load_mesh(_write_msh(tmp_path / "pair.msh", points, conn))
        msg = str(err.value)
        assert "1 of 2 tetrahedra are mirrored or flat" in msg
        assert "element 0 (volume group 'frame'" in msg and "positively oriented" in msg


def test_ratio_matches_scikit_fem_mapping(ring_files):
    """On a curved gmsh mesh the Jacobian the check samples is the one scikit-fem assembles
    with: det J from jacobian_ratios * det J0 equals the isoparametric mapping's detDF at
    the order-4 quadrature points (same node order), to rounding."""
    from skfem import Basis
    from skfem.element import ElementTetP0

    mesh = load_mesh(ring_files[2])
    basis = Basis(mesh, ElementTetP0(), intorder=4)
    det = np.asarray(basis.mapping.detDF(basis.X))
    ours = jacobian_ratios(mesh, basis.X) * straight_determinants(mesh)[:, None]
    np.testing.assert_allclose(ours, det, rtol=1e-10, atol=1e-12 * np.abs(det).max())
    assert jacobian_ratios(mesh).min() > 0.5  # gently curved ring: far from the limit
