"""The case-file schema as data: frozen specs, the checked :class:`Case`, its
:class:`CaseResult`, and :class:`CaseError`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..materials import ALUMINIUM, DAMPED_RUBBER, MEDIA, RUBBER, FluidMaterial, SolidMaterial

if TYPE_CHECKING:
    import xarray as xr

    from .expressions import Expression

__all__ = [
    "CaseError",
    "Case",
    "SolidSpec",
    "MediumSpec",
    "FluidSpec",
    "PMLSpec",
    "AbsorbingBoundarySpec",
    "LoadSpec",
    "OutputSpec",
    "SolverSpec",
    "MeshBuildSpec",
    "CaseResult",
    "SOLID_PRESETS",
    "MEDIUM_PRESETS",
]

#: Solid presets a material can start from (``preset = "..."``).
SOLID_PRESETS: dict[str, SolidMaterial] = {"aluminium": ALUMINIUM, "rubber": RUBBER,
                                           "damped_rubber": DAMPED_RUBBER}
#: Media by ``medium.kind``: the registry :data:`vibroacoustic.materials.MEDIA`
#: (``"vacuum"``: no fluid) and ``"custom"`` (density and sound speed given).
MEDIUM_PRESETS: dict[str, FluidMaterial | None] = {**MEDIA, "custom": None}


class CaseError(ValueError):
    """A case file that breaks the schema or does not fit its mesh; the message names the
    key path (e.g. ``pml.thickness``) and the value."""


@dataclass(frozen=True)
class SolidSpec:
    """``materials.<volume>``: the solid material of one volume group."""

    volume: str
    material: SolidMaterial
    mixed: bool = False


@dataclass(frozen=True)
class MediumSpec:
    """``medium``: ``kind`` and, unless in vacuo, the fluid."""

    kind: str
    fluid: FluidMaterial | None


@dataclass(frozen=True)
class FluidSpec:
    """``fluid``: the fluid volume groups, the wet surface and the centre of the PML /
    absorbing spheres."""

    volumes: tuple[str, ...]
    wet_surface: str | None = None
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PMLSpec:
    """``pml``: a spherical PML about ``fluid.centre`` (``shape = "sphere"``) or a
    Cartesian one on a box (``"box"``); radius (or box corners) and thickness default to
    what the mesh's PML volumes span."""

    volumes: tuple[str, ...]
    inner_radius: float | None = None
    thickness: float | None = None
    outer_surface: str | None = None
    absorption: float = 4.0
    power: float = 2.0
    sublayers: int | None = None
    frequency_shift: float | None = None
    shape: str = "sphere"
    lower: tuple[float, float, float] | None = None
    upper: tuple[float, float, float] | None = None
    lowest_frequency_hz: float | None = None


@dataclass(frozen=True)
class AbsorbingBoundarySpec:
    """``absorbing_boundary``: the plane-wave condition (``order = 0``, any surface) or a
    Bayliss-Turkel condition (1, 2) on a sphere about ``fluid.centre``."""

    surface: str
    order: int = 2
    radius: float | None = None


@dataclass(frozen=True)
class LoadSpec:
    """``loads.<name>``: one load of a type of the registry
    :data:`vibroacoustic.case.loads.LOAD_TYPES`.

    Attributes
    ----------
    name : str
        The table's name: the surface group it acts on, the volume group of a body force,
        or the label of a point force.
    kind : str
        The type's name (``"force"``, ``"pressure"``, ``"normal_velocity"``,
        ``"body_force"``, ``"point_force"``, ...).
    value : float, Expression or 3-tuple of them
        Its amplitude: a number or a 3-vector, whose entries may be
        :class:`~vibroacoustic.case.expressions.Expression` where the type allows them.
    centre : 3-tuple of float
        Centre of ``r``, ``theta``, ``phi`` in its expressions, m.
    position : 3-tuple of float or None
        Where a point force acts, m.
    """

    name: str
    kind: str
    value: float | Expression | tuple[float | Expression, float | Expression,
                                      float | Expression]
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    position: tuple[float, float, float] | None = None

    @property
    def surface(self) -> str:
        """:attr:`name` (the surface group of a surface load)."""
        return self.name

    @property
    def components(self) -> tuple[float | Expression, ...]:
        """The value as a tuple (one entry for a scalar, three for a vector)."""
        return self.value if isinstance(self.value, tuple) else (self.value,)

    @property
    def has_expression(self) -> bool:
        """Whether some entry of the value is an expression (not a number)."""
        return any(not isinstance(v, (int, float)) for v in self.components)


@dataclass(frozen=True)
class OutputSpec:
    """``outputs``: response surfaces, field points and a control surface."""

    responses: tuple[str, ...] = ()
    points: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    control_surface: str | None = None
    control_inside: tuple[str, ...] = ()
    pressure_reference_pa: float | None = None


@dataclass(frozen=True)
class SolverSpec:
    """``solver``: back-end and the resolution below which a warning is given."""

    backend: str = "auto"
    min_elements_per_wavelength: float = 3.0


@dataclass(frozen=True)
class MeshBuildSpec:
    """``mesh.build``: the hull file the case meshes itself, with the fluid and PML of its
    medium (:mod:`vibroacoustic.case.mesh_build`)."""

    hull: Path
    mesh_size: float
    units: str = "m"
    clearance: float = 0.2
    pml_thickness: float = 0.25
    radius: float | None = None
    sizing: str = "reference"
    element_order: int = 1
    remesh_surface: bool = True
    section: bool = False


@dataclass(frozen=True)
class Case:
    """A checked case file. Build with :func:`~vibroacoustic.case.load_case`; change with
    :func:`dataclasses.replace` (e.g. fewer frequencies)."""

    name: str
    mesh_file: Path
    frequencies_hz: tuple[float, ...]
    medium: MediumSpec
    materials: tuple[SolidSpec, ...] = ()
    fluid: FluidSpec | None = None
    pml: PMLSpec | None = None
    absorbing_boundary: AbsorbingBoundarySpec | None = None
    loads: tuple[LoadSpec, ...] = ()
    fixed: tuple[str, ...] = ()
    outputs: OutputSpec = field(default_factory=OutputSpec)
    solver: SolverSpec = field(default_factory=SolverSpec)
    description: str = ""
    source: Path | None = None
    raw: Mapping[str, Any] = field(default_factory=dict)
    mesh_build: MeshBuildSpec | None = None


@dataclass(frozen=True)
class CaseResult:
    """What :func:`~vibroacoustic.case.solve_case` returns: the CSV columns, the metadata
    and the files."""

    name: str
    freq_hz: np.ndarray
    columns: Mapping[str, np.ndarray]
    metadata: dict[str, Any]
    paths: tuple[Path, ...] = ()

    def __getitem__(self, column: str) -> np.ndarray:
        if column not in self.columns:
            raise KeyError(f"column {column!r} is not in the result: it has {list(self.columns)}")
        return self.columns[column]

    def to_dataset(self) -> xr.Dataset:
        """The columns as an ``xarray.Dataset`` on the coordinate ``freq_hz`` (units and
        references as attributes, the metadata as ``metadata_json``), as written to
        ``results.nc`` (:func:`vibroacoustic.dataset.columns_dataset`)."""
        from ..dataset import columns_dataset

        return columns_dataset(self.freq_hz, self.columns, metadata=self.metadata,
                               title=f"case {self.name}")
