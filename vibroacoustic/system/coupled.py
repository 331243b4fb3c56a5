r"""The structure-fluid system of Eq. (21): displacement ``u`` and pressure ``p`` together.

.. math::

    \left(\begin{bmatrix} K_s & K_{as} \\ 0 & K_a \end{bmatrix}
    - \omega^2 \begin{bmatrix} M_s & 0 \\ M_{as} & M_a \end{bmatrix}
    + \text{PML / ABC terms in the } (p, p) \text{ block}\right)
    \begin{bmatrix} u \\ p \end{bmatrix}
    = \begin{bmatrix} F \\ 0 \end{bmatrix},

``K_s, M_s`` from :class:`~vibroacoustic.system.structure.StructuralModel` (any number of
solid subdomains, mixed rubber included), ``K_a, M_a`` and the absorbing terms from
:class:`~vibroacoustic.system.acoustic.AcousticModel`, and on the wet surface ``Gamma``
(normal ``n`` from the structure into the fluid, :mod:`vibroacoustic.physics.coupling`)

.. math::

    (K_{as})_{ij} = \int_\Gamma N^p_j\,(n\cdot N^u_i)\,dS,\qquad M_{as} = -\rho K_{as}^T .

The operator is unsymmetric and is kept so (no symmetrising change of variables). Each
block term keeps its scalar ``f_j(omega)``, so the joint operator is an
:class:`~vibroacoustic.system.affine.AffineOperator` over ``[u; p]`` with unknowns
``u`` numbered as the structure's (``structure.n_dofs``) followed by ``p`` numbered as the
fluid's (``acoustic.n_dofs``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence

import numpy as np
import scipy.sparse as sp
from skfem import ElementTetP2, ElementVector, FacetBasis

from ..mesh import facet_sides
from ..mesh.oriented import oriented_facets
from ..physics.coupling import wet_surface_coupling_form
from ..materials import SolidMaterial
from .acoustic import AcousticModel, robust_mapping
from .affine import MINUS_OMEGA_SQUARED, ONE, AffineLoad, AffineOperator, Coefficient, _select
from .design import DesignOperator
from .structure import StructuralModel

__all__ = ["COUPLINGS", "CoupledModel"]

#: How the structure and the fluid act on each other (:class:`CoupledModel`).
COUPLINGS = ("two_way", "one_way")

logger = logging.getLogger(__name__)


class CoupledModel:
    """Eq. (21) as an explicit block object.

    Parameters
    ----------
    structure : StructuralModel
    acoustic : AcousticModel
        On the same mesh (conforming wet surface).
    wet_surface : str
        Surface group between them; every facet must have a structural element on one
        side and a fluid element on the other.
    coupling : {"two_way", "one_way"}, optional
        ``two_way`` (default): Eq. (21). ``one_way``: the structure drives the fluid but
        the fluid's pressure does not load the structure (``K_as`` left out of the
        operator): the in-vacuo structure radiating into the fluid, a block-triangular
        system. For a light fluid (air) the difference is the fluid's added mass and
        radiation damping on the structure (measured: ``docs/pml.md``).

    Attributes
    ----------
    coupling : scipy.sparse.csr_matrix
        ``K_as``, ``(structure.n_dofs, acoustic.n_dofs)``.
    n_u, n_dofs : int
        Size of the ``u`` block and of ``[u; p]``.
    dofs : ndarray
        The joint unknowns (structure's, then the fluid's shifted by ``n_u``).
    """

    def __init__(self, structure: StructuralModel, acoustic: AcousticModel,
                 wet_surface: str, coupling: str = "two_way") -> None:
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling={coupling!r} is not allowed: must be one of "
                             f"{list(COUPLINGS)}")
        self.one_way = coupling == "one_way"
        if structure.mesh is not acoustic.mesh:
            raise ValueError("structure and acoustic models must be built on the same mesh "
                             "object (a conforming wet surface)")
        self.structure = structure
        self.acoustic = acoustic
        self.wet_surface = wet_surface
        mesh = structure.mesh
        groups = {k: v for k, v in (mesh.boundaries or {}).items() if not k.startswith("gmsh:")}
        if wet_surface not in groups:
            raise ValueError(f"wet_surface={wet_surface!r} is not in the mesh: it has "
                             f"{sorted(groups)}")
        facets = np.asarray(groups[wet_surface])
        solid = np.zeros(mesh.nelements, dtype=bool)
        solid[structure.elements] = True
        fluid = np.zeros(mesh.nelements, dtype=bool)
        fluid[acoustic.elements] = True
        s0, s1 = facet_sides(mesh, facets, solid)
        f0, f1 = facet_sides(mesh, facets, fluid)
        ok = (s0 & f1) | (s1 & f0)
        if not ok.all():
            raise ValueError(f"wet_surface={wet_surface!r}: {int((~ok).sum())} of "
                             f"{facets.size} facets do not separate a structural element from "
                             "a fluid element (does the fluid enclose the structure?)")
        self.wet_facets = oriented_facets(facets.astype(np.int32), np.where(s0, 0, 1))
        start = time.perf_counter()
        ub = self.wet_surface_basis()
        pb = FacetBasis(mesh, acoustic.element, facets=self.wet_facets, intorder=acoustic.intorder,
                        mapping=robust_mapping(mesh))
        kas_u = wet_surface_coupling_form.assemble(pb, ub).tocsr()  # (N_u, N_p)
        self.n_u = structure.n_dofs
        n_p = acoustic.n_dofs
        kas = sp.vstack([kas_u, sp.csr_matrix((self.n_u - kas_u.shape[0], n_p))]).tocsr()
        self.coupling = kas
        self.coupling_time_s = time.perf_counter() - start
        self.n_dofs = self.n_u + n_p
        self.dofs = np.concatenate([structure.dofs, self.n_u + acoustic.dofs])

    def wet_surface_basis(self) -> FacetBasis:
        """Vector P2 facet basis of the structure on the wet surface; ``w.n`` points from
        the structure into the fluid."""
        return FacetBasis(self.structure.mesh, ElementVector(ElementTetP2()),
                          facets=self.wet_facets, intorder=self.acoustic.intorder,
                          mapping=robust_mapping(self.structure.mesh))

    def blocks(self, materials: Mapping[str, SolidMaterial] | None = None
               ) -> dict[str, sp.spmatrix]:
        """The named blocks of Eq. (21): ``Ks, Ms, Kas, Mas`` (the fluid terms are
        ``acoustic.terms``). ``materials`` overrides structural subdomains' materials, as
        in :meth:`StructuralModel.stiffness`, without re-assembly; ``Ks`` is the constant
        stiffness, so viscoelastic materials raise there (:meth:`operator` holds their
        frequency-dependent terms)."""
        return {"Ks": self.structure.stiffness(materials), "Ms": self.structure.mass(materials),
                "Kas": self.coupling,
                "Mas": -self.acoustic.fluid.density * self.coupling.T.tocsr()}

    def operator(self, materials: Mapping[str, SolidMaterial] | None = None,
                 fluid_blocks: dict[Coefficient, sp.csr_matrix] | None = None, *,
                 active: np.ndarray | None = None, shared: dict | None = None
                 ) -> AffineOperator:
        """``A(omega)`` over ``[u; p]``, unsymmetric as in Eq. (21); ``materials`` as in
        :meth:`blocks`. Every term of :meth:`StructuralModel.operator` is embedded (the
        ``g(omega)`` and ``1/g(omega)`` terms of viscoelastic solids included); ``K_as``
        joins the ``1`` term and ``M_as`` the ``-omega^2`` term.

        ``active`` (increasing joint indices, e.g. :attr:`dofs`) gives the operator on
        those unknowns only, every block restricted before it is embedded: equal to
        ``operator(...).submatrix(active, active)`` to rounding, without the whole
        system's copy of the fluid's terms (on the reference glider's finest air band the
        set-up's peak). ``fluid_blocks``, a dict the caller keeps across calls of one
        ``active``, holds the fluid's terms embedded (one matrix per coefficient) once,
        so that the operators of several ``materials`` share them; ``shared`` (as for
        :class:`AffineOperator`) then makes them share their union and positions too."""
        return self._embedded(self.structure.operator(materials), fluid_blocks,
                              active=active, shared=shared)[0]

    def design_operator(self, designable: Sequence[str],
                        materials: Mapping[str, SolidMaterial] | None = None,
                        fluid_blocks: dict[Coefficient, sp.csr_matrix] | None = None, *,
                        active: np.ndarray | None = None) -> DesignOperator:
        """:meth:`operator` with the stiffness of each part in ``designable`` as terms of
        its own (:meth:`StructuralModel.design_operator
        <vibroacoustic.system.structure.StructuralModel.design_operator>`), not merged
        with the other terms of the same coefficient; equal to :meth:`operator` of the
        same ``materials`` (and ``active``) to rounding."""
        design = self.structure.design_operator(designable, materials)
        own = set(design.modulus_terms.values()) | set(design.pressure_terms.values())
        operator, where = self._embedded(design.operator, fluid_blocks, own, active=active)
        return DesignOperator(operator,
                              {k: where[i] for k, i in design.modulus_terms.items()},
                              {k: where[i] for k, i in design.pressure_terms.items()})

    def _active_parts(self, active: np.ndarray | None
                      ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The structural and pressure indices of joint ``active`` (``None``: all)."""
        if active is None:
            return None, None
        act = np.asarray(active)
        if act.ndim != 1 or act.size == 0 or act.dtype.kind not in "iu" \
                or act[0] < 0 or act[-1] >= self.n_dofs or np.any(np.diff(act) <= 0):
            raise ValueError(f"active of shape {act.shape} is not allowed: must be increasing "
                             f"joint indices in [0, {self.n_dofs})")
        split = int(np.searchsorted(act, self.n_u))
        return act[:split], act[split:] - self.n_u

    def _embedded(self, structural: AffineOperator,
                  fluid_blocks: dict[Coefficient, sp.csr_matrix] | None,
                  own: set[int] | frozenset[int] = frozenset(), *,
                  active: np.ndarray | None = None, shared: dict | None = None
                  ) -> tuple[AffineOperator, dict[int, int]]:
        """The structural operator embedded in ``[u; p]`` with the coupling and the
        fluid's terms, each block restricted to ``active`` first; the structural terms of
        index in ``own`` stay terms of their own. Returns the operator and where each of
        those terms is in it."""
        u_act, p_act = self._active_parts(active)

        def cut(matrix: sp.spmatrix, rows: np.ndarray | None, cols: np.ndarray | None
                ) -> sp.csr_matrix:
            if rows is None or cols is None:
                return sp.csr_matrix(matrix)
            return _select(sp.csr_matrix(matrix), rows, cols)

        kas = sp.csr_matrix(self.coupling.shape) if self.one_way else self.coupling
        mas = -self.acoustic.fluid.density * self.coupling.T.tocsr()
        kas, mas = cut(kas, u_act, p_act), cut(mas, p_act, u_act)
        n_u, n_p = kas.shape
        zu, zp = sp.csr_matrix((n_u, n_u)), sp.csr_matrix((n_p, n_p))
        zup, zpu = sp.csr_matrix((n_u, n_p)), sp.csr_matrix((n_p, n_u))
        entries: list[tuple[Coefficient, list[sp.spmatrix]]] = []
        merged: dict[Coefficient, list[sp.spmatrix]] = {}
        where: dict[int, int] = {}

        def add(coef: Coefficient, matrix: sp.spmatrix) -> None:
            if coef not in merged:
                merged[coef] = []
                entries.append((coef, merged[coef]))
            merged[coef].append(matrix)

        if ONE not in structural.coefficients:
            add(ONE, sp.bmat([[zu, kas], [zpu, zp]]))
        for i, (coef, full) in enumerate(zip(structural.coefficients, structural.matrices)):
            mat = cut(full, u_act, u_act)
            if i in own:
                where[i] = len(entries)
                entries.append((coef, [sp.bmat([[mat, zup], [zpu, zp]]).tocsr()]))
            elif coef == ONE:
                add(ONE, sp.bmat([[mat, kas], [zpu, zp]]))
            elif coef == MINUS_OMEGA_SQUARED:
                add(MINUS_OMEGA_SQUARED, sp.bmat([[mat, zup], [mas, zp]]))
            else:
                add(coef, sp.bmat([[mat, zup], [zpu, zp]]))
        blocks = {} if fluid_blocks is None else fluid_blocks
        if not blocks:  # the fluid's terms, one embedded matrix per coefficient
            fluid: dict[Coefficient, list[sp.spmatrix]] = {}
            for coef, term in self.acoustic.terms:
                fluid.setdefault(coef, []).append(term)
            for coef, mats in fluid.items():
                block = cut(sum(mats[1:], mats[0]), p_act, p_act)
                blocks[coef] = sp.bmat([[zu, zup], [zpu, block]]).tocsr()
                del block
            del fluid
        for coef, mat in blocks.items():
            add(coef, mat)
        # a term of one matrix is that matrix (a shared fluid block stays shared)
        return AffineOperator([(c, mats[0] if len(mats) == 1 else
                                sum(mats[1:], mats[0]).tocsr()) for c, mats in entries],
                              shared), where

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(u, p)`` parts of a joint vector."""
        return x[:self.n_u], x[self.n_u:]

    def structural_load(self, vector: np.ndarray) -> np.ndarray:
        """A structural load (e.g. ``structure.point_load(...)``) in the joint numbering."""
        out = np.zeros(self.n_dofs, dtype=np.result_type(vector, float))
        out[:self.n_u] = vector
        return out

    def pressure_load(self, boundary: str, pressure: complex) -> np.ndarray:
        """Joint load of a uniform ``pressure`` (Pa) on a structural surface, pushing
        against its outward normal (e.g. internal pressure on a cavity wall):
        :meth:`StructuralModel.pressure_load` in the joint numbering."""
        return self.structural_load(self.structure.pressure_load(boundary, pressure))

    def fluid_load(self, load: AffineLoad) -> AffineLoad:
        """An acoustic load (e.g. a normal-velocity source) in the joint numbering."""
        return load.embedded(self.n_dofs, self.n_u)
