"""O-ring and C-ring isolators: parameters, closed-form properties, gmsh builders.

A ring is an annulus about the ``x`` axis: inner radius ``r_i``, radial thickness ``h``
(outer radius ``r_o = r_i + h``) and axial width ``b``, the symbols of Liu et al. (2022),
Sec. 4.1. An O-ring is closed; a C-ring is open by a gap angle ``g`` centred on the ``-z``
direction (the bottom), so it spans the angle ``2 pi - g``. Its volume is

.. math:: V = \\tfrac{1}{2} (2\\pi - g) (r_o^2 - r_i^2)\\, b .

:func:`build_ring_mesh` meshes one ring on its own for the dynamic-stiffness study, with
the physical groups ``ring``, ``ring_inner``, ``ring_outer``, ``ring_sides`` and (C-ring)
``ring_gap_faces`` of :mod:`geometry.names`.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import gmsh

from . import _validate as check
from . import names
from ._gmsh import (
    GmshError,
    add_physical,
    bounding_box,
    gmsh_session,
    set_mesh_options,
    straighten_inverted_tetrahedra,
    write_msh,
)

__all__ = ["RingGeometry", "add_ring", "build_ring_mesh", "MIN_GAP_ANGLE"]

logger = logging.getLogger(__name__)

#: Smallest gap angle of a C-ring, rad (1 degree); below it the gap faces nearly touch and
#: the mesh would need needlessly small elements. ``0`` means an O-ring.
MIN_GAP_ANGLE = math.radians(1.0)


@dataclass(frozen=True)
class RingGeometry:
    """Dimensions of an O-ring (``gap_angle == 0``) or C-ring (``gap_angle > 0``).

    Parameters
    ----------
    inner_radius : float
        Inner radius ``r_i``, m (> 0).
    thickness : float
        Radial thickness ``h``, m (> 0).
    width : float
        Axial width ``b``, m (> 0).
    gap_angle : float, optional
        Opening of a C-ring, rad; ``0`` (default) for an O-ring, otherwise in
        ``[MIN_GAP_ANGLE, pi]``.
    """

    inner_radius: float
    thickness: float
    width: float
    gap_angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "inner_radius", check.positive("inner_radius", self.inner_radius))
        object.__setattr__(self, "thickness", check.positive("thickness", self.thickness))
        object.__setattr__(self, "width", check.positive("width", self.width))
        gap = check.real_number("gap_angle", self.gap_angle)
        if gap != 0.0:
            gap = check.in_interval("gap_angle", gap, MIN_GAP_ANGLE, math.pi)
        object.__setattr__(self, "gap_angle", gap)

    @property
    def outer_radius(self) -> float:
        """Outer radius ``r_o = r_i + h``, m."""
        return self.inner_radius + self.thickness

    @property
    def is_c_ring(self) -> bool:
        """Whether the ring is open (a C-ring)."""
        return self.gap_angle > 0.0

    @property
    def swept_angle(self) -> float:
        """Angle the ring spans, ``2 pi - g``, rad."""
        return 2.0 * math.pi - self.gap_angle

    @property
    def volume(self) -> float:
        """Closed-form volume ``(2 pi - g) (r_o^2 - r_i^2) b / 2``, m^3."""
        return 0.5 * self.swept_angle * (self.outer_radius**2 - self.inner_radius**2) * self.width

    @property
    def inner_area(self) -> float:
        """Area of the inner cylindrical surface ``(2 pi - g) r_i b``, m^2."""
        return self.swept_angle * self.inner_radius * self.width

    @property
    def outer_area(self) -> float:
        """Area of the outer cylindrical surface ``(2 pi - g) r_o b``, m^2."""
        return self.swept_angle * self.outer_radius * self.width


def add_ring(ring: RingGeometry, x0: float = 0.0) -> int:
    """Add a ring volume to the current OCC model, spanning ``x0 <= x <= x0 + b``.

    Must be called inside :func:`geometry._gmsh.gmsh_session`; does not synchronise.

    Returns
    -------
    int
        The OCC volume tag.
    """
    occ = gmsh.model.occ
    b = ring.width
    if not ring.is_c_ring:
        outer = occ.addCylinder(x0, 0.0, 0.0, b, 0.0, 0.0, ring.outer_radius)
        inner = occ.addCylinder(x0, 0.0, 0.0, b, 0.0, 0.0, ring.inner_radius)
        out, _ = occ.cut([(3, outer)], [(3, inner)])
        return out[0][1]
    # Revolve the (x, y) cross-section about +x: theta runs from +y towards +z, so the
    # ring covers theta in [0, 2 pi - g]; then rotate the gap's centre onto -z.
    rect = occ.addRectangle(x0, ring.inner_radius, 0.0, b, ring.thickness)
    dimtags = occ.revolve([(2, rect)], 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, ring.swept_angle)
    vols = [t for d, t in dimtags if d == 3]
    if len(vols) != 1:
        raise GmshError(f"revolving the C-ring section gave {len(vols)} volumes, expected 1")
    occ.rotate([(3, vols[0])], 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -0.5 * math.pi + 0.5 * ring.gap_angle)
    occ.remove([(2, rect)], recursive=True)
    return vols[0]


def classify_ring_surfaces(ring: RingGeometry, volume: int) -> dict[str, list[int]]:
    """Sort the bounding surfaces of a meshed-model ring volume into named groups.

    Uses bounding boxes: the inner/outer cylinders reach radius ``r_i`` / ``r_o``, the side
    faces have no extent in ``x``, and the remaining faces bound the gap.
    """
    tol = 1e-6 + 1e-5 * ring.outer_radius  # OCC pads bounding boxes by ~1e-7 m
    groups: dict[str, list[int]] = {
        names.RING_INNER: [],
        names.RING_OUTER: [],
        names.RING_SIDES: [],
        names.RING_GAP_FACES: [],
    }
    for _, s in gmsh.model.getBoundary([(3, volume)], oriented=False):
        x0, y0, z0, x1, y1, z1 = bounding_box(2, abs(s))
        reach = max(abs(y0), abs(y1), abs(z0), abs(z1))
        kind = gmsh.model.getType(2, abs(s))
        if x1 - x0 < tol:
            groups[names.RING_SIDES].append(abs(s))
        elif "Cylind" in kind and abs(reach - ring.inner_radius) < 0.5 * ring.thickness:
            groups[names.RING_INNER].append(abs(s))
        elif "Cylind" in kind:
            groups[names.RING_OUTER].append(abs(s))
        else:
            groups[names.RING_GAP_FACES].append(abs(s))
    if not ring.is_c_ring and groups[names.RING_GAP_FACES]:
        raise GmshError(f"O-ring has unexpected faces {groups[names.RING_GAP_FACES]}")
    if not ring.is_c_ring:
        del groups[names.RING_GAP_FACES]
    return groups


def build_ring_mesh(
    path: str | os.PathLike[str],
    ring: RingGeometry,
    *,
    mesh_size: float | None = None,
    element_order: int = 2,
) -> Path:
    """Mesh one ring on its own and write it to ``path`` (MSH 4.1).

    Parameters
    ----------
    path : path-like
        Output ``.msh`` file (written atomically).
    ring : RingGeometry
        The ring.
    mesh_size : float, optional
        Target element size, m. Default ``min(h, b) / 2``: two quadratic elements through
        the thickness, enough for the static stiffness of a bonded rubber layer.
    element_order : {1, 2}, optional
        Geometric order of the tetrahedra (2: curved ``tetra10``, the default).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    if mesh_size is None:
        mesh_size = 0.5 * min(ring.thickness, ring.width)
    mesh_size = check.positive("mesh_size", mesh_size)
    if element_order not in (1, 2):
        raise ValueError(f"element_order={element_order!r} is not allowed: must be 1 or 2")
    start = time.perf_counter()
    with gmsh_session("ring"):
        vol = add_ring(ring)
        gmsh.model.occ.synchronize()
        add_physical(3, [vol], names.RING)
        for name, tags in classify_ring_surfaces(ring, vol).items():
            add_physical(2, tags, name)
        set_mesh_options(size_min=0.2 * mesh_size, size_max=mesh_size, order=element_order,
                         curvature_elements=24)
        gmsh.model.mesh.generate(3)
        if element_order == 2:
            gmsh.model.mesh.setOrder(2)
            straighten_inverted_tetrahedra()
        out = write_msh(path)
    logger.info("ring mesh %s written in %.2f s", out, time.perf_counter() - start)
    return out
