"""Fields as VTU (meshio) for ParaView: pressure and displacement at the mesh vertices."""

from __future__ import annotations

import os
from pathlib import Path

import meshio
import numpy as np
from skfem.mesh import Mesh

__all__ = ["write_vtu"]


def write_vtu(path: str | os.PathLike[str], mesh: Mesh, *,
              pressure: np.ndarray | None = None,
              displacement: np.ndarray | None = None) -> Path:
    """Write the straight-sided (vertex) mesh with point fields and the volume groups.

    Parameters
    ----------
    path : path-like
        ``.vtu`` file.
    mesh : skfem mesh
        The mesh the fields live on.
    pressure : ndarray, optional
        Scalar P1/P2 DOF vector on the whole mesh (its first DOFs are the vertices):
        written as ``pressure_real``, ``pressure_imag`` and ``pressure_abs``.
    displacement : ndarray, optional
        Vector P1/P2 DOF vector (interleaved x, y, z; vertices first): written as
        ``displacement_real``, ``displacement_imag`` (n, 3).

    Raises
    ------
    ValueError
        If a vector is shorter than the vertex count it needs.
    """
    nv = int(mesh.t.max()) + 1
    points = np.ascontiguousarray(mesh.p[:, :nv].T)
    data: dict[str, np.ndarray] = {}
    if pressure is not None:
        p = np.asarray(pressure)
        if p.size < nv:
            raise ValueError(f"pressure has {p.size} entries; the mesh has {nv} vertices")
        data.update(pressure_real=p[:nv].real, pressure_imag=p[:nv].imag,
                    pressure_abs=np.abs(p[:nv]))
    if displacement is not None:
        u = np.asarray(displacement)
        if u.size < 3 * nv:
            raise ValueError(f"displacement has {u.size} entries; {3 * nv} needed "
                             f"(3 x {nv} vertices)")
        uv = u[:3 * nv].reshape(nv, 3)
        data.update(displacement_real=uv.real, displacement_imag=uv.imag)
    group = np.full(mesh.nelements, -1, dtype=np.int32)
    names = sorted(k for k in (mesh.subdomains or {}) if not k.startswith("gmsh:"))
    for i, name in enumerate(names):
        group[np.asarray(mesh.subdomains[name])] = i
    out = meshio.Mesh(points, [("tetra", np.ascontiguousarray(mesh.t.T))], point_data=data,
                      cell_data={"volume_group": [group]})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out.write(path)
    return path
