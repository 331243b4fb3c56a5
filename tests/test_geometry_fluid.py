"""Glider in a fluid sphere with a PML: groups, conformity, normals, DOF budget, errors."""

from __future__ import annotations

import time

import numpy as np
import pytest
from skfem import FacetBasis
from skfem.element import ElementTetP0

from geometry import names
from geometry.fluid import FluidDomain, enclosing_sphere
from geometry.glider import GliderGeometry
from geometry.glider_mesh import build_glider_mesh
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.mesh import (
    boundary_areas,
    interface_is_conforming,
    load_mesh,
    node_count,
    subdomain_volumes,
)

G = GliderGeometry()


@pytest.fixture(scope="module")
def wet(tmp_path_factory):
    path = tmp_path_factory.mktemp("fluid") / "wet.msh"
    start = time.perf_counter()
    report = build_glider_mesh(path, G, fluid=FluidDomain(WATER), sizing="coarse")
    seconds = time.perf_counter() - start
    return report, load_mesh(path), seconds


def test_all_groups_present(wet):
    """Fluid meshes carry the structural groups plus fluid, pml, the fluid/PML interface
    and the PML's outer surface; every cell in exactly one volume (counts add up)."""
    _, mesh, _ = wet
    assert set(mesh.subdomains) == set(names.GLIDER_VOLUMES + names.FLUID_VOLUMES)
    assert set(mesh.boundaries) == set(names.GLIDER_SURFACES + names.FLUID_SURFACES)
    assert sum(len(v) for v in mesh.subdomains.values()) == mesh.t.shape[1]


def test_wet_surface_is_conforming_and_complete(wet):
    """Every wet-surface facet has a structural element on one side and a fluid element
    on the other (exact, facet by facet); the fluid/PML sphere is conforming too."""
    _, mesh, _ = wet
    structure = np.zeros(mesh.t.shape[1], dtype=bool)
    for v in names.STRUCTURE_VOLUMES:
        structure[mesh.subdomains[v]] = True
    fluid = np.zeros_like(structure)
    fluid[mesh.subdomains[names.FLUID]] = True
    f = np.asarray(mesh.boundaries[names.WET_SURFACE])
    e0, e1 = mesh.f2t[:, f]
    assert np.all(e1 >= 0)
    assert np.all((structure[e0] & fluid[e1]) | (fluid[e0] & structure[e1]))
    assert interface_is_conforming(mesh, names.FLUID_PML_INTERFACE, names.FLUID, names.PML)


def test_wet_surface_normals_point_into_the_fluid(wet):
    """At every wet-surface quadrature point the normal points from the structural
    element into the fluid element: (centroid of fluid element - facet point) . n > 0
    (sign only; the loader must have oriented every facet)."""
    _, mesh, _ = wet
    b = mesh.boundaries[names.WET_SURFACE]
    fb = FacetBasis(mesh, ElementTetP0(), facets=b)
    n = np.asarray(fb.normals)[:, :, 0]
    x = np.asarray(fb.global_coordinates())[:, :, 0]
    fluid_side = mesh.f2t[1 - b.ori, np.asarray(b)]
    centroid = mesh.p[:, mesh.t[:, fluid_side]].mean(axis=1)
    assert np.all(np.sum((centroid - x) * n, axis=0) > 0)


def test_sphere_volumes(wet):
    """Fluid + PML + structure envelope = the outer sphere's volume; straight-sided
    tetrahedra with 12 segments a turn lose ~3 %, so 5 %."""
    report, mesh, _ = wet
    (_, radius) = report.sphere
    vols = subdomain_volumes(mesh)
    outer = 4.0 / 3.0 * np.pi * (radius + FluidDomain(WATER).pml_thickness) ** 3
    assert sum(vols.values()) == pytest.approx(outer, rel=0.05)
    areas = boundary_areas(mesh)
    assert areas[names.PML_OUTER] == pytest.approx(4 * np.pi * (radius + 0.25) ** 2, rel=0.05)


def test_coarse_coupled_dof_budget_and_time(wet):
    """Coarse: quadratic structure (3 x P2 nodes) plus quadratic fluid (P2 nodes in fluid
    and PML) stays at or below 50 k DOF (measured 2026-12-12: 44.5 k unknowns once the
    rings' pressure DOFs are added and the interface shared), and the mesh takes under a
    minute (one mesh serves all three isolation configurations)."""
    _, mesh, seconds = wet
    dofs = 3 * node_count(mesh, names.STRUCTURE_VOLUMES, 2) + node_count(
        mesh, names.FLUID_VOLUMES, 2
    )
    assert dofs <= 50_000
    assert seconds < 60.0


def test_sphere_encloses_the_structure():
    """The automatic sphere passes through the bounding box corners plus the clearance
    (exact arithmetic)."""
    lower, upper = G.bounding_box
    centre, reach = enclosing_sphere(lower, upper)
    c, r = FluidDomain(WATER, clearance=0.3).sphere(lower, upper)
    assert c == centre and r == pytest.approx(reach + 0.3)


def test_box_is_the_bounding_box_plus_the_clearance():
    """The box interface lies the clearance outside every face (exact arithmetic)."""
    lower, upper = G.bounding_box
    lo, hi = FluidDomain(AIR, shape="box", clearance=0.05).box(lower, upper)
    assert lo == tuple(a - 0.05 for a in lower) and hi == tuple(b + 0.05 for b in upper)


def test_box_domain_refuses_the_outgoing_power_before_meshing(tmp_path):
    """The outgoing-wave power needs a sphere in the fluid: GliderSweep says so, naming
    power_method, before it builds a mesh (an empty cache stays empty)."""
    from vibroacoustic.models.glider import GliderSweep

    with pytest.raises(ValueError, match="power_method='outgoing' is not allowed with a box"):
        GliderSweep(medium="air", fluid_domain=FluidDomain(AIR, shape="box"),
                    cache_dir=tmp_path)
    with pytest.raises(ValueError, match="pml_sublayers=3 is not allowed with a box"):
        GliderSweep(medium="air", fluid_domain=FluidDomain(AIR, shape="box"),
                    pml_sublayers=3, power_method="wet_surface", cache_dir=tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(clearance=0.0), "clearance"),
        (dict(pml_thickness=-1.0), "pml_thickness"),
        (dict(radius=float("nan")), "radius"),
        (dict(material="water"), "material"),
        (dict(shape="cylinder"), "shape='cylinder'"),
        (dict(shape="box", radius=1.0), "radius=1.0 is not allowed with shape='box'"),
    ],
)
def test_bad_fluid_parameters(kwargs, name):
    """Each bad value raises ValueError naming the parameter."""
    with pytest.raises(ValueError, match=name):
        FluidDomain(**{"material": WATER, **kwargs})


def test_fluid_medium_is_any_object_with_a_sound_speed():
    """The domain takes any acoustic medium (structural typing, no material library): a
    plain object with name, density and sound_speed sizes the fluid like WATER does."""
    from types import SimpleNamespace

    from geometry.glider_mesh import glider_element_sizes
    from geometry.sizing import PRESETS

    plain = SimpleNamespace(name="water", density=1000.0, sound_speed=1500.0)
    sizes = glider_element_sizes(G, PRESETS["coarse"], fluid=FluidDomain(plain))
    assert sizes == glider_element_sizes(G, PRESETS["coarse"], fluid=FluidDomain(WATER))
    with pytest.raises(ValueError, match="material.sound_speed"):
        FluidDomain(SimpleNamespace(name="x", density=1.0, sound_speed=-1.0))


def test_structure_crossing_the_fluid_boundary_is_refused():
    """An explicit radius that does not enclose the glider's bounding box is refused
    before gmsh is started, with a message naming radius."""
    with pytest.raises(ValueError, match="radius=0.3.*cross the fluid boundary"):
        FluidDomain(radius=0.3, material=AIR).sphere(*G.bounding_box)
