"""A parametric section of an autonomous underwater glider (AUG) with two ring isolators.

Layout (Liu et al. 2022, Figs. 2-5 and 14, simplified to what carries the load path
power system -> ring 1 -> battery -> ring 2 -> wing). The glider axis is ``x``; the
power module's front face is at ``x = 0``; the wing lies in the plane ``z = 0``::

        frame (pressure hull + end caps, outer radius R, wall t_h)
     ____________________________________________________________
    |  ________________________        ______[ring 2]_____       |
    | | power module  |[ring 1]|______|                   |      |  <- wing on +-y,
    | |_______________|[ring 1]|______|      battery      |      |     at ring 2
    |                          ^ sleeve|___________________|      |
    |____________________________________________________________|

* ``power_module`` (m_A): solid cylinder, radius ``r_A``, length ``L_A``.
* ``ring1``: O-ring around the aft end of the power module, thickness ``h1``, width ``b1``.
* ``battery`` (m_B): solid cylinder, radius ``r_B``, length ``L_B``, with a forward
  sleeve (a cup of wall ``t_s``) that holds ring 1 and leaves an axial gap ``g`` behind
  the power module.
* ``ring2``: C-ring around the battery, thickness ``h2``, width ``b2``, open by a gap angle
  at the bottom (``-z``).
* ``frame`` (with ``wing``: m_C): closed cylindrical hull section whose inner wall rests on
  ring 2, with an axial clearance ``c`` to the modules at both ends.
* ``wing``: two flat plates (chord, thickness, semi-span outboard of the hull), centred on
  ring 2 so that the instruments sit on the part the second stage protects.

The radial stack is fixed from the outside in, so the outer shape (and the fluid mesh
around it) does not change when a ring is made thicker: ``R_i = R - t_h``,
``r_B = R_i - h2``, ``r_bore = r_B - t_s``, ``r_A = r_bore - h1``.

Default dimensions: a 0.22 m hull diameter as in the Slocum (0.213 m) and Petrel-II
(0.22 m) gliders, a thin aluminium pressure hull (8 mm, of the order of the 6061-T6 hulls
rated for 200-1000 m), a 0.7 m modular section holding a buoyancy-engine module
(0.30 m) and a battery pack (0.40 m) — a 1.5-2 m glider has a few such sections — and a
wing of 0.15 m chord and 0.35 m semi-span outboard of the hull (about 0.9 m span, as on
Slocum/Seaglider class vehicles). Rings are a few mm thick and a few cm wide, the ranges
of Sec. 4.1 of the paper. The power module and battery are solid aluminium stand-ins:
their masses (about 15 and 30 kg; a lithium pack of this size weighs 20-30 kg) are of the order of real modules, and their stiffness
is far above the rings', which is the regime of the paper's lumped model.

All lengths are in metres.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING

import gmsh

from . import _validate as check
from . import names
from ._gmsh import GmshError, gmsh_session
from .rings import MIN_GAP_ANGLE, RingGeometry, add_ring

if TYPE_CHECKING:
    from .hull_glider import HullGlider

__all__ = [
    "GliderGeometry",
    "PartGeometry",
    "add_glider_volumes",
    "add_internal_volumes",
    "solid_properties",
    "part_geometry",
    "MIN_PART_SIZE",
]

#: Smallest radius or wall a derived dimension may have, m. Below it a part is a sliver
#: that no sensible mesh of this model resolves.
MIN_PART_SIZE = 0.002


@dataclass(frozen=True)
class GliderGeometry:
    """Dimensions of the glider section, m (angles in rad). Every field is validated.

    Parameters
    ----------
    hull_radius : float
        Outer radius ``R`` of the pressure hull (default 0.11).
    hull_thickness : float
        Hull wall ``t_h`` (default 0.008).
    end_cap_thickness : float
        Thickness of the two end caps (default 0.012).
    end_clearance : float
        Axial space ``c`` between the modules and each end cap (default 0.02).
    power_module_length : float
        ``L_A`` (default 0.30).
    battery_length : float
        ``L_B``, battery body behind its sleeve (default 0.40).
    battery_sleeve_thickness : float
        Wall ``t_s`` of the battery's forward sleeve around ring 1 (default 0.008).
    axial_gap : float
        Gap ``g`` between the power module's aft face and the bottom of the sleeve
        (default 0.01).
    ring1_thickness, ring1_width : float
        O-ring ``h1`` and ``b1`` (defaults 0.008, 0.04); ``b1 < L_A``.
    ring2_thickness, ring2_width : float
        C-ring ``h2`` and ``b2`` (defaults 0.010, 0.05).
    ring2_gap_angle : float
        Opening of the C-ring, rad, in ``[1 deg, 180 deg]`` (default 30 deg).
    ring2_position : float
        Centre of ring 2 as a fraction of the battery body length, in (0, 1) (default 0.5).
    wing_chord, wing_thickness, wing_span : float
        Chord, thickness and semi-span outboard of the hull (defaults 0.15, 0.010, 0.35).
    wing_offset : float
        Axial offset of the wing's mid-chord from the centre of ring 2 (default 0).
    """

    hull_radius: float = 0.11
    hull_thickness: float = 0.008
    end_cap_thickness: float = 0.012
    end_clearance: float = 0.02
    power_module_length: float = 0.30
    battery_length: float = 0.40
    battery_sleeve_thickness: float = 0.008
    axial_gap: float = 0.01
    ring1_thickness: float = 0.008
    ring1_width: float = 0.04
    ring2_thickness: float = 0.010
    ring2_width: float = 0.05
    ring2_gap_angle: float = math.radians(30.0)
    ring2_position: float = 0.5
    wing_chord: float = 0.15
    wing_thickness: float = 0.010
    wing_span: float = 0.35
    wing_offset: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "ring2_gap_angle":
                out = check.in_interval(f.name, value, MIN_GAP_ANGLE, math.pi)
            elif f.name == "ring2_position":
                out = check.in_interval(f.name, value, 0.0, 1.0, closed_low=False,
                                        closed_high=False)
            elif f.name == "wing_offset":
                out = check.real_number(f.name, value)
            else:
                out = check.positive(f.name, value)
            object.__setattr__(self, f.name, out)
        self._check_layout()

    # ---- derived dimensions -------------------------------------------------------
    @property
    def hull_inner_radius(self) -> float:
        """``R_i = R - t_h``, m."""
        return self.hull_radius - self.hull_thickness

    @property
    def battery_radius(self) -> float:
        """``r_B = R_i - h2``, m."""
        return self.hull_inner_radius - self.ring2_thickness

    @property
    def battery_bore_radius(self) -> float:
        """Inner radius of the battery sleeve ``r_bore = r_B - t_s``, m."""
        return self.battery_radius - self.battery_sleeve_thickness

    @property
    def power_module_radius(self) -> float:
        """``r_A = r_bore - h1``, m."""
        return self.battery_bore_radius - self.ring1_thickness

    @property
    def battery_start(self) -> float:
        """``x`` of the sleeve's front end, ``L_A - b1``, m."""
        return self.power_module_length - self.ring1_width

    @property
    def battery_body_start(self) -> float:
        """``x`` where the solid battery body begins, ``L_A + g``, m."""
        return self.power_module_length + self.axial_gap

    @property
    def battery_end(self) -> float:
        """``x`` of the battery's aft face, m."""
        return self.battery_body_start + self.battery_length

    @property
    def ring2_centre(self) -> float:
        """``x`` of the centre of ring 2, m."""
        return self.battery_body_start + self.ring2_position * self.battery_length

    @property
    def wing_centre(self) -> float:
        """``x`` of the wing's mid-chord, m."""
        return self.ring2_centre + self.wing_offset

    @property
    def hull_inner_extent(self) -> tuple[float, float]:
        """``x`` range of the hull's interior, m."""
        return -self.end_clearance, self.battery_end + self.end_clearance

    @property
    def hull_extent(self) -> tuple[float, float]:
        """``x`` range of the whole hull with its caps, m."""
        a, b = self.hull_inner_extent
        return a - self.end_cap_thickness, b + self.end_cap_thickness

    @property
    def ring1(self) -> RingGeometry:
        """The first-stage O-ring."""
        return RingGeometry(self.power_module_radius, self.ring1_thickness, self.ring1_width)

    @property
    def ring2(self) -> RingGeometry:
        """The second-stage C-ring."""
        return RingGeometry(
            self.battery_radius, self.ring2_thickness, self.ring2_width, self.ring2_gap_angle
        )

    @property
    def bounding_box(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Axis-aligned bounding box of the structure, ``(lower, upper)`` corners, m."""
        x0, x1 = self.hull_extent
        y = self.hull_radius + self.wing_span
        return (x0, -y, -self.hull_radius), (x1, y, self.hull_radius)

    @property
    def thin_walls(self) -> dict[str, float]:
        """Thickness of each part that is a thin aluminium wall carrying bending waves, m:
        the frame (hull wall ``t_h``) and the wing (its thickness). The power module and
        battery are solid bodies and the rings are bonded on both faces (their shear
        waves govern), so they are not listed. Used by mesh sizing and by the resolution
        check :func:`vibroacoustic.mesh.resolution.mesh_resolution`."""
        return {names.FRAME: self.hull_thickness, names.WING: self.wing_thickness}

    @property
    def section(self) -> GliderGeometry:
        """The dimensions of the section's parts: the geometry itself (a
        :class:`~geometry.hull_glider.HullGlider` gives the section it fitted to its
        hull)."""
        return self

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain dict (for caching and metadata)."""
        return asdict(self)

    # ---- consistency --------------------------------------------------------------
    def _check_layout(self) -> None:
        def fail(name: str, why: str) -> ValueError:
            return ValueError(f"{name}={getattr(self, name)!r} is not allowed: {why}")

        if self.hull_thickness >= self.hull_radius - MIN_PART_SIZE:
            raise fail("hull_thickness", f"must be < hull_radius={self.hull_radius} m")
        stack = (self.hull_thickness + self.ring2_thickness + self.battery_sleeve_thickness
                 + self.ring1_thickness + MIN_PART_SIZE)
        # the radial stack, every part named (it also keeps the battery, its bore and
        # the power module at least MIN_PART_SIZE in radius)
        if self.hull_radius < stack:
            raise fail(
                "hull_radius",
                f"the internals do not fit: hull_thickness {self.hull_thickness:.4g} + "
                f"ring2_thickness {self.ring2_thickness:.4g} + battery_sleeve_thickness "
                f"{self.battery_sleeve_thickness:.4g} + ring1_thickness "
                f"{self.ring1_thickness:.4g} + the smallest power module radius "
                f"{MIN_PART_SIZE:.4g} need >= {stack:.4g} m",
            )
        if self.ring1_width >= self.power_module_length:
            raise fail(
                "ring1_width",
                f"must be < power_module_length={self.power_module_length} m (ring 1 sits "
                f"on the power module)",
            )
        half = 0.5 * self.ring2_width
        if self.ring2_centre - half < self.battery_start or self.ring2_centre + half > self.battery_end:
            raise fail(
                "ring2_width",
                f"ring 2 at x = {self.ring2_centre - half:.4g}..{self.ring2_centre + half:.4g} m "
                f"overlaps the end of the battery (x = {self.battery_start:.4g}.."
                f"{self.battery_end:.4g} m); reduce it or move ring2_position",
            )
        w0 = self.wing_centre - 0.5 * self.wing_chord
        w1 = self.wing_centre + 0.5 * self.wing_chord
        h0, h1 = self.hull_extent
        if w0 < h0 or w1 > h1:
            raise fail(
                "wing_offset",
                f"the wing (x = {w0:.4g}..{w1:.4g} m) crosses the end of the hull "
                f"(x = {h0:.4g}..{h1:.4g} m)",
            )
        if self.wing_thickness >= self.hull_radius:
            raise fail("wing_thickness", f"must be < hull_radius={self.hull_radius} m")


@dataclass(frozen=True)
class PartGeometry:
    """Volume, centre of gravity and inertia per unit density of one part.

    A part of uniform density ``rho`` (kg/m^3) has mass ``rho * volume`` (kg) and inertia
    tensor ``rho * inertia_per_density`` (kg m^2); which material fills a part is the
    model's choice (:func:`vibroacoustic.models.isolation.part_properties`).

    Attributes
    ----------
    volume : float
        m^3.
    centre_of_gravity : tuple of float
        ``(x, y, z)`` of the centroid, m.
    inertia_per_density : tuple of tuple of float
        Inertia tensor about the centroid divided by the density, m^5.
    """

    volume: float
    centre_of_gravity: tuple[float, float, float]
    inertia_per_density: tuple[tuple[float, float, float], ...]


def add_internal_volumes(glider: GliderGeometry) -> dict[str, list[int]]:
    """Add the parts inside the hull to the current OCC model (not fragmented, not
    synced): power module, ring 1, battery with its sleeve and ring 2.

    Returns
    -------
    dict
        Volume name to OCC volume tags, one each.
    """
    occ = gmsh.model.occ
    g = glider
    vols: dict[str, list[int]] = {}
    vols[names.POWER_MODULE] = [
        occ.addCylinder(0.0, 0, 0, g.power_module_length, 0, 0, g.power_module_radius)
    ]
    vols[names.RING1] = [add_ring(g.ring1, g.battery_start)]
    body = occ.addCylinder(g.battery_start, 0, 0, g.battery_end - g.battery_start, 0, 0,
                           g.battery_radius)
    bore = occ.addCylinder(g.battery_start, 0, 0, g.battery_body_start - g.battery_start,
                           0, 0, g.battery_bore_radius)
    out, _ = occ.cut([(3, body)], [(3, bore)])
    vols[names.BATTERY] = [t for d, t in out if d == 3]
    vols[names.RING2] = [add_ring(g.ring2, g.ring2_centre - 0.5 * g.ring2_width)]
    if len(vols[names.BATTERY]) != 1:
        raise GmshError(f"building 'battery' gave {len(vols[names.BATTERY])} volumes, "
                        "expected 1")
    return vols


def add_glider_volumes(glider: GliderGeometry) -> dict[str, list[int]]:
    """Add the structural volumes to the current OCC model (not fragmented, not synced).

    Returns
    -------
    dict
        Volume name to OCC volume tags (the wing has two).
    """
    occ = gmsh.model.occ
    g = glider
    vols = add_internal_volumes(g)
    x0, x1 = g.hull_extent
    xi0, xi1 = g.hull_inner_extent
    shell = occ.addCylinder(x0, 0, 0, x1 - x0, 0, 0, g.hull_radius)
    cavity = occ.addCylinder(xi0, 0, 0, xi1 - xi0, 0, 0, g.hull_inner_radius)
    out, _ = occ.cut([(3, shell)], [(3, cavity)])
    vols[names.FRAME] = [t for d, t in out if d == 3]
    y = g.hull_radius + g.wing_span
    w0 = g.wing_centre - 0.5 * g.wing_chord
    plate = occ.addBox(w0, -y, -0.5 * g.wing_thickness, g.wing_chord, 2 * y, g.wing_thickness)
    tool = occ.addCylinder(x0 - 1.0, 0, 0, x1 - x0 + 2.0, 0, 0, g.hull_radius)
    out, _ = occ.cut([(3, plate)], [(3, tool)])
    vols[names.WING] = [t for d, t in out if d == 3]
    expected = {names.FRAME: 1, names.WING: 2}
    for name, n in expected.items():
        if len(vols[name]) != n:
            raise GmshError(f"building {name!r} gave {len(vols[name])} volumes, expected {n}")
    return vols


def part_geometry(glider: GliderGeometry | HullGlider) -> dict[str, PartGeometry]:
    """Volume, centroid and inertia per unit density of every structural part.

    Computed from the exact CAD solids (OpenCASCADE), not from a mesh; a part made of
    several solids (the wing's two plates) is summed, its inertia shifted to the part's
    centroid by the parallel-axis theorem.

    Parameters
    ----------
    glider : GliderGeometry or geometry.hull_glider.HullGlider
        The dimensions, or a user's hull with the section placed in it (its solids are
        the faceted hull's, :meth:`~geometry.hull_glider.HullGlider.part_geometry`).

    Returns
    -------
    dict
        Volume name (:data:`geometry.names.STRUCTURE_VOLUMES`) to :class:`PartGeometry`.
    """
    if not isinstance(glider, GliderGeometry):
        return glider.part_geometry()
    with gmsh_session("glider-properties"):
        vols = add_glider_volumes(glider)
        gmsh.model.occ.synchronize()
        return {name: solid_properties(tags) for name, tags in vols.items()}


def solid_properties(tags: list[int]) -> PartGeometry:
    """Volume, centroid and inertia per unit density of the OCC volumes ``tags`` taken as
    one part (synchronised model)."""
    vol = 0.0
    first = [0.0, 0.0, 0.0]
    second = [[0.0] * 3 for _ in range(3)]
    for t in tags:
        v = gmsh.model.occ.getMass(3, t)
        c = gmsh.model.occ.getCenterOfMass(3, t)
        j = gmsh.model.occ.getMatrixOfInertia(3, t)  # about the entity's own CoG
        vol += v
        for i in range(3):
            first[i] += v * c[i]
        # shift each piece's inertia to the origin (parallel axes), per unit density
        for i in range(3):
            for k in range(3):
                shift = (sum(cc * cc for cc in c) if i == k else 0.0) - c[i] * c[k]
                second[i][k] += j[3 * i + k] + v * shift
    cog = tuple(f / vol for f in first)
    inertia = tuple(
        tuple(
            second[i][k] - vol * ((sum(cc * cc for cc in cog) if i == k else 0.0)
                                  - cog[i] * cog[k])
            for k in range(3)
        )
        for i in range(3)
    )
    return PartGeometry(vol, cog, inertia)  # type: ignore[arg-type]
