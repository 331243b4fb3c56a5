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

:data:`ISOLATION_CONFIGURATIONS` is the one registry of these names: adding a stage (a
third ring volume in :mod:`geometry.names`) is one more entry there; :data:`CONFIGURATIONS`
lists the names in order. Insertion losses are taken against
:data:`REFERENCE_CONFIGURATION`.

:func:`part_properties` turns the CAD parts' volumes, centroids and inertia per unit
density (:func:`geometry.glider.part_geometry`) into masses and inertia tensors with the
densities of a configuration's materials.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from geometry import names
from geometry.glider import GliderGeometry, part_geometry

from ..materials import ALUMINIUM, RUBBER, SolidMaterial

__all__ = [
    "ISOLATION_CONFIGURATIONS",
    "CONFIGURATIONS",
    "REFERENCE_CONFIGURATION",
    "PartProperties",
    "check_configurations",
    "material_map",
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
    out = (configurations,) if isinstance(configurations, str) else tuple(configurations)
    if not out:
        raise ValueError("configuration_names=() is not allowed: give at least one of "
                         f"{list(CONFIGURATIONS)}")
    for name in out:
        if name not in CONFIGURATIONS:
            raise ValueError(f"configuration={name!r} is not allowed: must be one of "
                             f"{list(CONFIGURATIONS)}")
    if len(set(out)) != len(out):
        raise ValueError(f"configuration_names={list(out)!r} is not allowed: a name is repeated")
    return out


def _check_configuration(configuration: str) -> tuple[str, ...]:
    if configuration not in ISOLATION_CONFIGURATIONS:
        raise ValueError(
            f"configuration={configuration!r} is not allowed: must be one of "
            f"{sorted(ISOLATION_CONFIGURATIONS)}"
        )
    return ISOLATION_CONFIGURATIONS[configuration]


def material_map(
    configuration: str,
    *,
    structure: SolidMaterial = ALUMINIUM,
    rubber: SolidMaterial = RUBBER,
) -> dict[str, SolidMaterial]:
    """Material of each structural volume for an isolation configuration.

    Parameters
    ----------
    configuration : str
        A key of :data:`ISOLATION_CONFIGURATIONS`: ``none`` (both rings aluminium, rigid
        bonding), ``single_stage`` (ring 1 rubber, ring 2 aluminium) or ``two_stage``
        (both rings rubber).
    structure, rubber : SolidMaterial, optional
        Materials (defaults: Table 1 of the paper, :data:`~vibroacoustic.materials.ALUMINIUM`
        and :data:`~vibroacoustic.materials.RUBBER`).

    Returns
    -------
    dict
        Volume name (:data:`geometry.names.STRUCTURE_VOLUMES`) to material.

    Raises
    ------
    ValueError
        For an unknown configuration (the message lists the known ones).
    """
    soft = _check_configuration(configuration)
    return {v: (rubber if v in soft else structure) for v in names.STRUCTURE_VOLUMES}


def part_properties(
    glider: GliderGeometry,
    configuration: str = "two_stage",
    *,
    materials: Mapping[str, SolidMaterial] | None = None,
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

    Returns
    -------
    dict
        Volume name to :class:`PartProperties`.

    Raises
    ------
    ValueError
        For an unknown configuration, or ``materials`` without an entry for a part.
    """
    mats = materials if materials is not None else material_map(configuration)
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
