"""A gmsh session that is always finalised, with gmsh's messages routed to :mod:`logging`.

Only one gmsh session can be open in a process (gmsh keeps global state), so
:func:`gmsh_session` refuses to nest. Everything that talks to gmsh in this package goes
through it.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

import gmsh

from ._files import atomic_path

__all__ = [
    "GmshError",
    "gmsh_session",
    "write_msh",
    "add_physical",
    "bounding_box",
    "straighten_inverted_tetrahedra",
    "boundary_surfaces",
    "set_mesh_options",
]

logger = logging.getLogger(__name__)


class GmshError(RuntimeError):
    """gmsh failed (it raised, or produced an unusable model)."""


def _forward_messages() -> None:
    for line in gmsh.logger.get():
        if line.startswith("Error"):
            logger.error("gmsh: %s", line)
        elif line.startswith("Warning"):
            logger.warning("gmsh: %s", line)
        else:
            logger.debug("gmsh: %s", line)


@contextlib.contextmanager
def gmsh_session(model_name: str, *, threads: int = 1) -> Iterator[None]:
    """Open a gmsh session with the OCC kernel; finalise it on exit, also on errors.

    Parameters
    ----------
    model_name : str
        Name of the gmsh model that is added.
    threads : int, optional
        ``General.NumThreads`` (gmsh's meshing threads). The default 1 makes meshes
        reproducible: with 2 threads two builds of the coarse glider gave 1382 and 1383
        nodes, with 1 thread every build was identical (and took 0.5 s).

    Raises
    ------
    GmshError
        If a gmsh session is already open in this process, or gmsh raises inside the
        block (the original exception is chained).
    """
    if gmsh.isInitialized():
        raise GmshError(
            "a gmsh session is already open in this process; gmsh keeps global state, so "
            "sessions cannot be nested"
        )
    gmsh.initialize(["vibroacoustic"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", int(threads))
        gmsh.logger.start()
        gmsh.model.add(model_name)
        try:
            yield
        except Exception as exc:  # gmsh raises plain Exception
            if isinstance(exc, (ValueError, GmshError)):
                raise
            raise GmshError(f"gmsh failed while building {model_name!r}: {exc}") from exc
    finally:
        try:
            _forward_messages()
            gmsh.logger.stop()
        finally:
            gmsh.finalize()


def set_mesh_options(
    *,
    size_min: float,
    size_max: float,
    order: int,
    curvature_elements: int = 16,
) -> None:
    """Set the global mesh options used by every builder of this package.

    Parameters
    ----------
    size_min, size_max : float
        Smallest and largest element size, m.
    order : int
        Geometric order of the elements (1: ``tetra``, 2: ``tetra10`` with curved edges).
    curvature_elements : int, optional
        Elements per full turn of a curved edge (``Mesh.MeshSizeFromCurvature``).
    """
    gmsh.option.setNumber("Mesh.MeshSizeMin", size_min)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size_max)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", curvature_elements)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay for surfaces
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay (robust, threads with HXT=10)
    gmsh.option.setNumber("Mesh.ElementOrder", order)
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
    gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)  # see straighten_inverted_tetrahedra


def write_msh(path: str | os.PathLike[str]) -> Path:
    """Write the current mesh as MSH 4.1 (binary, physical groups only), atomically.

    The file is first written to a temporary name in the same folder and then renamed
    (:func:`geometry._files.atomic_path`), so a reader never sees a half-written mesh.
    """
    path = Path(path)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    with atomic_path(path, suffix=".tmp.msh") as tmp:  # gmsh picks the format from the name
        gmsh.write(str(tmp))
    return path


def add_physical(dim: int, tags: Iterable[int], name: str) -> int:
    """Add a named physical group of entities ``tags`` of dimension ``dim``."""
    tags = sorted(set(int(t) for t in tags))
    if not tags:
        raise GmshError(f"physical group {name!r} (dim {dim}) would be empty")
    return gmsh.model.addPhysicalGroup(dim, tags, name=name)


def boundary_surfaces(volumes: Iterable[int]) -> set[int]:
    """Tags of the surfaces that bound any of the given volumes (unoriented)."""
    out: set[int] = set()
    for v in volumes:
        for dim, tag in gmsh.model.getBoundary([(3, v)], combined=False, oriented=False):
            out.add(abs(tag))
    return out


def bounding_box(dim: int, tag: int) -> tuple[float, float, float, float, float, float]:
    """``(xmin, ymin, zmin, xmax, ymax, zmax)`` of an entity, m."""
    return tuple(gmsh.model.getBoundingBox(dim, tag))


def straighten_inverted_tetrahedra(max_passes: int = 4) -> int:
    """Make curved ``tetra10`` elements with a non-positive Jacobian straight-sided.

    Inverted elements are first handed to gmsh's high-order optimiser, which occasionally
    leaves a thin curved element inverted; moving its edge nodes back to the edge midpoints gives a valid straight-sided element (a
    local geometric error of the order of the curvature sagitta, below 1 % of the
    element size here). Returns the number of elements straightened.

    Raises
    ------
    GmshError
        If elements are still inverted afterwards.
    """
    import numpy as np

    types = gmsh.model.mesh.getElementTypes(3)
    if 11 not in types:  # 11: 10-node tetrahedron
        return 0
    tags, nodes = gmsh.model.mesh.getElementsByType(11)
    if len(tags) == 0:
        return 0
    q = np.asarray(gmsh.model.mesh.getElementQualities(tags, "minDetJac"))
    if np.any(q <= 0.0):
        logger.info("%d curved tetrahedra inverted; running gmsh's high-order optimiser",
                    int((q <= 0).sum()))
        gmsh.model.mesh.optimize("HighOrder")
    conn = np.asarray(nodes, dtype=np.int64).reshape(-1, 10)
    edges = ((0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3))  # gmsh order of nodes 4..9
    done: set[int] = set()
    for _ in range(max_passes):
        q = np.asarray(gmsh.model.mesh.getElementQualities(tags, "minDetJac"))
        bad = np.flatnonzero(q <= 0.0)
        if bad.size == 0:
            break
        for e in bad:
            for k, (a, b) in enumerate(edges):
                xa = np.asarray(gmsh.model.mesh.getNode(int(conn[e, a]))[0])
                xb = np.asarray(gmsh.model.mesh.getNode(int(conn[e, b]))[0])
                gmsh.model.mesh.setNode(int(conn[e, 4 + k]), (0.5 * (xa + xb)).tolist(), [])
        done.update(int(e) for e in bad)
    else:
        q = np.asarray(gmsh.model.mesh.getElementQualities(tags, "minDetJac"))
        if np.any(q <= 0.0):
            raise GmshError(
                f"{int((q <= 0).sum())} quadratic tetrahedra remain inverted after "
                f"straightening {len(done)}; use a finer mesh or element_order=1"
            )
    if done:
        logger.info("straightened %d of %d curved tetrahedra that were inverted",
                    len(done), len(tags))
    return len(done)
