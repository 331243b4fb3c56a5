"""Render a mesh's surfaces to PNG with matplotlib (off-screen, Agg; no pyplot state).

:func:`render_mesh_png` draws the named surface groups of a ``.msh`` file (by default
all structural surfaces; the fluid's spheres would hide the glider) as flat-shaded
triangles with their edges, one colour per group: an isometric view and a cutaway
(the half ``y <= centre``) that shows the rings, drive face and interior interfaces.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path

import meshio
import numpy as np

from . import names

__all__ = ["render_mesh_png", "DEFAULT_HIDDEN"]

logger = logging.getLogger(__name__)

#: Surface groups not drawn by default (they enclose the structure).
DEFAULT_HIDDEN: tuple[str, ...] = names.FLUID_SURFACES


def render_mesh_png(
    msh_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    groups: Sequence[str] | None = None,
    max_triangles: int = 60_000,
    dpi: int = 150,
    title: str | None = None,
) -> Path:
    """Draw the surface groups of a mesh file to a PNG.

    Parameters
    ----------
    msh_path : path-like
        A ``.msh`` with named surface groups (as written by :mod:`geometry`).
    png_path : path-like
        Output picture.
    groups : sequence of str, optional
        Surface groups to draw (default: all but :data:`DEFAULT_HIDDEN`; overlapping
        groups such as ``wing_front`` inside ``wet_surface`` are drawn once, in the colour
        of the most specific group).
    max_triangles : int, optional
        Draw at most this many triangles (a regular subsample beyond it).
    dpi : int, optional
        Resolution.
    title : str, optional
        Figure title (default: the file name and counts).

    Returns
    -------
    pathlib.Path
        ``png_path``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    raw = meshio.read(msh_path)
    ftype = "triangle6" if "triangle6" in raw.cells_dict else "triangle"
    available = [
        n for n, (_, d) in raw.field_data.items() if int(d) == 2 and not n.startswith("gmsh:")
    ]
    if groups is None:
        groups = [g for g in available if g not in DEFAULT_HIDDEN]
    missing = [g for g in groups if g not in available]
    if missing:
        raise ValueError(f"groups={list(groups)!r} is not allowed: {missing} not in {available}")
    # smaller groups last so that they win the colour of shared triangles
    sets = raw.cell_sets_dict
    by_size = sorted(groups, key=lambda g: -len(sets[g].get(ftype, [])))
    colour_of: dict[int, int] = {}
    for k, g in enumerate(by_size):
        for i in sets[g].get(ftype, []):
            colour_of[int(i)] = k
    idx = np.fromiter(colour_of.keys(), dtype=np.int64)
    col = np.fromiter(colour_of.values(), dtype=np.int64)
    if len(idx) > max_triangles:
        keep = np.linspace(0, len(idx) - 1, max_triangles).astype(np.int64)
        idx, col = idx[keep], col[keep]
    tri = raw.points[raw.cells_dict[ftype][idx, :3]]
    n_tet = sum(len(c.data) for c in raw.cells if c.type in ("tetra", "tetra10"))

    fig = Figure(figsize=(12, 5.5))
    FigureCanvasAgg(fig)
    palette = [
        "#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3",
        "#937860", "#da8bc3", "#8c8c8c", "#ccb974", "#64b5cd",
    ]
    lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * float((hi - lo).max())
    cut = tri[:, :, 1].mean(axis=1) <= centre[1]
    views = ((25, -60, "isometric", np.ones(len(tri), dtype=bool)),
             (20, 70, "cutaway: half y <= centre, seen from +y", cut))
    for k, (elev, azim, label, keep) in enumerate(views):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        faces = [palette[c % len(palette)] for c in col[keep]]
        poly = Poly3DCollection(tri[keep], facecolors=faces, edgecolors="k", linewidths=0.1)
        ax.add_collection3d(poly)
        for axis, c in zip("xyz", centre):
            getattr(ax, f"set_{axis}lim")(c - half, c + half)
            getattr(ax, f"set_{axis}label")(f"{axis} (m)")
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=elev, azim=azim)
        ax.set_title(label)
    handles = [Patch(color=palette[k % len(palette)], label=g) for k, g in enumerate(by_size)]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 5), fontsize=8)
    fig.suptitle(title or f"{Path(msh_path).name}: {n_tet} tetrahedra, {len(idx)} triangles drawn")
    png = Path(png_path)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=dpi)
    logger.info("rendered %s to %s", msh_path, png)
    return png
