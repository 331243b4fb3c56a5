"""Fluid domain and perfectly matched layer (PML) around a structure.

Shape: a sphere centred on the structure's bounding box, surrounded by a spherical PML
shell. A sphere is chosen because

* the radial PML stretch ``s(r) = 1 - i sigma(r) / omega`` is then the one whose
  behaviour is known in closed form (pulsating sphere, spherical shell: the validation
  ladder of ``DESIGN.md``), and outgoing waves meet the interface nearly at normal
  incidence once the clearance is a fair fraction of the body size;
* its surfaces are smooth (no edges or corners for the PML to reflect from).

The price is fluid volume around an elongated body, which is cheap because fluid
elements are large (``c / (f_max n_f)`` up to the preset's ``fluid_max_size``, 0.14 m
on the coarse preset) and graded down to the structural size only near the wet surface.

Clearance: the default 0.2 m between the structure's bounding box and the PML is about
a quarter of the glider section's length, so the evanescent near field of the hull and
wing modes has decayed by the time it reaches the layer, while the fluid stays within
about one wavelength of the body at 2 kHz in water (0.75 m).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import gmsh

from . import _validate as check
from ._gmsh import GmshError
from ._media import AcousticMedium

__all__ = ["SHAPES", "FluidDomain", "add_fluid_domain", "add_box_fluid_domain", "enclosing_sphere"]


#: Shapes of the fluid domain: a sphere with a spherical PML, or a box with a Cartesian one.
SHAPES = ("sphere", "box")


@dataclass(frozen=True)
class FluidDomain:
    """A fluid domain with a PML: a sphere and a spherical shell, or a box and a box shell.

    Parameters
    ----------
    material : AcousticMedium
        The fluid, e.g. :data:`vibroacoustic.materials.WATER`: anything with a ``name``,
        a ``density`` (kg/m^3) and a ``sound_speed`` (m/s). Only its sound speed shapes
        the mesh (the fluid's element size).
    clearance : float, optional
        Distance from the corners of the structure's bounding box to the fluid/PML
        interface (sphere), or from its faces (box), m (> 0, default 0.2). Ignored if
        ``radius`` is given.
    pml_thickness : float, optional
        Thickness of the PML shell, m (> 0, default 0.25).
    radius : float, optional
        Radius of the fluid/PML interface (sphere only), m. Must enclose the structure's
        bounding box.
    shape : {"sphere", "box"}, optional
        ``sphere`` (default): the spherical layer, exact down to 10 Hz with its
        Bayliss-Turkel termination; ``box``: the Cartesian layer of
        :mod:`vibroacoustic.physics.box_pml`, which hugs a flat or elongated body with far
        less fluid, for the band where the body is not compact (``docs/pml.md``).
    """

    material: AcousticMedium
    clearance: float = 0.2
    pml_thickness: float = 0.25
    radius: float | None = None
    shape: str = "sphere"

    def __post_init__(self) -> None:
        if not isinstance(self.material, AcousticMedium):
            raise ValueError(
                f"material={self.material!r} is not allowed: must be an acoustic medium with "
                f"a name, a density and a sound_speed (e.g. vibroacoustic.materials.WATER)"
            )
        check.positive("material.sound_speed", self.material.sound_speed)
        object.__setattr__(self, "clearance", check.positive("clearance", self.clearance))
        object.__setattr__(
            self, "pml_thickness", check.positive("pml_thickness", self.pml_thickness)
        )
        if self.shape not in SHAPES:
            raise ValueError(f"shape={self.shape!r} is not allowed: must be one of "
                             f"{list(SHAPES)}")
        if self.radius is not None:
            if self.shape != "sphere":
                raise ValueError(f"radius={self.radius!r} is not allowed with shape="
                                 f"{self.shape!r}: a box is set by its clearance")
            object.__setattr__(self, "radius", check.positive("radius", self.radius))

    def box(
        self, lower: tuple[float, float, float], upper: tuple[float, float, float]
    ) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Corners of the box fluid/PML interface around a bounding box, m."""
        gap = self.clearance
        return (tuple(float(a) - gap for a in lower), tuple(float(b) + gap for b in upper))

    def sphere(
        self, lower: tuple[float, float, float], upper: tuple[float, float, float]
    ) -> tuple[tuple[float, float, float], float]:
        """Centre and radius of the fluid/PML interface around a bounding box, m.

        Raises
        ------
        ValueError
            If ``radius`` was given and does not enclose the box (the structure would
            cross the fluid boundary).
        """
        centre, reach = enclosing_sphere(lower, upper)
        if self.radius is None:
            return centre, reach + self.clearance
        if self.radius <= reach:
            raise ValueError(
                f"radius={self.radius!r} is not allowed: the structure would cross the fluid "
                f"boundary; the sphere must enclose the structure's bounding box, which "
                f"reaches {reach:.4g} m from the centre {tuple(round(c, 6) for c in centre)}"
            )
        return centre, self.radius

    def as_dict(self) -> dict[str, object]:
        """The parameters as a plain dict (for caching and metadata)."""
        return asdict(self)


def enclosing_sphere(
    lower: tuple[float, float, float], upper: tuple[float, float, float]
) -> tuple[tuple[float, float, float], float]:
    """Centre of a box and its half diagonal (the radius of the sphere through its corners)."""
    centre = tuple(0.5 * (a + b) for a, b in zip(lower, upper))
    reach = 0.5 * math.dist(lower, upper)
    return centre, reach  # type: ignore[return-value]


def add_fluid_domain(
    domain: FluidDomain,
    envelope: list[int],
    lower: tuple[float, float, float],
    upper: tuple[float, float, float],
) -> tuple[list[int], list[int], tuple[tuple[float, float, float], float]]:
    """Add the fluid and PML volumes to the current OCC model (not synchronised).

    Parameters
    ----------
    domain : FluidDomain
        Fluid parameters.
    envelope : list of int
        OCC volumes whose union is the space the structure takes up (outer shape, cavities
        filled); they are consumed (cut out of the fluid and removed).
    lower, upper : tuple of float
        The structure's bounding box, m.

    Returns
    -------
    fluid, pml : list of int
        OCC volume tags.
    sphere : tuple
        ``(centre, radius)`` of the fluid/PML interface.
    """
    centre, radius = domain.sphere(lower, upper)
    occ = gmsh.model.occ
    cx, cy, cz = centre
    outer = occ.addSphere(cx, cy, cz, radius + domain.pml_thickness)
    inner = occ.addSphere(cx, cy, cz, radius)
    fluid_tags, pml_tags = _carve(outer, inner, envelope, "sphere")
    return fluid_tags, pml_tags, (centre, radius)


def _carve(outer: int, inner: int, envelope: list[int], shape: str
           ) -> tuple[list[int], list[int]]:
    """The PML (``outer`` minus ``inner``) and the fluid (``inner`` minus the structure's
    ``envelope``, consumed) as OCC volume tags, one each."""
    occ = gmsh.model.occ
    pml, _ = occ.cut([(3, outer)], [(3, inner)], removeTool=False)
    fluid, _ = occ.cut([(3, inner)], [(3, t) for t in envelope])
    fluid_tags = [t for d, t in fluid if d == 3]
    pml_tags = [t for d, t in pml if d == 3]
    if len(pml_tags) != 1 or len(fluid_tags) != 1:
        raise GmshError(
            f"fluid construction gave {len(fluid_tags)} fluid and {len(pml_tags)} PML volumes; "
            f"expected one each (does the structure cross the fluid {shape}?)"
        )
    return fluid_tags, pml_tags


def add_box_fluid_domain(
    envelope: list[int],
    lower: tuple[float, float, float],
    upper: tuple[float, float, float],
    *,
    clearance: float,
    pml_thickness: float,
) -> tuple[list[int], list[int], tuple[tuple[float, ...], tuple[float, ...]]]:
    """Add a box of fluid and a box-shell PML (a Cartesian layer,
    :class:`vibroacoustic.physics.box_pml.BoxPMLProfile`) to the current OCC model (not
    synchronised).

    Parameters
    ----------
    envelope : list of int
        OCC volumes whose union is the space the structure takes up; consumed.
    lower, upper : tuple of float
        The structure's bounding box, m.
    clearance : float
        Distance from that box to the fluid/PML interface on every side, m (> 0).
    pml_thickness : float
        The layer's thickness on every side, m (> 0).

    Returns
    -------
    fluid, pml : list of int
        OCC volume tags.
    box : tuple
        ``(lower, upper)`` corners of the fluid/PML interface, m.
    """
    gap = check.positive("clearance", clearance)
    thick = check.positive("pml_thickness", pml_thickness)
    lo = tuple(float(a) - gap for a in lower)
    hi = tuple(float(b) + gap for b in upper)
    occ = gmsh.model.occ
    size = [b - a for a, b in zip(lo, hi)]
    inner = occ.addBox(*lo, *size)
    outer = occ.addBox(*(a - thick for a in lo), *(s + 2 * thick for s in size))
    fluid_tags, pml_tags = _carve(outer, inner, envelope, "box")
    return fluid_tags, pml_tags, (lo, hi)
