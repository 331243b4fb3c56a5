"""The glider: parameters, exact part geometry, meshes with all named groups."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import names
from geometry.glider import GliderGeometry, part_geometry
from geometry.glider_mesh import (
    SIZING_RUBBER,
    SIZING_STRUCTURE,
    build_glider_mesh,
    glider_element_sizes,
)
from geometry.sizing import PRESETS, SizingSolid
from vibroacoustic.materials import ALUMINIUM, RUBBER
from vibroacoustic.mesh import interface_is_conforming, load_mesh, node_count, subdomain_volumes

G = GliderGeometry()


def closed_form_volumes(g: GliderGeometry) -> dict[str, float]:
    """Volumes of the parts from the dimensions alone."""
    sleeve = g.ring1_width + g.axial_gap
    x0, x1 = g.hull_extent
    xi0, xi1 = g.hull_inner_extent
    a = 0.5 * g.wing_thickness
    r = g.hull_radius
    slab_in_circle = 2.0 * (a * math.sqrt(r * r - a * a) + r * r * math.asin(a / r))
    return {
        names.POWER_MODULE: math.pi * g.power_module_radius**2 * g.power_module_length,
        names.RING1: g.ring1.volume,
        names.BATTERY: math.pi * g.battery_radius**2 * (sleeve + g.battery_length)
        - math.pi * g.battery_bore_radius**2 * sleeve,
        names.RING2: g.ring2.volume,
        names.FRAME: math.pi * r**2 * (x1 - x0) - math.pi * g.hull_inner_radius**2 * (xi1 - xi0),
        names.WING: g.wing_chord * (2 * (r + g.wing_span) * g.wing_thickness - slab_in_circle),
    }


@pytest.fixture(scope="module")
def vacuo(tmp_path_factory):
    """The coarse in-vacuo mesh (straight-sided) and its report."""
    path = tmp_path_factory.mktemp("glider") / "vacuo.msh"
    report = build_glider_mesh(path, G, sizing="coarse")
    return report, load_mesh(path)


@pytest.fixture(scope="module")
def default(tmp_path_factory):
    """The default preset in vacuo (curved, graded) and its report."""
    path = tmp_path_factory.mktemp("glider") / "default.msh"
    report = build_glider_mesh(path, G, sizing="default")
    return report, load_mesh(path)


@pytest.fixture(scope="module")
def curved(tmp_path_factory):
    """The coarse sizing with curved (quadratic) tetrahedra, for volume checks."""
    path = tmp_path_factory.mktemp("glider") / "curved.msh"
    build_glider_mesh(path, G, sizing=PRESETS["coarse"].with_(element_order=2))
    return load_mesh(path)


def test_default_dimensions_are_glider_like():
    """0.22 m hull diameter (Slocum 0.213 m, Petrel-II 0.22 m) and a derived radial
    stack R_i = R - t_h, r_B = R_i - h2, r_A = r_B - t_s - h1 (exact arithmetic)."""
    assert 2 * G.hull_radius == pytest.approx(0.22)
    assert G.battery_radius == pytest.approx(0.11 - 0.008 - 0.010)
    assert G.power_module_radius == pytest.approx(G.battery_radius - 0.008 - 0.008)


def test_cad_volumes_match_closed_form():
    """OpenCASCADE volumes equal the closed forms to 1e-9 relative (both exact; the
    tolerance only absorbs OCC's numerical integration)."""
    parts = part_geometry(G)
    assert set(parts) == set(names.STRUCTURE_VOLUMES)
    for name, v in closed_form_volumes(G).items():
        assert parts[name].volume == pytest.approx(v, rel=1e-9), name


def test_centres_of_gravity_and_inertia_per_density():
    """The power module's centroid is its mid-length on the axis and its inertia per unit
    density that of a solid cylinder, V r^2 / 2 about the axis and V (3 r^2 + L^2) / 12
    across it; the C-ring's centroid is shifted to +z by its bottom gap, by
    (2/3) sin(g/2) (r_o^3 - r_i^3)/(r_o^2 - r_i^2)/(pi - g/2). All exact: 1e-9 relative
    absorbs OCC's numerical integration."""
    parts = part_geometry(G)
    pm = parts[names.POWER_MODULE]
    assert pm.centre_of_gravity == pytest.approx((G.power_module_length / 2, 0.0, 0.0),
                                                 abs=1e-12)
    r, length = G.power_module_radius, G.power_module_length
    j = np.array(pm.inertia_per_density)
    assert j[0, 0] == pytest.approx(pm.volume * r**2 / 2, rel=1e-9)
    assert j[1, 1] == pytest.approx(pm.volume * (3 * r**2 + length**2) / 12, rel=1e-9)
    assert np.abs(j - np.diag(np.diag(j))).max() < 1e-9 * j.max()
    ri, ro, g = G.ring2.inner_radius, G.ring2.outer_radius, G.ring2_gap_angle
    zc = (2 / 3) * math.sin(g / 2) * (ro**3 - ri**3) / (ro**2 - ri**2) / (math.pi - g / 2)
    assert parts[names.RING2].centre_of_gravity[2] == pytest.approx(zc, rel=1e-9)


def test_element_sizes_take_any_elastic_medium():
    """The glider mesh is sized for the solids of geometry.glider_mesh (no material
    library needed), and those are the model's Table 1 aluminium and rubber: the sizes
    are bit-identical with either, so cached meshes and DOF counts do not depend on which
    is passed."""
    for preset in PRESETS.values():
        assert glider_element_sizes(G, preset) == glider_element_sizes(
            G, preset, structure=ALUMINIUM, rubber=RUBBER)
    for sizing_solid, material in ((SIZING_STRUCTURE, ALUMINIUM), (SIZING_RUBBER, RUBBER)):
        for attr in ("density", "youngs_modulus", "poisson_ratio", "shear_wave_speed"):
            assert getattr(sizing_solid, attr) == getattr(material, attr), attr
    stiff = SizingSolid("steel", 7850.0, 2.1e11, 0.3)
    ring = glider_element_sizes(G, PRESETS["reference"], rubber=stiff)[names.RING1]
    assert ring > glider_element_sizes(G, PRESETS["reference"])[names.RING1]


def test_vacuo_mesh_has_every_group(vacuo):
    """All structural volumes and surfaces are present; every cell in exactly one volume
    (the loader checks it; here the counts must also add up to the total)."""
    report, mesh = vacuo
    assert set(mesh.subdomains) == set(names.GLIDER_VOLUMES)
    assert set(mesh.boundaries) == set(names.GLIDER_SURFACES)
    assert sum(len(v) for v in mesh.subdomains.values()) == mesh.t.shape[1]
    for name, n in report.elements.items():
        assert len(mesh.subdomains[name]) == n > 50
    for name in names.GLIDER_SURFACES:
        assert len(mesh.boundaries[name]) >= 4, name


@pytest.mark.parametrize(
    "surface,a,b",
    [
        (names.RING1_INNER, names.POWER_MODULE, names.RING1),
        (names.RING1_OUTER, names.RING1, names.BATTERY),
        (names.RING2_INNER, names.BATTERY, names.RING2),
        (names.RING2_OUTER, names.RING2, names.FRAME),
        (names.FRAME_WING, names.FRAME, names.WING),
    ],
)
def test_interfaces_are_conforming(vacuo, surface, a, b):
    """Each interface facet has an element of each side: the sides share its nodes."""
    assert interface_is_conforming(vacuo[1], surface, a, b)


def test_load_path_is_only_through_the_rings(vacuo):
    """The power module touches nothing but ring 1, the battery nothing but the rings:
    no facet is shared between power module and battery, or battery and frame."""
    mesh = vacuo[1]
    flag = np.full(mesh.t.shape[1], "", dtype=object)
    for name, idx in mesh.subdomains.items():
        flag[idx] = name
    e0, e1 = mesh.f2t
    inner = e1 >= 0
    pairs = {frozenset((flag[i], flag[j])) for i, j in zip(e0[inner], e1[inner]) if flag[i] != flag[j]}
    assert frozenset((names.POWER_MODULE, names.BATTERY)) not in pairs
    assert frozenset((names.BATTERY, names.FRAME)) not in pairs
    assert frozenset((names.POWER_MODULE, names.FRAME)) not in pairs


def test_curved_mesh_volumes_within_half_a_percent(curved):
    """Quadratic tetrahedra follow the cylinders: every part's volume is within 0.5 %
    of closed form (the issue's tolerance; measured ~1e-4)."""
    vols = subdomain_volumes(curved)
    for name, v in closed_form_volumes(G).items():
        assert vols[name] == pytest.approx(v, rel=5e-3), name


def test_coarse_in_vacuo_dof_budget(vacuo):
    """Quadratic displacement on the coarse structure stays below 30 k DOF."""
    assert 3 * node_count(vacuo[1], names.STRUCTURE_VOLUMES, 2) < 30_000


def test_drive_and_wing_front_locations(vacuo):
    """drive lies on x = 0 (the power module's front face) and wing_front on the wing's
    leading edge x = x_w - c/2, both to rounding (1e-9 m), and wing_front lies outboard
    of the hull (|y| >= sqrt(R^2 - (t_w/2)^2), the root corners on the hull surface)."""
    mesh = vacuo[1]
    for name, x in (
        (names.DRIVE, 0.0),
        (names.WING_FRONT, G.wing_centre - 0.5 * G.wing_chord),
    ):
        pts = mesh.p[:, np.unique(mesh.facets[:, mesh.boundaries[name]])]
        assert np.allclose(pts[0], x, atol=1e-9), name
    front = mesh.p[:, np.unique(mesh.facets[:, mesh.boundaries[names.WING_FRONT]])]
    root = math.sqrt(G.hull_radius**2 - (G.wing_thickness / 2) ** 2)  # root corners
    assert np.all(np.abs(front[1]) >= root - 1e-9)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(hull_radius=-0.1), "hull_radius"),
        (dict(hull_radius=0.03), "hull_radius=0.03 is not allowed: the internals do not fit"),
        (dict(hull_thickness=0.0), "hull_thickness"),
        (dict(ring1_thickness=0.2), "ring1_thickness"),
        (dict(ring2_thickness=0.2), "ring2_thickness"),
        (dict(ring1_width=0.5), "ring1_width"),
        (dict(ring2_width=0.45), "ring2_width"),
        (dict(wing_offset=1.0), "wing_offset"),
        (dict(ring2_gap_angle=0.0), "ring2_gap_angle"),
        (dict(ring2_position=1.0), "ring2_position"),
        (dict(wing_span=float("inf")), "wing_span"),
    ],
)
def test_bad_glider_parameters_name_the_parameter(kwargs, name):
    """Non-positive sizes, rings thicker than their gap, parts that overlap or leave
    the hull: ValueError naming the parameter."""
    with pytest.raises(ValueError, match=name):
        GliderGeometry(**kwargs)


def test_default_mesh_is_curved_and_no_element_folds(default):
    """The default preset is quadratic (MeshTet2) and no curved element is inverted: the
    builder straightened none, and the Jacobian determinant is positive at every
    point of a degree-4 quadrature in every element (a folded element has a negative one
    somewhere)."""
    from skfem import MeshTet2
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    report, mesh = default
    assert isinstance(mesh, MeshTet2)
    assert report.extra["straightened"] == 0
    points, _ = get_quadrature(RefTet, 4)
    assert float(np.min(mesh.mapping().detDF(points))) > 0.0


def test_default_mesh_volumes_are_exact(default):
    """Curved elements follow the cylinders: every part's volume within 1e-3 of closed form
    (the straight-sided coarse mesh is 2.7-4.1 % light; curved meshes measured ~1e-4)."""
    vols = subdomain_volumes(default[1])
    for name, v in closed_form_volumes(G).items():
        assert vols[name] == pytest.approx(v, rel=1e-3), name


def test_default_mesh_is_graded_and_within_budget(default):
    """Fine rubber, coarser aluminium: the rings' longest edges are below the frame's and
    the frame's below the solid modules'; the structure has 60-100 k unknowns (quadratic
    displacement; the preset's budget for a 15-minute main study)."""
    from vibroacoustic.mesh import longest_edges

    mesh = default[1]
    h = longest_edges(mesh)
    hmax = {k: float(h[v].max()) for k, v in mesh.subdomains.items()}
    assert max(hmax[names.RING1], hmax[names.RING2]) < hmax[names.FRAME] \
        < min(hmax[names.BATTERY], hmax[names.POWER_MODULE])
    assert 60_000 <= 3 * node_count(mesh, names.STRUCTURE_VOLUMES, 2) <= 100_000


def test_default_mesh_resolves_the_aluminium_walls_to_2khz(default):
    """Every element of the hull and the wing has 3 P2 elements per bending wavelength of
    its wall at 2 kHz (the preset's rule for aluminium; measured 3.7 and 3.4 kHz); the
    rubber rings' shear rule is met to a lower frequency (measured 1.33-1.53 kHz, the
    budget's price: 2 kHz in every rubber element needs two elements through the ring,
    over 220 k unknowns), and this floor keeps it from sliding."""
    from vibroacoustic.materials import ALUMINIUM, RUBBER
    from vibroacoustic.mesh import mesh_resolution

    materials = {k: RUBBER if k in names.ISOLATOR_VOLUMES else ALUMINIUM
                 for k in names.STRUCTURE_VOLUMES}
    res = mesh_resolution(default[1], materials, wall_thickness=G.thin_walls)
    assert res.rules["bending:" + names.FRAME] >= 2000.0
    assert res.rules["bending:" + names.WING] >= 2000.0
    assert min(res.rules["shear:" + names.RING1], res.rules["shear:" + names.RING2]) >= 1250.0
    assert res.governing_rule.startswith("shear:ring")
