"""Parametric gmsh (OpenCASCADE) models of the glider, its rubber rings and its fluid.

Every builder writes a ``.msh`` file whose volumes and interface surfaces carry the names
of :mod:`geometry.names`; :func:`vibroacoustic.mesh.load_mesh` reads them by name.

Modules
-------
names
    The physical-group names (the contract with :mod:`vibroacoustic`).
rings
    O-ring and C-ring isolators: :class:`RingGeometry`, :func:`build_ring_mesh`.
glider
    :class:`GliderGeometry`, :func:`material_map`, :func:`part_properties`,
    :func:`lumped_masses`.
glider_mesh
    :func:`build_glider_mesh` (in vacuo or with fluid and PML).
fluid
    :class:`FluidDomain` (sphere + PML shell).
sizing
    :class:`MeshSizing` and the presets ``coarse``, ``reference``, ``fine``.
cache
    :func:`cached_glider_mesh`: on-disk cache keyed by parameters and gmsh version.
hull
    Closed hull surfaces from STL/OBJ/PLY via trimesh: checks and mass properties.
render
    :func:`render_mesh_png`: a PNG picture of a mesh's surfaces.

Importing this package does no work; gmsh is only started inside a builder call.
"""

from . import names
from .cache import cached_glider_mesh, cached_ring_mesh, mesh_cache_key
from .fluid import FluidDomain
from .glider import (
    ISOLATION_CONFIGURATIONS,
    GliderGeometry,
    PartProperties,
    lumped_masses,
    material_map,
    part_properties,
)
from .glider_mesh import MeshReport, build_glider_mesh, glider_element_sizes
from .rings import RingGeometry, build_ring_mesh
from .sizing import PRESETS, MeshSizing, sizing_preset

__all__ = [
    "names",
    "RingGeometry",
    "build_ring_mesh",
    "GliderGeometry",
    "PartProperties",
    "ISOLATION_CONFIGURATIONS",
    "material_map",
    "part_properties",
    "lumped_masses",
    "MeshReport",
    "build_glider_mesh",
    "glider_element_sizes",
    "FluidDomain",
    "MeshSizing",
    "PRESETS",
    "sizing_preset",
    "cached_glider_mesh",
    "cached_ring_mesh",
    "mesh_cache_key",
]
