"""Meshes for the finite-element layers: gmsh files into scikit-fem, by group name.

Submodules
----------
loader
    :func:`load_mesh` reads a ``.msh`` written by :mod:`geometry` into a
    :class:`skfem.MeshTet1`/:class:`skfem.MeshTet2` with named subdomains and boundaries;
    :func:`facet_sides` and :func:`orient_facets`, which side of a facet is which.
measures
    Volumes of subdomains and areas of boundaries by quadrature on the loaded mesh.
resolution
    :func:`mesh_resolution`, the highest frequency up to which every element has at least
    3 P2 elements per wavelength of its material's waves (shear, bending, fluid).
"""

from .loader import MeshTagError, facet_sides, load_mesh, mesh_from_meshio, orient_facets
from .measures import (
    boundary_areas,
    interface_is_conforming,
    node_count,
    subdomain_centroids,
    subdomain_volumes,
)
from .resolution import ELEMENTS_PER_WAVELENGTH, MeshResolution, longest_edges, mesh_resolution

__all__ = [
    "MeshTagError",
    "load_mesh",
    "mesh_from_meshio",
    "orient_facets",
    "facet_sides",
    "subdomain_volumes",
    "subdomain_centroids",
    "boundary_areas",
    "interface_is_conforming",
    "node_count",
    "ELEMENTS_PER_WAVELENGTH",
    "MeshResolution",
    "longest_edges",
    "mesh_resolution",
]
