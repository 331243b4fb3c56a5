"""Parametric gmsh (OpenCASCADE) models of the glider, its rubber rings and its fluid.

Every builder writes a ``.msh`` file whose volumes and interface surfaces carry the names
of :mod:`geometry.names`; :func:`vibroacoustic.mesh.load_mesh` reads them by name.

This package names parts and groups and builds meshes; it imports nothing from
:mod:`vibroacoustic`. Which material fills a part (the isolation configurations) is the
model layer's choice, :mod:`vibroacoustic.models.isolation`; sizing and mass functions
here take any object with the wave speeds and densities they need
(:class:`~geometry.sizing.ElasticMedium`, :class:`~geometry.sizing.AcousticMedium`).

Modules
-------
names
    The physical-group names (the contract with :mod:`vibroacoustic`).
rings
    O-ring and C-ring isolators: :class:`RingGeometry`, :func:`build_ring_mesh`.
glider
    :class:`GliderGeometry` and :func:`part_geometry` (volume, centroid and inertia per
    unit density of each part, from the CAD solids).
glider_mesh
    :func:`build_glider_mesh` (in vacuo or with fluid and PML).
fluid
    :class:`FluidDomain` (sphere + PML shell around a given fluid medium).
sizing
    :class:`MeshSizing`, the presets ``coarse``, ``reference``, ``fine``, and the medium
    protocols :class:`ElasticMedium` and :class:`AcousticMedium`.
cache
    :func:`cached_glider_mesh`: on-disk cache keyed by parameters and gmsh version.
hull
    Closed hull surfaces from STL/OBJ/PLY via trimesh: checks and mass properties, and
    :func:`revolved_hull`, a hull of revolution to try.
hull_fluid
    :func:`build_hull_fluid_mesh`: a user's hull with fluid and a spherical PML around it.
hull_cad
    :func:`build_cad_hull_mesh`: STEP, IGES or BREP hulls through OpenCASCADE, in vacuo
    or with fluid and PML.
hull_glider
    :class:`HullGlider`: the glider's section (internals, rings, wings) placed in a
    user's hull, and its solids.
hull_glider_mesh
    :func:`build_hull_glider_mesh`: a hull glider's mesh, in vacuo or in a fluid.
render
    :func:`render_mesh_png`: a PNG picture of a mesh's surfaces.

Importing this package does no work; gmsh is only started inside a builder call.
"""

from . import names
from .cache import cached_glider_mesh, cached_ring_mesh, mesh_cache_key
from .fluid import FluidDomain
from .glider import GliderGeometry, PartGeometry, part_geometry
from .glider_mesh import MeshReport, build_glider_mesh, glider_element_sizes
from .rings import RingGeometry, build_ring_mesh
from .sizing import (
    PRESETS,
    AcousticMedium,
    ElasticMedium,
    MeshSizing,
    SizingSolid,
    sizing_preset,
)

#: The hull functions, imported on first use (``geometry.hull`` imports trimesh).
_HULL_NAMES = ("HullError", "HullProperties", "load_hull", "check_hull", "hull_properties",
               "build_hull_mesh", "revolved_hull")
_HULL_FLUID_NAMES = ("build_hull_fluid_mesh",)
_HULL_CAD_NAMES = ("build_cad_hull_mesh",)
_HULL_GLIDER_NAMES = ("HullGlider",)
_HULL_GLIDER_MESH_NAMES = ("build_hull_glider_mesh",)

__all__ = [
    "names",
    "RingGeometry",
    "build_ring_mesh",
    "GliderGeometry",
    "PartGeometry",
    "part_geometry",
    "MeshReport",
    "build_glider_mesh",
    "glider_element_sizes",
    "FluidDomain",
    "MeshSizing",
    "PRESETS",
    "ElasticMedium",
    "AcousticMedium",
    "SizingSolid",
    "sizing_preset",
    "cached_glider_mesh",
    "cached_ring_mesh",
    "mesh_cache_key",
    *_HULL_NAMES,
    *_HULL_FLUID_NAMES,
    *_HULL_CAD_NAMES,
    *_HULL_GLIDER_NAMES,
    *_HULL_GLIDER_MESH_NAMES,
]


def __getattr__(name: str) -> object:
    if name in _HULL_NAMES:
        from . import hull

        return getattr(hull, name)
    if name in _HULL_FLUID_NAMES:
        from . import hull_fluid

        return getattr(hull_fluid, name)
    if name in _HULL_CAD_NAMES:
        from . import hull_cad

        return getattr(hull_cad, name)
    if name in _HULL_GLIDER_NAMES:
        from . import hull_glider

        return getattr(hull_glider, name)
    if name in _HULL_GLIDER_MESH_NAMES:
        from . import hull_glider_mesh

        return getattr(hull_glider_mesh, name)
    raise AttributeError(f"module 'geometry' has no attribute {name!r}")
