r"""The structure: P2 elasticity on a tetrahedral mesh, assembled once per subdomain.

For each volume group ``s`` of the mesh three real matrices are assembled once,
``K_lambda,s``, ``K_mu,s`` (:mod:`vibroacoustic.physics.elasticity`) and the unit-density
mass ``M_s``. Materials then enter as scalars,

.. math::

    K = \sum_s (1 + i\eta_s) (\lambda_s K_{\lambda,s} + \mu_s K_{\mu,s}),\qquad
    M = \sum_s \rho_s M_s,

so changing a ring's rubber (hardness, Poisson ratio, loss factor) or making a ring
aluminium re-uses every matrix. The harmonic operator is the affine
``A(omega) = K - omega^2 M``. The matrices are those of the forms; they are computed as
batched element matrices (:mod:`vibroacoustic.system.elasticity_blocks`), 4-5x faster than
form-by-form assembly on the reference glider.

Subdomains listed in ``mixed`` use the locking-free Taylor-Hood P2/P1 form of
:mod:`vibroacoustic.physics.elasticity` instead: a P1 field ``p = lambda div u`` on their
vertices joins the unknowns after all displacement DOFs, and

.. math::

    K = \begin{bmatrix} K_{uu} & B^T \\ B & -\sum_s M_{p,s} / \lambda_s^* \end{bmatrix},
    \qquad
    M = \begin{bmatrix} M_{uu} & 0 \\ 0 & 0 \end{bmatrix},

with ``K_uu`` holding only ``mu_s^* K_mu,s`` for those subdomains (``*``: times
``1 + i eta``).

Subdomains whose material has a frequency-dependent modulus ``E (1 + i eta) g(omega)``
(:class:`~vibroacoustic.materials.FractionalZener`, constant Poisson ratio, so every
modulus scales with ``g``) get terms of their own in the affine operator,

.. math::

    A(\omega) = K_c + \sum_m g_m(\omega)\,K_m
        + \frac{1}{g_m(\omega)} \Big(-\sum_{s \in m} M_{p,s} / \lambda_s^*\Big)
        - \omega^2 M,

with ``K_c`` the stiffness of the other subdomains and the (material-free) coupling
``B``, ``K_m`` the static stiffness of the subdomains whose model is ``m`` (subdomains
with equal models share one term, so a reduced sweep has as few terms to project as
possible), and the ``1/g`` term only where such a subdomain is mixed (``lambda*(omega)
= lambda* g(omega)``). Without viscoelastic materials ``A = K - omega^2 M``, two terms.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTetP1, ElementTetP2, ElementVector, FacetBasis, Functional
from skfem.mesh import Mesh

from ..materials import FractionalZener, SolidMaterial
from ..physics.elasticity import body_force, surface_traction
from .affine import MINUS_OMEGA_SQUARED, ONE, AffineOperator
from .coefficients import Coefficient
from .design import DesignOperator
from .elasticity_blocks import SubdomainMatrices, assemble_subdomain_matrices

__all__ = ["StructuralModel", "SubdomainMatrices", "WHOLE_MESH", "viscoelastic_coefficients"]

logger = logging.getLogger(__name__)

#: Subdomain name that stands for every element of a mesh without volume groups.
WHOLE_MESH = "all"


def _subdomain_elements(mesh: Mesh) -> dict[str, np.ndarray]:
    groups = {k: np.asarray(v) for k, v in (mesh.subdomains or {}).items()
              if not k.startswith("gmsh:")}
    if not groups:
        return {WHOLE_MESH: np.arange(mesh.nelements)}
    return groups


def viscoelastic_coefficients(model: FractionalZener) -> tuple[Coefficient, Coefficient]:
    """The coefficients ``g(omega)`` and ``1 / g(omega)`` of a fractional Zener model
    (kinds ``fractional_zener`` and ``fractional_zener_inverse``, parameters ``(b, tau,
    alpha)``)."""
    label = "b={:g}, tau={:g} s, alpha={:g}".format(*model.parameters)
    return (Coefficient(f"g_fz({label})", kind="fractional_zener", parameters=model.parameters),
            Coefficient(f"1/g_fz({label})", kind="fractional_zener_inverse",
                        parameters=model.parameters))


class StructuralModel:
    """P2 (quadratic) linear elasticity with a material per volume group.

    Parameters
    ----------
    mesh : skfem.MeshTet or MeshTet2
        Tetrahedral mesh; ``mesh.subdomains`` names the volume groups (a mesh without
        them is one subdomain called ``"all"``). ``MeshTet2`` gives curved (quadratic)
        geometry.
    materials : mapping of str to SolidMaterial
        A material for the subdomains to model. Subdomains left out are not part of the
        structure (e.g. a fluid); an element in two listed subdomains is an error.
    mixed : sequence of str, optional
        Subdomains to model in the mixed P2/P1 form (nearly incompressible rubber).
    intorder : int, optional
        Quadrature order; default 4 (exact for the P2 mass on affine tetrahedra).

    Attributes
    ----------
    basis : skfem.Basis
        Vector P2 basis on the structural elements.
    pressure_basis : skfem.Basis or None
        P1 basis of the mixed subdomains; its DOF ``j`` is unknown ``basis.N + j``.
    blocks : dict of str to SubdomainMatrices
    dofs : ndarray
        The unknowns this structure touches (displacement, then pressure).
    """

    def __init__(self, mesh: Mesh, materials: Mapping[str, SolidMaterial], *,
                 mixed: Sequence[str] = (), intorder: int = 4) -> None:
        groups = _subdomain_elements(mesh)
        if not materials:
            raise ValueError("materials={} is not allowed: name at least one subdomain")
        unknown = sorted(set(materials) - set(groups))
        if unknown:
            raise ValueError(
                f"subdomain(s) {unknown} given in materials are not in the mesh: "
                f"it has {sorted(groups)}"
            )
        for name, mat in materials.items():
            if not isinstance(mat, SolidMaterial):
                raise ValueError(f"materials[{name!r}]={mat!r} is not allowed: must be a "
                                 "SolidMaterial")
        chosen = np.concatenate([groups[name] for name in materials])
        if np.unique(chosen).size != chosen.size:
            raise ValueError(f"subdomains {sorted(materials)} overlap: an element would get "
                             "two materials")
        not_modelled = sorted(set(mixed) - set(materials))
        if not_modelled:
            raise ValueError(f"mixed={list(mixed)!r} names subdomain(s) {not_modelled} that "
                             f"have no material: modelled are {sorted(materials)}")
        self.mesh = mesh
        self.materials = dict(materials)
        self.mixed = tuple(mixed)
        self.elements = np.sort(chosen)
        element = ElementVector(ElementTetP2())
        self.basis = Basis(mesh, element, intorder=intorder, elements=self.elements)
        self.pressure_basis = None
        if self.mixed:
            mixed_elements = np.sort(np.concatenate([groups[name] for name in self.mixed]))
            self.pressure_basis = Basis(mesh, ElementTetP1(), intorder=intorder,
                                        elements=mixed_elements)
        n_u = self.basis.N
        n_p = 0 if self.pressure_basis is None else self.pressure_basis.N
        self._n_u, self._n = n_u, n_u + n_p
        start = time.perf_counter()
        self.blocks: dict[str, SubdomainMatrices] = assemble_subdomain_matrices(
            self.basis, {name: groups[name] for name in materials}, self.mixed,
            self.pressure_basis)
        self.assembly_time_s = time.perf_counter() - start
        # DOFs touched by no structural element (e.g. inside a fluid) are not unknowns.
        dofs = [np.unique(self.basis.element_dofs)]
        if self.pressure_basis is not None:
            dofs.append(n_u + np.unique(self.pressure_basis.element_dofs))
        self.dofs = np.concatenate(dofs)
        logger.info("structure: %d subdomains (%d mixed), %d DOF, assembled in %.2f s",
                    len(self.blocks), len(self.mixed), self.dofs.size, self.assembly_time_s)

    @property
    def n_dofs(self) -> int:
        """Size of the global numbering: displacement DOFs, then pressure DOFs (if mixed),
        including DOFs outside the structure."""
        return self._n

    def _material(self, name: str, materials: Mapping[str, SolidMaterial] | None
                  ) -> SolidMaterial:
        if materials is not None and name in materials:
            return materials[name]
        return self.materials[name]

    def stiffness(self, materials: Mapping[str, SolidMaterial] | None = None) -> sp.csr_matrix:
        """``K = sum_s (1 + i eta_s)(lambda_s K_lambda,s + mu_s K_mu,s)``, N/m.

        ``materials`` overrides some or all subdomains' materials, without re-assembly.

        Raises
        ------
        ValueError
            If a material has a viscoelastic model: its stiffness depends on frequency
            (use :meth:`stiffness_at` or :meth:`operator`).
        """
        self._check_override(materials)
        viscoelastic = sorted(name for name in self.blocks
                              if self._material(name, materials).viscoelastic is not None)
        if viscoelastic:
            raise ValueError(f"subdomain(s) {viscoelastic} have a frequency-dependent "
                             "(viscoelastic) modulus: their stiffness is stiffness_at(omega) "
                             "or a term of operator()")
        names = set(self.blocks)
        return self._stiffness_part(materials, names, names, coupling=True)

    def stiffness_at(self, omega: float,
                     materials: Mapping[str, SolidMaterial] | None = None) -> sp.csr_matrix:
        """``K(omega)``, N/m: every term of :meth:`operator` but the mass one, at angular
        frequency ``omega`` (rad/s); equal to :meth:`stiffness` for constant materials."""
        self._check_override(materials)
        return AffineOperator(self._stiffness_terms(materials))(omega)

    def _stiffness_part(self, materials: Mapping[str, SolidMaterial] | None,
                        displacement: set[str], pressure: set[str], *,
                        coupling: bool) -> sp.csr_matrix:
        """The static stiffness of some subdomains: ``mu K_mu + lambda K_lambda`` of those in
        ``displacement``, ``-M_p / lambda`` of the mixed ones in ``pressure`` and, with
        ``coupling``, the coupling ``B`` of every mixed subdomain (it has no material)."""
        n_u, n = self._n_u, self._n
        kuu = sp.csr_matrix((n_u, n_u), dtype=complex)
        b = sp.csr_matrix((n - n_u, n_u))
        kpp = sp.csr_matrix((n - n_u, n - n_u), dtype=complex)
        for name, block in self.blocks.items():
            lam, mu = self._material(name, materials).lame_parameters
            if name in displacement:
                kuu = kuu + mu * block.shear
                if block.divergence is not None:
                    kuu = kuu + lam * block.divergence
            if block.divergence is None:  # a mixed subdomain: it has coupling and pressure_mass
                assert block.pressure_mass is not None
                if coupling:
                    b = b + block.coupling
                if name in pressure:
                    kpp = kpp - block.pressure_mass / lam
        if n == n_u:
            return kuu.tocsr()
        return sp.bmat([[kuu, b.T], [b, kpp]], format="csr")

    def _stiffness_terms(self, materials: Mapping[str, SolidMaterial] | None,
                         exclude: set[str] | None = None
                         ) -> list[tuple[Coefficient, sp.csr_matrix]]:
        """``[(1, K_c), (g_m, K_m), (1/g_m, P_m), ...]``: the frequency-independent stiffness
        first (left out when it is empty: every subdomain viscoelastic, none mixed), then
        per viscoelastic model its displacement and (if mixed) pressure parts; without the
        material stiffness of the subdomains in ``exclude`` (their coupling ``B`` stays)."""
        left_out = exclude or set()
        by_model: dict[FractionalZener, list[str]] = {}
        for name in self.blocks:
            model = self._material(name, materials).viscoelastic
            if model is not None and name not in left_out:
                by_model.setdefault(model, []).append(name)
        constant = (set(self.blocks) - left_out
                    - {n for names in by_model.values() for n in names})
        any_mixed = any(block.divergence is None for block in self.blocks.values())
        terms = []
        if constant or any_mixed:
            terms.append((ONE, self._stiffness_part(materials, constant, constant,
                                                    coupling=True)))
        for model, names in by_model.items():
            g, inverse = viscoelastic_coefficients(model)
            terms.append((g, self._stiffness_part(materials, set(names), set(), coupling=False)))
            mixed = {n for n in names if self.blocks[n].divergence is None}
            if mixed:
                terms.append((inverse, self._stiffness_part(materials, set(), mixed,
                                                            coupling=False)))
        return terms

    def mass(self, materials: Mapping[str, SolidMaterial] | None = None) -> sp.csr_matrix:
        """Consistent mass ``M = sum_s rho_s M_s``, kg."""
        self._check_override(materials)
        total = sp.csr_matrix((self._n_u, self._n_u))
        for name, block in self.blocks.items():
            total = total + self._material(name, materials).density * block.mass
        if self._n == self._n_u:
            return total.tocsr()
        return sp.block_diag([total, sp.csr_matrix((self._n - self._n_u,) * 2)], format="csr")

    def operator(self, materials: Mapping[str, SolidMaterial] | None = None) -> AffineOperator:
        """``A(omega) = K(omega) - omega^2 M`` as an :class:`AffineOperator`.

        With constant materials, the two terms ``(1, K)`` and ``(-omega^2, M)``; with
        viscoelastic ones, the stiffness terms of the module's equation (``1``, then ``g_m``
        and ``1 / g_m`` per model ``m``) before the mass term. ``materials`` overrides
        some or all subdomains' materials, without re-assembly.
        """
        self._check_override(materials)
        return AffineOperator([*self._stiffness_terms(materials),
                               (MINUS_OMEGA_SQUARED, self.mass(materials))])

    def design_operator(self, designable: Sequence[str],
                        materials: Mapping[str, SolidMaterial] | None = None
                        ) -> DesignOperator:
        """``A(omega)`` with the stiffness of each part in ``designable`` as terms of its
        own (:mod:`vibroacoustic.system.design`): a design that multiplies a part's
        modulus by ``s`` scales its terms by ``s`` and ``1 / s``, with no re-assembly.
        Equal to :meth:`operator` of the same ``materials`` (the terms are only split).

        Raises
        ------
        ValueError
            For a part that is not a subdomain of this structure, or none given.
        """
        self._check_override(materials)
        chosen = list(dict.fromkeys(designable))
        unknown = sorted(set(chosen) - set(self.blocks))
        if not chosen or unknown:
            raise ValueError(f"designable={list(designable)!r} is not allowed: name one or more "
                             f"of the subdomains {sorted(self.blocks)}")
        rest = self._stiffness_terms(materials, exclude=set(chosen))
        terms = list(rest)
        modulus: dict[str, int] = {}
        pressure: dict[str, int] = {}
        for name in chosen:
            model = self._material(name, materials).viscoelastic
            g, inverse = (ONE, ONE) if model is None else viscoelastic_coefficients(model)
            modulus[name] = len(terms)
            terms.append((g, self._stiffness_part(materials, {name}, set(), coupling=False)))
            if self.blocks[name].divergence is None:  # mixed: its pressure block
                pressure[name] = len(terms)
                terms.append((inverse, self._stiffness_part(materials, set(), {name},
                                                            coupling=False)))
        terms.append((MINUS_OMEGA_SQUARED, self.mass(materials)))
        return DesignOperator(AffineOperator(terms), modulus, pressure)

    def _check_override(self, materials: Mapping[str, SolidMaterial] | None) -> None:
        if materials is None:
            return
        unknown = sorted(set(materials) - set(self.blocks))
        if unknown:
            raise ValueError(f"subdomain(s) {unknown} are not part of this structure: it has "
                             f"{sorted(self.blocks)}")

    # --- boundaries and loads -------------------------------------------------------

    def facets(self, boundary: str) -> np.ndarray:
        """Facet indices of the named boundary (surface group)."""
        groups = {k: v for k, v in (self.mesh.boundaries or {}).items()
                  if not k.startswith("gmsh:")}
        if boundary not in groups:
            raise ValueError(f"boundary={boundary!r} is not in the mesh: it has {sorted(groups)}")
        return np.asarray(groups[boundary])

    def boundary_dofs(self, boundary: str, components: tuple[int, ...] = (0, 1, 2)
                      ) -> np.ndarray:
        """DOFs (vertex and edge) of the named boundary, for the given components 0, 1, 2."""
        for c in components:
            if c not in (0, 1, 2):
                raise ValueError(f"components={components!r} is not allowed: entries 0, 1 or 2")
        view = self.basis.get_dofs(self.facets(boundary))
        return np.sort(np.concatenate([view.all(f"u^{c + 1}") for c in components]))

    def component_of_dofs(self, dofs: np.ndarray) -> np.ndarray:
        """Displacement component (0, 1, 2) of each DOF: P2 vector DOFs interleave x, y, z."""
        return np.asarray(dofs) % 3

    def area(self, boundary: str) -> float:
        """Area of the named boundary, m^2."""
        fb = FacetBasis(self.mesh, ElementTetP2(), facets=self.facets(boundary))
        return float(Functional(lambda w: 1.0 + 0.0 * w.x[0]).assemble(fb))

    def surface_load(self, boundary: str, force: np.ndarray) -> np.ndarray:
        """Load vector of a total ``force`` (N, 3-vector) spread as uniform traction."""
        fb = FacetBasis(self.mesh, self.basis.elem, facets=self.facets(boundary), intorder=4)
        load = surface_traction(np.asarray(force, float) / self.area(boundary)).assemble(fb)
        return self._pad(load)

    def pressure_load(self, boundary: str, pressure: complex) -> np.ndarray:
        """Load vector of a uniform ``pressure`` (Pa) on the named boundary, pushing into
        the structure (against its outward normal ``n``, as the fluid in a cavity would):
        ``-int p (n . v) dS`` (:data:`~vibroacoustic.physics.coupling.pressure_traction_form`).

        Raises
        ------
        ValueError
            If the structure lies on both sides of some facets (no outward normal there)
            or on neither.
        """
        from ..mesh import facet_sides, orient_facets
        from ..physics.coupling import pressure_traction_form
        from ..mesh.mapping import robust_mapping

        facets = self.facets(boundary)
        solid = np.zeros(self.mesh.nelements, dtype=bool)
        solid[self.elements] = True
        side0, side1 = facet_sides(self.mesh, facets, solid)
        if np.any(side0 & side1):
            raise ValueError(f"surface {boundary!r} has structure on both sides of some facets; "
                             "a pressure acts on a surface of the structure")
        fb = FacetBasis(self.mesh, ElementVector(ElementTetP2()),
                        facets=orient_facets(self.mesh, facets, solid, boundary),
                        mapping=robust_mapping(self.mesh))
        load = pressure_traction_form.assemble(fb, pressure=np.full(fb.dx.shape,
                                                                    complex(pressure)))
        return self._pad(load)

    def point_load(self, point: np.ndarray, force: np.ndarray) -> np.ndarray:
        """Load vector of a point ``force`` (N) at ``point`` (m): ``P^T F`` with P the
        P2 interpolation at the point (work-equivalent)."""
        probe = self.basis.probes(np.asarray(point, float).reshape(3, 1))
        return self._pad(np.asarray(probe.T @ np.asarray(force, float).reshape(3)).ravel())

    def _pad(self, displacement_vector: np.ndarray) -> np.ndarray:
        """Extend a displacement-space vector with zeros for the pressure unknowns."""
        out = np.zeros(self._n, dtype=displacement_vector.dtype)
        out[:self._n_u] = displacement_vector
        return out

    def gravity_load(self, acceleration: np.ndarray,
                     parts: Sequence[str] | None = None,
                     materials: Mapping[str, SolidMaterial] | None = None) -> np.ndarray:
        """Load vector of the body force ``rho g`` (``g`` in m/s^2) on every subdomain (or
        on those named in ``parts``), with the densities of ``materials`` (overrides, as in
        :meth:`operator`)."""
        self._check_override(materials)
        groups = _subdomain_elements(self.mesh)
        chosen = list(self.blocks) if parts is None else list(parts)
        unknown = sorted(set(chosen) - set(self.blocks))
        if unknown:
            raise ValueError(f"parts={list(parts or ())!r} is not allowed: {unknown} are not "
                             f"subdomains of this structure ({sorted(self.blocks)})")
        total = np.zeros(self._n)
        for name in chosen:
            sub = Basis(self.mesh, self.basis.elem, elements=groups[name])
            rho = self._material(name, materials).density
            total[:self._n_u] += body_force(rho * np.asarray(acceleration, float)).assemble(sub)
        return total

    def rigid_body_modes(self) -> np.ndarray:
        """The six rigid-body fields (3 translations, 3 rotations), ``(n_dofs, 6)``; zero
        pressure in mixed subdomains."""
        x = self.basis.doflocs  # (3, N): location of each DOF
        comp = np.arange(self.basis.N) % 3
        modes = np.zeros((self._n, 6))
        u = modes[: self.basis.N]  # a view: the displacement rows
        for c in range(3):
            u[comp == c, c] = 1.0
        # Rotation about axis a: u = e_a x r.
        for a, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
            u[comp == j, 3 + a] = x[i, comp == j]
            u[comp == i, 3 + a] = -x[j, comp == i]
        return modes

