"""Isolation configurations of the glider: which material fills each structural part.

The glider mesh (:func:`geometry.glider_mesh.build_glider_mesh`) is the same for every
configuration; a configuration only says which ring volumes are rubber. The others are
the structure's material (aluminium in the paper), i.e. the ring is rigidly bonded:

================  =====================  ==============================================
configuration     rubber rings           meaning
================  =====================  ==============================================
``none``          (none)                 reference: both rings aluminium
``single_stage``  ``ring1``              O-ring between power module and battery
``two_stage``     ``ring1``, ``ring2``   also the C-ring between battery and frame
================  =====================  ==============================================

The rubber is :data:`~vibroacoustic.materials.DAMPED_RUBBER` by default (Table 1's rubber
with its frequency-dependent complex modulus, a fractional Zener law); the paper's
undamped :data:`~vibroacoustic.materials.RUBBER` is ``material_map(..., rubber=RUBBER)``.

Buoyancy
    With all parts aluminium (the paper's densities, ``buoyancy="paper"``) the glider
    section weighs 63.1 kg (aluminium rings; 62.4 kg with two rubber rings) but displaces
    only 0.03047 m^3, 30.5 kg of water (:func:`displaced_volume`): it would sink. A real
    glider trims to neutral buoyancy, its power module and battery being housings of
    cells, electronics and air, far lighter than solid aluminium. By default
    (``buoyancy="neutral"``) these two parts are an *equivalent solid*: the structure's
    stiffness (``E``, ``nu``) with the effective density
    :data:`NEUTRAL_MODULE_DENSITY` = 778.1 kg/m^3, chosen so that the section with
    aluminium rings weighs what it displaces of :data:`~vibroacoustic.materials.WATER`
    (1000 kg/m^3): power module 4.24 kg (15.1 kg in aluminium), battery 8.45 kg (30.2 kg),
    the section 30.5 kg (30.2 and 29.7 kg with one and two rubber rings, 0.9 and 2.4 %
    light). :func:`neutral_module_density` recomputes it for other dimensions.

:data:`ISOLATION_CONFIGURATIONS` is the one registry of these names: adding a stage (a
third ring volume in :mod:`geometry.names`) is one more entry there; :data:`CONFIGURATIONS`
lists the names in order. Insertion losses are taken against
:data:`REFERENCE_CONFIGURATION`.

:func:`part_properties` turns the CAD parts' volumes, centroids and inertia per unit
density (:func:`geometry.glider.part_geometry`) into masses and inertia tensors with the
densities of a configuration's materials.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from geometry import names
from geometry.glider import GliderGeometry, part_geometry

from .. import _validate as check
from ..materials import (ALUMINIUM, DAMPED_ALUMINIUM, DAMPED_RUBBER, WATER, FluidMaterial,
                         SolidMaterial)

if TYPE_CHECKING:
    from geometry.hull_glider import HullGlider

__all__ = [
    "ISOLATION_CONFIGURATIONS",
    "CONFIGURATIONS",
    "REFERENCE_CONFIGURATION",
    "BUOYANCY",
    "MODULE_VOLUMES",
    "NEUTRAL_MODULE_DENSITY",
    "PartProperties",
    "check_configurations",
    "displaced_volume",
    "material_map",
    "module_material",
    "neutral_module_density",
    "part_properties",
]

#: Isolation configuration name to the ring volumes that are rubber in it (the other
#: structural volumes are the structure's material). All share one mesh.
ISOLATION_CONFIGURATIONS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "none": (),
    "single_stage": (names.RING1,),
    "two_stage": (names.RING1, names.RING2),
})

#: The configuration names, in the registry's order.
CONFIGURATIONS: tuple[str, ...] = tuple(ISOLATION_CONFIGURATIONS)

#: The configuration without isolators, the reference of insertion losses.
REFERENCE_CONFIGURATION = "none"

#: Buoyancy choices of :func:`material_map`: ``neutral`` (the modules an equivalent solid
#: of :data:`NEUTRAL_MODULE_DENSITY`) or ``paper`` (every part the structure's material).
BUOYANCY = ("neutral", "paper")
#: The parts that take the equivalent density with ``buoyancy="neutral"``.
MODULE_VOLUMES: tuple[str, ...] = (names.POWER_MODULE, names.BATTERY)
#: Effective density of the power module and the battery that makes the default glider
#: section neutrally buoyant in :data:`~vibroacoustic.materials.WATER` with aluminium
#: rings, kg/m^3: :func:`neutral_module_density` of the default geometry (778.10), rounded.
NEUTRAL_MODULE_DENSITY = 778.1


@dataclass(frozen=True)
class PartProperties:
    """Volume, mass, centre of gravity and inertia of one part in a given material.

    Attributes
    ----------
    volume : float
        m^3.
    mass : float
        kg.
    centre_of_gravity : tuple of float
        ``(x, y, z)``, m.
    inertia : tuple of tuple of float
        Inertia tensor about the centre of gravity, kg m^2.
    material : str
        Name of the material the mass was computed with.
    """

    volume: float
    mass: float
    centre_of_gravity: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]
    material: str


def check_configurations(configurations: str | Iterable[str]) -> tuple[str, ...]:
    """``configurations`` (one name or several) as a tuple of registered names.

    Raises
    ------
    ValueError
        No name, a name not in :data:`ISOLATION_CONFIGURATIONS`, or a name repeated.
    """
    return check.registered_names(configurations, CONFIGURATIONS,
                                  plural="configuration_names", singular="configuration")


def _check_configuration(configuration: str) -> tuple[str, ...]:
    if configuration not in ISOLATION_CONFIGURATIONS:
        raise ValueError(
            f"configuration={configuration!r} is not allowed: must be one of "
            f"{sorted(ISOLATION_CONFIGURATIONS)}"
        )
    return ISOLATION_CONFIGURATIONS[configuration]


def module_material(structure: SolidMaterial = ALUMINIUM,
                    density: float = NEUTRAL_MODULE_DENSITY) -> SolidMaterial:
    """The equivalent solid of the power module and the battery: ``structure``'s
    stiffness and damping with the effective ``density`` (kg/m^3), named
    ``"<structure>_module_equivalent"``."""
    return dataclasses.replace(structure, name=f"{structure.name}_module_equivalent",
                               density=density)


def material_map(
    configuration: str,
    *,
    structure: SolidMaterial = DAMPED_ALUMINIUM,
    rubber: SolidMaterial = DAMPED_RUBBER,
    buoyancy: str = "neutral",
) -> dict[str, SolidMaterial]:
    """Material of each structural volume for an isolation configuration.

    Parameters
    ----------
    configuration : str
        A key of :data:`ISOLATION_CONFIGURATIONS`: ``none`` (both rings aluminium, rigid
        bonding), ``single_stage`` (ring 1 rubber, ring 2 aluminium) or ``two_stage``
        (both rings rubber).
    structure, rubber : SolidMaterial, optional
        Materials (defaults: Table 1 of the paper's aluminium with a structural loss
        factor of 2e-3, :data:`~vibroacoustic.materials.DAMPED_ALUMINIUM`, and the damped
        Table-1 rubber :data:`~vibroacoustic.materials.DAMPED_RUBBER`; the paper's
        undamped materials are :data:`~vibroacoustic.materials.ALUMINIUM` and
        :data:`~vibroacoustic.materials.RUBBER`).
    buoyancy : {"neutral", "paper"}, optional
        ``neutral`` (default): the power module and the battery are the equivalent solid
        :func:`module_material` (``structure``'s stiffness, density
        :data:`NEUTRAL_MODULE_DENSITY` = 778.1 kg/m^3), so that the default glider
        displaces its own mass of water; ``paper``: they are ``structure`` too.

    Returns
    -------
    dict
        Volume name (:data:`geometry.names.STRUCTURE_VOLUMES`) to material.

    Raises
    ------
    ValueError
        For an unknown configuration or buoyancy (the message lists the known ones).
    """
    soft = _check_configuration(configuration)
    if buoyancy not in BUOYANCY:
        raise ValueError(f"buoyancy={buoyancy!r} is not allowed: must be one of "
                         f"{list(BUOYANCY)}")
    module = module_material(structure) if buoyancy == "neutral" else structure
    return {v: (rubber if v in soft else module if v in MODULE_VOLUMES else structure)
            for v in names.STRUCTURE_VOLUMES}


def displaced_volume(glider: GliderGeometry | HullGlider) -> float:
    """Volume the wet surface encloses, m^3: the hull cylinder with its flat caps,
    ``pi R^2 (x_1 - x_0)``, plus the wings outside it (their CAD volume); for a
    :class:`~geometry.hull_glider.HullGlider` its faceted hull's and wings'."""
    if not isinstance(glider, GliderGeometry):
        return glider.displaced_volume()
    x0, x1 = glider.hull_extent
    wing = part_geometry(glider)[names.WING].volume
    return math.pi * glider.hull_radius ** 2 * (x1 - x0) + wing


def neutral_module_density(glider: GliderGeometry | None = None, *,
                           water: FluidMaterial = WATER,
                           structure: SolidMaterial = ALUMINIUM) -> float:
    """The module density that makes the section with ``structure`` rings weigh the water
    it displaces, kg/m^3:
    ``(rho_w V_displaced - sum_other rho V) / (V_power_module + V_battery)``.

    Raises
    ------
    ValueError
        If the other parts alone weigh more than the displaced water.
    """
    g = GliderGeometry() if glider is None else glider
    parts = part_geometry(g)
    other = sum(structure.density * p.volume for n, p in parts.items()
                if n not in MODULE_VOLUMES)
    buoyant = water.density * displaced_volume(g) - other
    if buoyant <= 0:
        raise ValueError(f"glider={g!r} is not allowed with neutral buoyancy: the parts "
                         f"besides the modules weigh {other:.4g} kg, more than the "
                         f"{water.density * displaced_volume(g):.4g} kg of water displaced")
    return buoyant / sum(parts[n].volume for n in MODULE_VOLUMES)


def part_properties(
    glider: GliderGeometry | HullGlider,
    configuration: str = "two_stage",
    *,
    materials: Mapping[str, SolidMaterial] | None = None,
    buoyancy: str = "neutral",
) -> dict[str, PartProperties]:
    """Volumes, masses, centres of gravity and inertia of every structural part.

    From the exact CAD solids (:func:`geometry.glider.part_geometry`, not a mesh): the
    mass is ``rho V`` (kg) and the inertia ``rho`` times the inertia per unit density
    (kg m^2), ``rho`` the density (kg/m^3) of the part's material.

    Parameters
    ----------
    glider : GliderGeometry
        The dimensions, m.
    configuration : str, optional
        Isolation configuration for :func:`material_map` (the ring densities depend on it;
        default ``two_stage``).
    materials : mapping, optional
        Volume name to material (anything with a ``density`` and a ``name``); overrides
        ``configuration``.
    buoyancy : {"neutral", "paper"}, optional
        Passed to :func:`material_map` (without ``materials``).

    Returns
    -------
    dict
        Volume name to :class:`PartProperties`.

    Raises
    ------
    ValueError
        For an unknown configuration, or ``materials`` without an entry for a part.
    """
    mats = materials if materials is not None else material_map(configuration,
                                                                 buoyancy=buoyancy)
    missing = [name for name in names.STRUCTURE_VOLUMES if name not in mats]
    if missing:
        raise ValueError(f"materials has no entry for volume {missing[0]!r}")
    out: dict[str, PartProperties] = {}
    for name, part in part_geometry(glider).items():
        rho = mats[name].density
        inertia = tuple(tuple(rho * v for v in row) for row in part.inertia_per_density)
        out[name] = PartProperties(part.volume, rho * part.volume, part.centre_of_gravity,
                                   inertia, mats[name].name)  # type: ignore[arg-type]
    return out
