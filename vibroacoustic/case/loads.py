r"""The load registry: every load type a case file can give under ``[loads.<surface>]``.

A load type is one :class:`LoadType` entry of :data:`LOAD_TYPES`, keyed by its TOML key
(with its unit: ``force_n``, ``pressure_pa``, ``normal_velocity_ms``). The entry says

* how its value is read (``value``: a number or a 3-vector) and checked (``check``),
* which side of the model it acts on (``acts_on``: ``"structure"`` or ``"fluid"``): a
  structural load needs ``[materials]`` and a surface that touches the structure, a fluid
  load a fluid and a surface of the fluid,
* its right-hand side (``terms``): the ``(Coefficient, vector)`` pairs of its part of the
  affine load ``b(omega) = sum_j g_j(omega) b_j``
  (:class:`~vibroacoustic.system.AffineLoad`), in the model's unknowns,
* and, for a load that prescribes a motion of the fluid's boundary, the power it puts into
  the fluid (``power``), which the radiated sound power ``sound_power_w`` adds to the
  wet-surface power.

Everything else (parsing ``[loads]``, the touch checks, assembling the load vector, the
power column) is generic and reads the entry. Adding a load type is one entry here and its
test (``docs/case_files.md``, "Adding a load type").
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from . import read
from .schema import CaseError, FluidSpec, LoadSpec

if TYPE_CHECKING:
    from ..system import AcousticModel, AffineLoad, Coefficient, CoupledModel, StructuralModel

__all__ = ["LoadType", "ModelParts", "LOAD_TYPES", "load_type", "parse_load"]

#: The right-hand side terms of one load: ``(g_j, b_j)`` pairs, ``b_j`` in the model's
#: unknowns.
LoadTerms = list[tuple["Coefficient", np.ndarray]]


@dataclass(frozen=True)
class ModelParts:
    """The assembled model a load builds its right-hand side on.

    Attributes
    ----------
    structure, acoustic, coupled
        The structural, acoustic and coupled models (``None`` where the case has none).
    n_dofs : int
        Size of the model's numbering (``[u; p]`` when coupled).
    fluid_offset : int
        Where the fluid's unknowns start in it (``structure.n_dofs`` when coupled, else 0).
    """

    structure: StructuralModel | None
    acoustic: AcousticModel | None
    coupled: CoupledModel | None
    n_dofs: int
    fluid_offset: int

    def structural(self, vector: np.ndarray) -> np.ndarray:
        """A load vector in the structure's numbering, in the model's (complex)."""
        full = np.zeros(self.n_dofs, dtype=complex)
        full[:vector.size] = vector
        return full

    def fluid(self, load: AffineLoad) -> LoadTerms:
        """The terms of an acoustic load (the fluid's numbering) in the model's."""
        load = load.embedded(self.n_dofs, self.fluid_offset) if self.coupled is not None \
            else load
        return list(zip(load.coefficients, load.vectors))


@dataclass(frozen=True)
class LoadType:
    """One load type of the case files.

    Attributes
    ----------
    key : str
        The TOML key under ``[loads.<surface>]``, with the unit (``"force_n"``).
    name : str
        :attr:`LoadSpec.kind` (``"force"``).
    label : str
        The load in words, for messages (``"normal velocity"``).
    acts_on : {"structure", "fluid"}
        The side of the model the load acts on.
    value : {"vector", "scalar"}
        A list of 3 numbers, or one real number.
    terms : callable
        ``terms(model, load) -> [(Coefficient, vector), ...]``: its right-hand side on
        :class:`ModelParts` ``model`` for the :class:`LoadSpec` ``load``.
    power : callable, optional
        ``power(model, load, p, omega) -> float``: the power (W) it puts into the fluid,
        ``p`` the fluid's pressure solution; added to ``sound_power_w``.
    check : callable, optional
        ``check(load, fluid, key) -> None``: raises :class:`CaseError` (naming ``key``,
        e.g. ``loads.wall.normal_velocity_ms``) for a load the case must refuse.
    doc : str
        One line for the docs: unit and sign.
    """

    key: str
    name: str
    label: str
    acts_on: str
    value: str
    terms: Callable[[ModelParts, LoadSpec], LoadTerms]
    power: Callable[[ModelParts, LoadSpec, np.ndarray, float], float] | None = None
    check: Callable[[LoadSpec, FluidSpec | None, str], None] | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        if self.acts_on not in ("structure", "fluid"):
            raise ValueError(f"acts_on={self.acts_on!r} is not allowed: must be 'structure' or "
                             "'fluid'")
        if self.value not in ("vector", "scalar"):
            raise ValueError(f"value={self.value!r} is not allowed: must be 'vector' or "
                             "'scalar'")

    @property
    def touches(self) -> str:
        """The elements its surface must touch, in words (``"structural"``, ``"fluid"``)."""
        return "structural" if self.acts_on == "structure" else "fluid"

    def parse(self, surface: str, table: Mapping[str, Any], has_structure: bool,
              fluid: FluidSpec | None) -> LoadSpec:
        """The :class:`LoadSpec` of ``[loads.<surface>]`` ``table`` (which holds this
        type's key) in a case with or without a structure and a fluid."""
        path = f"loads.{surface}"
        key = f"{path}.{self.key}"
        value = (read.vector(table, self.key, path) if self.value == "vector"
                 else read.number(table, self.key, path, "real"))
        if self.acts_on == "structure" and not has_structure:
            raise CaseError(f"{key}: a {self.label} load needs a structure ([materials])")
        if self.acts_on == "fluid" and fluid is None:
            raise CaseError(f"{key}: a {self.label} drives a fluid; there is none "
                            "(medium.kind = 'vacuum')")
        spec = LoadSpec(surface, self.name, value)
        if self.check is not None:
            self.check(spec, fluid, key)
        return spec


# --- the load types ----------------------------------------------------------------------

def _scalar(load: LoadSpec) -> float:
    """The value of a ``"scalar"`` load type."""
    return float(cast(float, load.value))


# A structural load has a structure and a fluid load a fluid: parse_load checks it.

def _force_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """A total force spread as a uniform traction over the surface."""
    from ..system import ONE

    assert model.structure is not None
    vector = model.structure.surface_load(load.surface, np.asarray(load.value))
    return [(ONE, model.structural(vector))]


def _pressure_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """A uniform pressure pushing into the structure."""
    from ..system import ONE

    assert model.structure is not None
    try:
        vector = model.structure.pressure_load(load.surface, _scalar(load))
    except ValueError as err:
        raise CaseError(f"loads.{load.surface}.pressure_pa: {err}") from None
    return [(ONE, model.structural(vector))]


def _normal_velocity_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """``i omega rho int v_n q dS`` on a wall of the fluid."""
    assert model.acoustic is not None
    return model.fluid(model.acoustic.normal_velocity_load(load.surface, _scalar(load)))


def _normal_velocity_power(model: ModelParts, load: LoadSpec, p: np.ndarray,
                           omega: float) -> float:
    """``1/2 Re int p conj(v_n) dS`` over the moving wall."""
    from ..post import prescribed_velocity_power

    assert model.acoustic is not None
    return prescribed_velocity_power(model.acoustic, p, load.surface, _scalar(load))


def _traction_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """``int t . v dS``: a uniform traction (force per unit area) over the surface."""
    from skfem import FacetBasis

    from ..physics.elasticity import surface_traction
    from ..system import ONE

    structure = model.structure
    assert structure is not None
    fb = FacetBasis(structure.mesh, structure.basis.elem,
                    facets=structure.facets(load.surface), intorder=4)
    vector = surface_traction(np.asarray(load.value, float)).assemble(fb)
    return [(ONE, model.structural(vector))]


def _not_on_wet_surface(load: LoadSpec, fluid: FluidSpec | None, key: str) -> None:
    if fluid is not None and fluid.wet_surface == load.surface:
        raise CaseError(f"{key}: not allowed on fluid.wet_surface={load.surface!r}, "
                        "whose motion is the structure's")


#: The load types by TOML key.
LOAD_TYPES: dict[str, LoadType] = {t.key: t for t in (
    LoadType("force_n", "force", "force", "structure", "vector", _force_terms,
             doc="total force, N, spread as a uniform traction over the surface"),
    LoadType("pressure_pa", "pressure", "pressure", "structure", "scalar", _pressure_terms,
             doc="pressure, Pa, pushing into the structure"),
    LoadType("normal_velocity_ms", "normal_velocity", "normal velocity", "fluid", "scalar",
             _normal_velocity_terms, power=_normal_velocity_power, check=_not_on_wet_surface,
             doc="normal velocity of a wall of the fluid, m/s, positive into the fluid"),
    LoadType("traction_pa", "traction", "traction", "structure", "vector", _traction_terms,
             doc="uniform traction (force per unit area), Pa, 3 components"),
)}


def load_type(load: LoadSpec) -> LoadType:
    """The registry entry of a :class:`LoadSpec` (by its ``kind``)."""
    for entry in LOAD_TYPES.values():
        if entry.name == load.kind:
            return entry
    raise ValueError(f"load kind {load.kind!r} is not allowed: must be one of "
                     f"{[t.name for t in LOAD_TYPES.values()]}")


def parse_load(surface: str, table: Any, has_structure: bool, fluid: FluidSpec | None
               ) -> LoadSpec:
    """The :class:`LoadSpec` of the table ``[loads.<surface>]``: exactly one key of
    :data:`LOAD_TYPES`."""
    path = f"loads.{surface}"
    if not isinstance(table, dict):
        raise CaseError(f"{path}={table!r} is not allowed: must be a table [{path}]")
    read.check_keys(table, path, list(LOAD_TYPES))
    if len(table) != 1:
        raise CaseError(f"{path}: give exactly one of {list(LOAD_TYPES)} (got {sorted(table)})")
    return LOAD_TYPES[next(iter(table))].parse(surface, table, has_structure, fluid)
