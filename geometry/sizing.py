"""Element sizes from the physics: wavelengths at the highest frequency of interest.

Fluid
    ``h_f = c / (f_max n_f)`` with ``n_f`` elements per acoustic wavelength; ``n_f`` is
    chosen for the element order (a quadratic element resolves a wave with about half the
    elements a linear one needs for the same phase error).
Structure
    For each part, the shortest of the shear wavelength ``c_s / f_max`` and the bending
    wavelength of a plate of the part's thinnest wall ``t``,

    .. math:: \\lambda_b = 2\\pi \\left(\\frac{D}{\\rho t}\\right)^{1/4} \\omega^{-1/2},
              \\qquad D = \\frac{E t^3}{12 (1 - \\nu^2)},

    divided by ``n_s`` elements per wavelength. A thin part is not refined below
    ``thin_floor * t`` (with quadratic elements one or two elements through the wall carry
    bending), nor below ``min_size``; no element is larger than ``max_size``.

Materials enter only through these wave speeds: any object with the attributes of
:class:`ElasticMedium` (density, Young's modulus, Poisson ratio, shear wave speed) or
:class:`AcousticMedium` (density, sound speed), such as
:class:`vibroacoustic.materials.SolidMaterial` and ``FluidMaterial``, or a
:class:`SizingSolid` of plain numbers.

Presets (:data:`PRESETS`):

``coarse``
    Regression tests and quick studies: the structure at 500 Hz, 3 elements per
    wavelength, structural elements of at most 8 cm and straight-sided (linear-geometry)
    tetrahedra; fluid elements of at most 14 cm, which in water resolves the whole band
    with the quadratic fluid (at 2 kHz, 90 % of the glider mesh's fluid edges are
    shorter than 0.233 m, 3.2 per wavelength; the longest, 0.30 m, gives 2.5), so the
    coupled glider model (quadratic structure and fluid) has about 44 k DOF. Air's
    wavelength is 4.4 times shorter: the same mesh resolves air to about 450 Hz only.
    Straight sides are needed
    at this size: a curved element much larger than ``sqrt(2 r t)`` folds over the 8 mm
    hull; the price is polygonal cylinders (3-4 % less volume and mass with 12
    segments a turn; :func:`geometry.glider.part_geometry` gives the exact volumes).
``reference``
    The studies: 2 kHz (the paper's band), 5 per wavelength with quadratic elements.
``fine``
    Convergence checks: 2 kHz, 8 per wavelength.
``default``
    Sized for 2 kHz at a cost the studies can afford (:class:`GradedSizing`), rule by
    material and wave type: rubber shear waves in the rings (``c_s / (f n_r)``, 7.7 mm
    for 27.6 mm waves: about one element through the 8-10 mm rings), plate bending in
    the aluminium hull and wing (``lambda_b / 4.5``, the hull at its curved-wall limit
    34 mm), water's wavelength in the fluid (0.12 m, graded up from the wet surface), the
    solid modules up to 8 cm; curved (order-2) elements everywhere (exact volumes; none
    folds, the curved-wall limit sees to it), and the aluminium coarsening away from the
    rings. Measured: 90.6 k unknowns in vacuo, 130.5 k in water. Judged element by
    element (:mod:`vibroacoustic.mesh.resolution`, 3 P2 elements per wavelength on the
    longest edge) the aluminium is resolved to 3.4-5.0 kHz, the water to 1.7 kHz (set by
    the PML; 1.95 kHz inside it) and the damped rubber (its modulus at each frequency) to
    1.9 kHz (ring 2); with the static rubber modulus to 1.3 kHz: every rubber element
    at 2 kHz would then need two elements through the ring, over 220 k unknowns. How
    far its band results are from ``reference`` is in ``docs/mesh_convergence.md``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Self, TypedDict, Unpack

from . import _validate as check
from ._media import AcousticMedium, ElasticMedium, SizingSolid

__all__ = [
    "ElasticMedium",
    "AcousticMedium",
    "SizingSolid",
    "MeshSizing",
    "GradedSizing",
    "PRESETS",
    "sizing_preset",
    "bending_wavelength",
    "bending_frequency",
    "structural_wavelength",
    "structural_element_size",
    "fluid_element_size",
    "fluid_and_pml_sizes",
]


@dataclass(frozen=True)
class MeshSizing:
    """How fine to mesh.

    Parameters
    ----------
    f_max : float
        Highest frequency the mesh must resolve, Hz (> 0).
    fluid_elements_per_wavelength : float
        ``n_f`` (> 0).
    structure_elements_per_wavelength : float
        ``n_s`` (> 0).
    fluid_order : {1, 2}
        Element order the fluid will be solved with (recorded; it does not change the
        geometric order of the mesh).
    min_size, max_size : float
        Bounds on every structural element size, m (``0 < min_size <= max_size``).
    fluid_max_size : float
        Largest fluid (and PML) element, m (>= ``min_size``).
    thin_floor : float
        Fraction of a part's wall thickness below which it is not refined (> 0).
    curvature_elements : int
        Elements per full turn of a curved edge (>= 6).
    pml_layers : int
        Elements across the PML (>= 1).
    element_order : {1, 2}
        Geometric order of the mesh (2: curved ``tetra10``, exact cylinder volumes).
    """

    f_max: float
    fluid_elements_per_wavelength: float
    structure_elements_per_wavelength: float
    fluid_order: int = 1
    min_size: float = 0.004
    max_size: float = 0.05
    fluid_max_size: float = 0.5
    thin_floor: float = 0.5
    curvature_elements: int = 12
    pml_layers: int = 2
    element_order: int = 2

    def __post_init__(self) -> None:
        for name in ("f_max", "fluid_elements_per_wavelength",
                     "structure_elements_per_wavelength", "min_size", "max_size", "fluid_max_size",
                     "thin_floor"):
            object.__setattr__(self, name, check.positive(name, getattr(self, name)))
        if self.min_size > self.max_size:
            raise ValueError(
                f"min_size={self.min_size!r} is not allowed: must be <= max_size={self.max_size!r}"
            )
        if self.min_size > self.fluid_max_size:
            raise ValueError(
                f"fluid_max_size={self.fluid_max_size!r} is not allowed: must be >= "
                f"min_size={self.min_size!r}"
            )
        for name, allowed in (("fluid_order", (1, 2)), ("element_order", (1, 2))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name}={getattr(self, name)!r} is not allowed: must be 1 or 2")
        if not isinstance(self.curvature_elements, int) or self.curvature_elements < 6:
            raise ValueError(
                f"curvature_elements={self.curvature_elements!r} is not allowed: must be an "
                f"integer >= 6"
            )
        if not isinstance(self.pml_layers, int) or self.pml_layers < 1:
            raise ValueError(
                f"pml_layers={self.pml_layers!r} is not allowed: must be an integer >= 1"
            )

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain dict (for caching and metadata)."""
        return asdict(self)

    def with_(self, **changes: Unpack[MeshSizingChanges]) -> Self:
        """A copy with some fields changed (validated again); a :class:`GradedSizing`
        also takes its own fields."""
        return replace(self, **changes)


class MeshSizingChanges(TypedDict, total=False):
    """The fields of :class:`MeshSizing` that :meth:`MeshSizing.with_` may change."""

    f_max: float
    fluid_elements_per_wavelength: float
    structure_elements_per_wavelength: float
    fluid_order: int
    min_size: float
    max_size: float
    fluid_max_size: float
    thin_floor: float
    curvature_elements: int
    pml_layers: int
    element_order: int


@dataclass(frozen=True)
class GradedSizing(MeshSizing):
    """:class:`MeshSizing` with a rule per material and wave type, and graded sizes.

    The glider builder (:func:`geometry.glider_mesh.glider_element_sizes`) sizes each part
    for the wave that is shortest in it at ``f_max``:

    * the rubber rings for shear waves, ``c_s / (f_max n_r)`` with ``n_r`` =
      ``rubber_elements_per_wavelength``, and at most ``t / n_t`` with ``n_t`` =
      ``ring_thickness_elements`` elements through the ring thickness ``t``;
    * the aluminium walls (hull, wing) and modules for plate bending of their thinnest wall
      (:func:`bending_wavelength`) with ``structure_elements_per_wavelength``;
    * the fluid for its wavelength with ``fluid_elements_per_wavelength``.

    The ``n`` here are *target* sizes: gmsh's tetrahedra have longest edges of about
    1.5-1.8 times the target (measured on the glider), and the resolution check
    (:mod:`vibroacoustic.mesh.resolution`) judges each element by its longest edge.
    Curved walls are limited to a fraction of ``sqrt(2 r t)`` (the size whose chord sagitta
    is a quarter of the wall) so that curved elements do not fold; the battery's thin
    sleeve gets that limit in a box around it while the solid body behind it stays
    coarse. Away from the rings the aluminium coarsens linearly, ``h(d) = h_ring +
    grading d`` at distance ``d`` (m) from a ring surface, up to the part's own size.

    Parameters
    ----------
    rubber_elements_per_wavelength : float
        ``n_r``, target elements per rubber shear wavelength (> 0).
    ring_thickness_elements : float
        ``n_t``, elements through a ring's radial thickness (> 0).
    grading : float
        Size gain per unit distance from the rings into the aluminium (> 0). Measured on
        the glider (default preset otherwise): 0.5 gave 141 k structural unknowns, 1.0
        112 k, 3.0 91 k; the interfaces carry the rings' size either way (the meshes
        are conforming), the grading only sets how fast the aluminium coarsens behind.
    """

    rubber_elements_per_wavelength: float = 3.0
    ring_thickness_elements: float = 1.0
    grading: float = 3.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("rubber_elements_per_wavelength", "ring_thickness_elements", "grading"):
            object.__setattr__(self, name, check.positive(name, getattr(self, name)))


#: Named presets; see the module docstring for the reasoning.
PRESETS: dict[str, MeshSizing] = {
    "coarse": MeshSizing(
        f_max=500.0,
        fluid_elements_per_wavelength=3.0,
        structure_elements_per_wavelength=3.0,
        fluid_order=2,
        min_size=0.006,
        max_size=0.08,
        fluid_max_size=0.14,
        curvature_elements=12,
        pml_layers=1,
        element_order=1,
    ),
    "reference": MeshSizing(
        f_max=2000.0,
        fluid_elements_per_wavelength=5.0,
        structure_elements_per_wavelength=5.0,
        fluid_order=2,
        min_size=0.004,
        max_size=0.03,
        fluid_max_size=0.15,
        curvature_elements=16,
        pml_layers=3,
    ),
    "fine": MeshSizing(
        f_max=2000.0,
        fluid_elements_per_wavelength=8.0,
        structure_elements_per_wavelength=8.0,
        fluid_order=2,
        min_size=0.003,
        max_size=0.02,
        fluid_max_size=0.1,
        curvature_elements=24,
        pml_layers=4,
    ),
    "default": GradedSizing(
        f_max=2000.0,
        fluid_elements_per_wavelength=5.0,
        structure_elements_per_wavelength=4.5,
        fluid_order=2,
        min_size=0.004,
        max_size=0.08,
        fluid_max_size=0.12,
        curvature_elements=8,
        pml_layers=2,
        rubber_elements_per_wavelength=3.6,
        ring_thickness_elements=1.0,
        grading=3.0,
    ),
}


def sizing_preset(name: str | MeshSizing) -> MeshSizing:
    """Return the preset called ``name`` (or ``name`` itself if it is a :class:`MeshSizing`)."""
    if isinstance(name, MeshSizing):
        return name
    if name not in PRESETS:
        raise ValueError(f"sizing={name!r} is not allowed: must be one of {sorted(PRESETS)}")
    return PRESETS[name]


def bending_wavelength(material: ElasticMedium, thickness: float, frequency: float) -> float:
    """Bending (flexural) wavelength of a thin plate, m.

    Parameters
    ----------
    material : ElasticMedium
        Plate material (density, Young's modulus and Poisson ratio), e.g. a
        :class:`vibroacoustic.materials.SolidMaterial`.
    thickness : float
        Plate thickness ``t``, m.
    frequency : float
        Frequency, Hz.
    """
    t = check.positive("thickness", thickness)
    f = check.positive("frequency", frequency)
    nu = material.poisson_ratio
    d = material.youngs_modulus * t**3 / (12.0 * (1.0 - nu * nu))
    omega = 2.0 * math.pi * f
    return 2.0 * math.pi * (d / (material.density * t)) ** 0.25 / math.sqrt(omega)


def bending_frequency(material: ElasticMedium, thickness: float, wavelength: float) -> float:
    """Frequency at which a thin plate's bending wavelength is ``wavelength``, Hz.

    The inverse of :func:`bending_wavelength`:

    .. math:: f = \\frac{2\\pi}{\\lambda^2} \\sqrt{\\frac{D}{\\rho t}},
              \\qquad D = \\frac{E t^3}{12 (1 - \\nu^2)}.

    Parameters
    ----------
    material : ElasticMedium
        Plate material.
    thickness : float
        Plate thickness ``t``, m (> 0).
    wavelength : float
        Bending wavelength ``lambda``, m (> 0).
    """
    t = check.positive("thickness", thickness)
    lam = check.positive("wavelength", wavelength)
    nu = material.poisson_ratio
    d = material.youngs_modulus * t**3 / (12.0 * (1.0 - nu * nu))
    return 2.0 * math.pi * math.sqrt(d / (material.density * t)) / lam**2


def structural_wavelength(material: ElasticMedium, thickness: float, frequency: float) -> float:
    """Shortest of the shear and plate-bending wavelengths of a part of wall ``thickness``
    (m) at ``frequency`` (Hz), m."""
    shear = material.shear_wave_speed / check.positive("frequency", frequency)
    return min(shear, bending_wavelength(material, thickness, frequency))


def structural_element_size(
    material: ElasticMedium,
    thickness: float,
    sizing: MeshSizing,
    *,
    elements_per_wavelength: float | None = None,
    thickness_elements: float | None = None,
) -> float:
    """Element size for a part of wall ``thickness`` made of ``material``, m.

    ``lambda / n`` with ``lambda`` the shortest of the shear and bending wavelengths at
    ``sizing.f_max`` (:func:`structural_wavelength`) and ``n`` = ``elements_per_wavelength``
    (default ``sizing.structure_elements_per_wavelength``); with ``thickness_elements``
    also at most ``thickness / thickness_elements``. Bounded below by
    ``sizing.thin_floor * thickness`` and ``sizing.min_size``, above by ``sizing.max_size``.
    """
    n = (sizing.structure_elements_per_wavelength if elements_per_wavelength is None
         else check.positive("elements_per_wavelength", elements_per_wavelength))
    h = structural_wavelength(material, thickness, sizing.f_max) / n
    if thickness_elements is not None:
        h = min(h, thickness / check.positive("thickness_elements", thickness_elements))
    h = max(h, sizing.thin_floor * thickness, sizing.min_size)
    return min(h, sizing.max_size)


def fluid_element_size(fluid: AcousticMedium, sizing: MeshSizing) -> float:
    """Element size in the fluid of sound speed ``fluid.sound_speed`` (m/s),
    ``c / (f_max n_f)`` within the bounds, m."""
    h = fluid.sound_speed / (sizing.f_max * sizing.fluid_elements_per_wavelength)
    return min(max(h, sizing.min_size), sizing.fluid_max_size)


def fluid_and_pml_sizes(fluid: AcousticMedium, pml_thickness: float,
                        sizing: MeshSizing) -> tuple[float, float]:
    """Element sizes of the fluid (:func:`fluid_element_size`) and of a PML ``pml_thickness``
    thick (m): ``pml_layers`` elements through it, no larger than the fluid's nor smaller
    than ``min_size``, m."""
    h_fluid = fluid_element_size(fluid, sizing)
    return h_fluid, min(h_fluid, max(pml_thickness / sizing.pml_layers, sizing.min_size))
