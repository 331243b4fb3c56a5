"""On-disk mesh cache keyed by the build parameters and the gmsh version.

A mesh is rebuilt only when something that affects it changed: the builder, any of its
parameters, the gmsh version or :data:`CACHE_FORMAT`. Each entry is a ``.msh`` file and
a ``.json`` file with the parameters and the build report, both written atomically
(temporary file + rename, :mod:`geometry._files`), so a crashed or concurrent build never leaves a half-written
entry behind: the worst case is that two processes build the same mesh and one rename
wins.

The cache folder is ``$VIBROACOUSTIC_MESH_CACHE`` if set, else
``~/.cache/vibroacoustic/meshes``; every function also takes an explicit folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gmsh

from ._files import atomic_write

if TYPE_CHECKING:
    from .fluid import FluidDomain
    from .glider import GliderGeometry
    from .hull_glider import HullGlider
    from .rings import RingGeometry
    from .sizing import MeshSizing

__all__ = [
    "CACHE_FORMAT",
    "default_cache_dir",
    "mesh_cache_key",
    "cached_mesh",
    "cached_glider_mesh",
    "cached_ring_mesh",
]

logger = logging.getLogger(__name__)

#: Bumped whenever the builders change in a way the parameters do not capture.
CACHE_FORMAT = 3  # 2: meshes built with one gmsh thread (reproducible); 3: curved walls
#                  limited to FOLD_FRACTION sqrt(2 r t) (geometry.glider_mesh.fold_limit)


def default_cache_dir() -> Path:
    """``$VIBROACOUSTIC_MESH_CACHE`` or ``~/.cache/vibroacoustic/meshes``."""
    env = os.environ.get("VIBROACOUSTIC_MESH_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "vibroacoustic" / "meshes"


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__type__": type(value).__name__, **_plain(dataclasses.asdict(value))}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float):
        return float.hex(value)  # exact, so 0.1 and 0.1000000001 differ
    return value


#: Sizing fields that only shape the fluid and PML: a mesh without fluid ignores them, so
#: changing them must not give the structure a new mesh.
FLUID_SIZING_FIELDS = ("fluid_elements_per_wavelength", "fluid_order", "fluid_max_size",
                       "pml_layers")


def _structure_sizing(sizing: Any) -> dict[str, Any]:
    return {k: v for k, v in sizing.as_dict().items() if k not in FLUID_SIZING_FIELDS}


def mesh_cache_key(builder: str, params: Mapping[str, Any]) -> str:
    """Hex digest identifying a mesh: builder name, parameters, gmsh version, format."""
    payload = {
        "builder": builder,
        "params": _plain(params),
        "gmsh": gmsh.__version__,
        "format": CACHE_FORMAT,
    }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _write_json_atomic(path: Path, data: Mapping[str, Any]) -> None:
    with atomic_write(path) as fh:
        json.dump(data, fh, indent=2, sort_keys=True, default=repr)


def cached_mesh(
    builder: str,
    params: Mapping[str, Any],
    build: Callable[[Path], Any],
    cache_dir: str | os.PathLike[str] | None = None,
) -> Path:
    """Return the cached mesh for ``(builder, params)``, building it if needed.

    Parameters
    ----------
    builder : str
        Name of the builder (part of the key and of the file name).
    params : mapping
        Everything that determines the mesh (dataclasses are expanded).
    build : callable
        ``build(path)`` writes the mesh to ``path``; its return value (e.g. a
        :class:`~geometry.glider_mesh.MeshReport`) is stored in the ``.json`` sidecar.
    cache_dir : path-like, optional
        Cache folder (default :func:`default_cache_dir`).

    Returns
    -------
    pathlib.Path
        The ``.msh`` file.
    """
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    key = mesh_cache_key(builder, params)
    msh = folder / f"{builder}-{key[:20]}.msh"
    meta = msh.with_suffix(".json")
    if msh.exists() and meta.exists():
        logger.info("mesh cache hit: %s", msh)
        return msh
    logger.info("mesh cache miss: building %s", msh)
    report = build(msh)
    info = {
        "builder": builder,
        "key": key,
        "gmsh": gmsh.__version__,
        "format": CACHE_FORMAT,
        "params": _plain(params),
        "report": (dataclasses.asdict(report)
                   if dataclasses.is_dataclass(report) and not isinstance(report, type)
                   else repr(report)),
    }
    _write_json_atomic(meta, info)
    return msh


def cached_glider_mesh(
    glider: GliderGeometry | HullGlider | None = None,
    *,
    fluid: FluidDomain | None = None,
    sizing: str | MeshSizing = "coarse",
    cache_dir: str | os.PathLike[str] | None = None,
) -> Path:
    """:func:`geometry.glider_mesh.build_glider_mesh` through the cache
    (:func:`geometry.hull_glider_mesh.build_hull_glider_mesh` for a
    :class:`~geometry.hull_glider.HullGlider`).

    The three isolation configurations share one mesh, so there is one entry per
    geometry, fluid and sizing.
    """
    from .glider import GliderGeometry
    from .glider_mesh import build_glider_mesh
    from .sizing import sizing_preset

    glider = GliderGeometry() if glider is None else glider
    sizing = sizing_preset(sizing)
    params = {"glider": glider, "fluid": fluid,
              "sizing": sizing if fluid is not None else _structure_sizing(sizing)}
    if isinstance(glider, GliderGeometry):
        return cached_mesh(
            "glider" if fluid is None else "glider-fluid",
            params,
            lambda path: build_glider_mesh(path, glider, fluid=fluid, sizing=sizing),
            cache_dir,
        )
    from .hull_glider_mesh import build_hull_glider_mesh

    return cached_mesh(  # a HullGlider: its key holds the hull file's digest
        "hull-glider" if fluid is None else "hull-glider-fluid",
        params,
        lambda path: build_hull_glider_mesh(path, glider, fluid=fluid, sizing=sizing),
        cache_dir,
    )


def cached_ring_mesh(
    ring: RingGeometry,
    *,
    mesh_size: float | None = None,
    element_order: int = 2,
    cache_dir: str | os.PathLike[str] | None = None,
) -> Path:
    """:func:`geometry.rings.build_ring_mesh` through the cache."""
    from .rings import build_ring_mesh

    params = {"ring": ring, "mesh_size": mesh_size, "element_order": element_order}
    return cached_mesh(
        "ring",
        params,
        lambda path: build_ring_mesh(path, ring, mesh_size=mesh_size, element_order=element_order),
        cache_dir,
    )
