"""Small structured meshes for the verification tests (no gmsh: exact, fast, repeatable)."""

from __future__ import annotations

import dataclasses

import numpy as np
from skfem import MeshTet, MeshTet2


def box(lengths, divisions) -> MeshTet:
    """Tetrahedral box ``[0, Lx] x [0, Ly] x [0, Lz]``; faces ``left/right`` (x),
    ``bottom/top`` (y), ``front/back`` (z), as scikit-fem names them."""
    axes = [np.linspace(0.0, length, n + 1) for length, n in zip(lengths, divisions)]
    return MeshTet.init_tensor(*axes).with_defaults()


def quarter_annulus(inner, outer, height, n_radial, n_angular=None, n_axial=1) -> MeshTet2:
    """Quadratic (curved) tetrahedral mesh of the quarter annulus ``inner <= r <= outer``,
    ``0 <= theta <= pi/2``, ``0 <= z <= height``: a tensor mesh in (r, theta, z) whose
    vertices and edge midpoints are mapped onto the exact cylinders.

    Boundaries: ``inner``, ``outer``, ``theta0`` (y = 0), ``theta90`` (x = 0), ``bottom``,
    ``top``.
    """
    if n_angular is None:
        n_angular = max(2, int(np.ceil(n_radial * (np.pi / 2) * (inner + outer) / 2
                                       / (outer - inner))))
    ref = MeshTet.init_tensor(np.linspace(inner, outer, n_radial + 1),
                              np.linspace(0.0, np.pi / 2, n_angular + 1),
                              np.linspace(0.0, height, n_axial + 1))
    # Name the faces in (r, theta, z), where they are planes, then bend the mesh.
    tol = 1e-9
    ref = ref.with_boundaries({
        "inner": lambda x: np.abs(x[0] - inner) < tol,
        "outer": lambda x: np.abs(x[0] - outer) < tol,
        "theta0": lambda x: np.abs(x[1]) < tol,
        "theta90": lambda x: np.abs(x[1] - np.pi / 2) < tol,
        "bottom": lambda x: np.abs(x[2]) < tol,
        "top": lambda x: np.abs(x[2] - height) < tol,
    })
    quad = MeshTet2.from_mesh(ref)
    r, theta, z = quad.doflocs
    return dataclasses.replace(quad, doflocs=np.vstack([r * np.cos(theta), r * np.sin(theta), z]),
                               _boundaries=ref.boundaries)


def straighten(mesh: MeshTet2, subdomains=None) -> MeshTet2:
    """A copy of a quadratic mesh whose mid-edge nodes sit at the edge midpoints, on every
    edge of the elements of ``subdomains`` (all elements if ``None``): those elements become
    straight-sided, their faces on spheres flat, as generators that do not curve elements
    produce them. The other elements keep their curved edges, so the mesh stays conforming."""
    elements = (np.arange(mesh.nelements) if subdomains is None
                else np.concatenate([mesh.subdomains[n] for n in subdomains]))
    n_edges = mesh.edges.shape[1]
    n_vertices = mesh.doflocs.shape[1] - n_edges
    edges = np.unique(mesh.t2e[:, elements])
    doflocs = mesh.doflocs.copy()
    ends = mesh.edges[:, edges]
    doflocs[:, n_vertices + edges] = 0.5 * (mesh.doflocs[:, ends[0]] + mesh.doflocs[:, ends[1]])
    return dataclasses.replace(mesh, doflocs=doflocs)


def example_shell_mesh(path) -> None:
    """Write the example's sphere-shell mesh to ``path`` with the example's own script
    (``examples/make_shell_mesh.py``), as a user would build it."""
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "examples" / "make_shell_mesh.py"
    spec = importlib.util.spec_from_file_location("make_shell_mesh", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.make_shell_mesh(path)
