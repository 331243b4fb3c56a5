r"""The load registry: every load type a case file can give under ``[loads.<name>]``.

A load type is one :class:`LoadType` entry of :data:`LOAD_TYPES`, keyed by its TOML key
(with its unit: ``force_n``, ``pressure_pa``, ``normal_velocity_ms``). The entry says

* what the table's name is (``group``): a surface group, a volume group (a body force) or
  a label (a point force, placed by its ``position``),
* how its value is read (``value``: a number or a 3-vector; with ``expressions``, entries
  may also be expressions of the point, :mod:`vibroacoustic.case.expressions`, about the
  table's ``centre``) and checked (``check``),
* which side of the model it acts on (``acts_on``: ``"structure"`` or ``"fluid"``): a
  structural load needs ``[materials]`` and a surface that touches the structure, a fluid
  load a fluid and a surface of the fluid,
* its right-hand side (``terms``): the ``(Coefficient, vector)`` pairs of its part of the
  affine load ``b(omega) = sum_j g_j(omega) b_j``
  (:class:`~vibroacoustic.system.AffineLoad`), in the model's unknowns,
* for a load that prescribes a motion of the fluid's boundary, the power it puts into the
  fluid (``power``), which the radiated sound power ``sound_power_w`` adds to the
  wet-surface power,
* and optionally what the built load records in ``metadata.json`` (``describe``: the
  node a point force acts on and its distance from the given position).

Everything else (parsing ``[loads]``, the touch checks, assembling the load vector, the
power column) is generic and reads the entry. Adding a load type is one entry here and its
test (``docs/case_files.md``, "Adding a load type").
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from .. import _validate as check
from . import read
from .expressions import Expression, parse_expression
from .schema import CaseError, FluidSpec, LoadSpec

if TYPE_CHECKING:
    from ..system import AcousticModel, AffineLoad, Coefficient, CoupledModel, StructuralModel

__all__ = ["LoadType", "ModelParts", "LOAD_TYPES", "load_type", "parse_load",
           "describe_load", "LOAD_GROUPS", "nearest_node"]

#: What the name of a ``[loads.<name>]`` table is, by :attr:`LoadType.group`.
LOAD_GROUPS = ("surface", "volume", "point")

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
    group : {"surface", "volume", "point"}
        The table's name: a surface group (default), a volume group of the structure, or a
        label (a point force; its ``position`` key is then required).
    expressions : bool
        Whether an entry of the value may be an expression (a string) of the point, and
        the table may give the ``centre`` of its ``r``, ``theta``, ``phi``.
    terms : callable
        ``terms(model, load) -> [(Coefficient, vector), ...]``: its right-hand side on
        :class:`ModelParts` ``model`` for the :class:`LoadSpec` ``load``.
    power : callable, optional
        ``power(model, load, p, omega) -> float``: the power (W) it puts into the fluid,
        ``p`` the fluid's pressure solution; added to ``sound_power_w``.
    check : callable, optional
        ``check(load, fluid, key) -> None``: raises :class:`CaseError` (naming ``key``,
        e.g. ``loads.wall.normal_velocity_ms``) for a load the case must refuse.
    describe : callable, optional
        ``describe(model, load) -> dict``: what the built load adds to its entry of
        ``metadata.json`` (``model.loads``).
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
    group: str = "surface"
    expressions: bool = False
    describe: Callable[[ModelParts, LoadSpec], dict[str, Any]] | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        if self.acts_on not in ("structure", "fluid"):
            raise ValueError(f"acts_on={self.acts_on!r} is not allowed: must be 'structure' or "
                             "'fluid'")
        if self.value not in ("vector", "scalar"):
            raise ValueError(f"value={self.value!r} is not allowed: must be 'vector' or "
                             "'scalar'")
        if self.group not in LOAD_GROUPS:
            raise ValueError(f"group={self.group!r} is not allowed: must be one of "
                             f"{list(LOAD_GROUPS)}")

    @property
    def touches(self) -> str:
        """The elements its surface must touch, in words (``"structural"``, ``"fluid"``)."""
        return "structural" if self.acts_on == "structure" else "fluid"

    @property
    def options(self) -> tuple[str, ...]:
        """The keys its table may hold beside :attr:`key`."""
        return (("centre",) if self.expressions else ()) + (
            ("position",) if self.group == "point" else ())

    def parse(self, name: str, table: Mapping[str, Any], has_structure: bool,
              fluid: FluidSpec | None) -> LoadSpec:
        """The :class:`LoadSpec` of ``[loads.<name>]`` ``table`` (which holds this type's
        key) in a case with or without a structure and a fluid."""
        path = f"loads.{name}"
        key = f"{path}.{self.key}"
        for other in table:
            if other != self.key and other not in self.options:
                allowed = f"; {self.key} allows {list(self.options)}" if self.options \
                    else ""
                raise CaseError(f"{path}.{other}: not allowed with {self.key}{allowed}")
        centre = read.vector(table, "centre", path, default=(0.0, 0.0, 0.0))
        value = _read_value(self, table, key, centre)
        position = read.vector(table, "position", path) if self.group == "point" else None
        if self.acts_on == "structure" and not has_structure:
            raise CaseError(f"{key}: a {self.label} load needs a structure ([materials])")
        if self.acts_on == "fluid" and fluid is None:
            raise CaseError(f"{key}: a {self.label} drives a fluid; there is none "
                            "(medium.kind = 'vacuum')")
        spec = LoadSpec(name, self.name, value, centre, position)
        if "centre" in table and not any(isinstance(v, Expression) and v.uses_centre
                                         for v in spec.components):
            raise CaseError(f"{path}.centre: not allowed here: it is the centre of r, theta "
                            f"and phi, and {key} uses none of them")
        if self.check is not None:
            self.check(spec, fluid, key)
        return spec


def _read_entry(value: Any, key: str, centre: tuple[float, float, float],
                expressions: bool) -> float | Expression:
    """One number, or (``expressions``) one expression, of a load's value."""
    if isinstance(value, str) and expressions:
        return parse_expression(value, key, centre)
    try:
        return check.real_number(key, value)
    except ValueError as err:
        raise CaseError(f"{err}{' or an expression (a string)' if expressions else ''}") \
            from None


def _read_value(entry: LoadType, table: Mapping[str, Any], key: str,
                centre: tuple[float, float, float]) -> Any:
    """The value of ``entry``'s key in ``table``: a number or a 3-tuple (of numbers, or
    expressions where the type allows them)."""
    value = table[entry.key]
    if entry.value == "scalar":
        return _read_entry(value, key, centre, entry.expressions)
    what = "3 numbers or expressions (strings)" if entry.expressions else "3 numbers"
    if not isinstance(value, list) or len(value) != 3:
        raise CaseError(f"{key}={value!r} is not allowed: must be a list of {what}")
    out = [_read_entry(v, f"{key}[{i}]", centre, entry.expressions)
           for i, v in enumerate(value)]
    return (out[0], out[1], out[2])


# --- the load types ----------------------------------------------------------------------

def _scalar(load: LoadSpec) -> float:
    """The value of a ``"scalar"`` load type given as a number."""
    return float(cast(float, load.value))


def _field(value: float | Expression, points: np.ndarray) -> np.ndarray:
    """A number or an expression at ``points`` (3, ...), an array of ``points.shape[1:]``."""
    if isinstance(value, Expression):
        return value.evaluate(points)
    return np.full(points.shape[1:], float(value))


def _vector_field_load(basis: Any, load: LoadSpec) -> np.ndarray:
    """``int f . v`` on ``basis`` (a facet basis for a traction, a volume basis for a body
    force) for the 3-vector ``f`` of ``load``: real for constant entries, else complex
    with the entries evaluated at the quadrature points."""
    from skfem import LinearForm

    from ..physics.elasticity import surface_traction

    if not load.has_expression:  # the form of the constant load (surface or volume)
        return surface_traction(np.asarray(load.components, float)).assemble(basis)

    @LinearForm(dtype=np.complex128)
    def form(v, w):
        return w.f0 * v[0] + w.f1 * v[1] + w.f2 * v[2]

    x = np.asarray(basis.global_coordinates())
    f = [_field(c, x) for c in load.components]
    return form.assemble(basis, f0=f[0], f1=f[1], f2=f[2])


# A structural load has a structure and a fluid load a fluid: parse_load checks it.

def _force_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """A total force spread as a uniform traction over the surface."""
    from ..system import ONE

    assert model.structure is not None
    vector = model.structure.surface_load(load.name, np.asarray(load.value))
    return [(ONE, model.structural(vector))]


def _pressure_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """A pressure pushing into the structure: ``-int p (n . v) dS``, ``n`` its outward
    normal; uniform, or an expression at the quadrature points."""
    from ..system import ONE

    structure = model.structure
    assert structure is not None
    key = f"loads.{load.name}.pressure_pa"
    if not load.has_expression:
        try:
            vector = structure.pressure_load(load.name, _scalar(load))
        except ValueError as err:
            raise CaseError(f"{key}: {err}") from None
        return [(ONE, model.structural(vector))]
    from skfem import ElementTetP2, ElementVector, FacetBasis

    from ..mesh import facet_sides, orient_facets
    from ..mesh.mapping import robust_mapping
    from ..physics.coupling import pressure_traction_form

    mesh = structure.mesh
    facets = structure.facets(load.name)
    solid = np.zeros(mesh.nelements, dtype=bool)
    solid[structure.elements] = True
    side0, side1 = facet_sides(mesh, facets, solid)
    if np.any(side0 & side1):
        raise CaseError(f"{key}: surface {load.name!r} has structure on both sides of some "
                        "facets; a pressure acts on a surface of the structure")
    fb = FacetBasis(mesh, ElementVector(ElementTetP2()),
                    facets=orient_facets(mesh, facets, solid, load.name),
                    mapping=robust_mapping(mesh))
    pressure = _field(cast(Expression, load.value), np.asarray(fb.global_coordinates()))
    vector = pressure_traction_form.assemble(fb, pressure=pressure.astype(complex))
    return [(ONE, model.structural(vector))]


def _velocity(load: LoadSpec) -> complex | Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The normal velocity of a wall: a number, or ``(x, n) -> v_n`` of an expression."""
    if not load.has_expression:
        return _scalar(load)
    expression = cast(Expression, load.value)
    return lambda x, n: expression.evaluate(x)


def _normal_velocity_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """``i omega rho int v_n q dS`` on a wall of the fluid."""
    assert model.acoustic is not None
    return model.fluid(model.acoustic.normal_velocity_load(load.name, _velocity(load)))


def _normal_velocity_power(model: ModelParts, load: LoadSpec, p: np.ndarray,
                           omega: float) -> float:
    """``1/2 Re int p conj(v_n) dS`` over the moving wall."""
    from ..post import prescribed_velocity_power

    assert model.acoustic is not None
    return prescribed_velocity_power(model.acoustic, p, load.name, _velocity(load))


def _traction_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """``int t . v dS``: a traction (force per unit area) over the surface, uniform or of
    expressions."""
    from skfem import FacetBasis

    from ..system import ONE

    structure = model.structure
    assert structure is not None
    fb = FacetBasis(structure.mesh, structure.basis.elem,
                    facets=structure.facets(load.name), intorder=4)
    return [(ONE, model.structural(_vector_field_load(fb, load)))]


def _body_force_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """``int b . v dV`` over the volume group: a force per unit volume, uniform or of
    expressions."""
    from skfem import Basis

    from ..system import ONE

    structure = model.structure
    assert structure is not None
    elements = np.asarray(structure.mesh.subdomains[load.name])
    basis = Basis(structure.mesh, structure.basis.elem, elements=elements, intorder=4)
    return [(ONE, model.structural(_vector_field_load(basis, load)))]


def _point_node(model: ModelParts, load: LoadSpec) -> tuple[int, float]:
    """The structure's node nearest to the point force's position, and its distance."""
    structure = model.structure
    assert structure is not None and load.position is not None
    solid = np.zeros(structure.mesh.nelements, dtype=bool)
    solid[structure.elements] = True
    node, distance, _ = nearest_node(structure.mesh, solid, load.position,
                                     f"loads.{load.name}.position")
    return node, distance


def _point_force_terms(model: ModelParts, load: LoadSpec) -> LoadTerms:
    """The force ``F`` on the three displacement DOFs of the nearest vertex node (the P2
    shape functions are 1 there for that node and 0 for every other, so this is ``F``
    applied exactly at the node)."""
    from ..system import ONE

    structure = model.structure
    assert structure is not None
    node, _ = _point_node(model, load)
    vector = np.zeros(structure.basis.N)
    vector[structure.basis.nodal_dofs[:, node]] = np.asarray(load.value, float)
    return [(ONE, model.structural(vector))]


def _point_force_metadata(model: ModelParts, load: LoadSpec) -> dict[str, Any]:
    """The node the force acts on, where it is and how far from the position given."""
    assert model.structure is not None
    node, distance = _point_node(model, load)
    return {"node": int(node),
            "node_position_m": [float(c) for c in model.structure.mesh.p[:, node]],
            "distance_m": float(distance)}


def _not_on_wet_surface(load: LoadSpec, fluid: FluidSpec | None, key: str) -> None:
    if fluid is not None and fluid.wet_surface == load.name:
        raise CaseError(f"{key}: not allowed on fluid.wet_surface={load.name!r}, "
                        "whose motion is the structure's")


#: The load types by TOML key.
LOAD_TYPES: dict[str, LoadType] = {t.key: t for t in (
    LoadType("force_n", "force", "force", "structure", "vector", _force_terms,
             doc="total force, N, spread as a uniform traction over the surface"),
    LoadType("pressure_pa", "pressure", "pressure", "structure", "scalar", _pressure_terms,
             expressions=True, doc="pressure, Pa, pushing into the structure"),
    LoadType("normal_velocity_ms", "normal_velocity", "normal velocity", "fluid", "scalar",
             _normal_velocity_terms, power=_normal_velocity_power, check=_not_on_wet_surface,
             expressions=True,
             doc="normal velocity of a wall of the fluid, m/s, positive into the fluid"),
    LoadType("traction_pa", "traction", "traction", "structure", "vector", _traction_terms,
             expressions=True, doc="traction (force per unit area), Pa, 3 components"),
    LoadType("body_force_n_m3", "body_force", "body force", "structure", "vector",
             _body_force_terms, group="volume", expressions=True,
             doc="force per unit volume, N/m^3, 3 components, on a volume group"),
    LoadType("point_force_n", "point_force", "point force", "structure", "vector",
             _point_force_terms, group="point", describe=_point_force_metadata,
             doc="force, N, 3 components, at the structure's node nearest to position"),
)}


def load_type(load: LoadSpec) -> LoadType:
    """The registry entry of a :class:`LoadSpec` (by its ``kind``)."""
    for entry in LOAD_TYPES.values():
        if entry.name == load.kind:
            return entry
    raise ValueError(f"load kind {load.kind!r} is not allowed: must be one of "
                     f"{[t.name for t in LOAD_TYPES.values()]}")


def parse_load(name: str, table: Any, has_structure: bool, fluid: FluidSpec | None
               ) -> LoadSpec:
    """The :class:`LoadSpec` of the table ``[loads.<name>]``: exactly one key of
    :data:`LOAD_TYPES`, and the options of its type (``centre``, ``position``)."""
    path = f"loads.{name}"
    if not isinstance(table, dict):
        raise CaseError(f"{path}={table!r} is not allowed: must be a table [{path}]")
    options = sorted({o for t in LOAD_TYPES.values() for o in t.options})
    read.check_keys(table, path, list(LOAD_TYPES) + options)
    given = [k for k in table if k in LOAD_TYPES]
    if len(given) != 1:
        raise CaseError(f"{path}: give exactly one of {list(LOAD_TYPES)} (got {sorted(given)})")
    return LOAD_TYPES[given[0]].parse(name, table, has_structure, fluid)


def describe_load(model: ModelParts, load: LoadSpec) -> dict[str, Any]:
    """The load's entry of ``metadata.json`` (``model.loads``): its table, type, value
    (expressions as their text), centre or position, and what its type's ``describe``
    adds."""
    entry = load_type(load)
    value = [v if isinstance(v, (int, float)) else str(v) for v in load.components]
    out: dict[str, Any] = {"table": f"loads.{load.name}", "kind": load.kind,
                           entry.key: value if entry.value == "vector" else value[0]}
    if load.has_expression:
        out["centre"] = list(load.centre)
    if load.position is not None:
        out["position_m"] = list(load.position)
    if entry.describe is not None:
        out.update(entry.describe(model, load))
    return out


def nearest_node(mesh, mask: np.ndarray, position, key: str) -> tuple[int, float, float]:
    """The vertex of the elements ``mask`` nearest to ``position`` (m), its distance and
    the longest edge of the elements of ``mask`` that meet at it.

    Raises
    ------
    CaseError
        On ``key`` if the node is farther from the position than that edge: the position
        is not on (or in) those elements.
    """
    point = np.asarray(position, dtype=float).reshape(3)
    vertices = np.unique(mesh.t[:, mask])
    distances = np.linalg.norm(mesh.p[:, vertices] - point[:, None], axis=0)
    i = int(np.argmin(distances))
    node, distance = int(vertices[i]), float(distances[i])
    around = mesh.t[:, mask & np.any(mesh.t == node, axis=0)]
    x = mesh.p[:, around]  # (3, 4, elements)
    edge = max(float(np.linalg.norm(x[:, a] - x[:, b], axis=0).max())
               for a, b in ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)))
    if distance > edge:
        raise CaseError(f"{key}={[float(c) for c in point]} is not allowed: the nearest node "
                        f"of the structure, at {[round(float(c), 6) for c in mesh.p[:, node]]}"
                        f", is {distance:.4g} m away, farther than the longest edge of its "
                        f"elements ({edge:.4g} m); a point force acts on the structure")
    return node, distance, edge
