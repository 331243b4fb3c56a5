r"""The fluid: P2 Helmholtz with a spherical or box PML or an absorbing boundary, assembled once.

The operator on the pressure unknowns (density-scaled forms of
:mod:`vibroacoustic.physics.acoustics`) is affine in ``omega``; with
``w^ = omega - i omega_s`` the (optionally shifted) stretch frequency,

.. math::

    A_a(\omega) = K_a - \omega^2 M_a
      + \underbrace{\beta T
      - \omega^2 (\beta M_1 + \beta^2 M_2 + \beta^3 M_3)
      + \sum_{k=1}^{K} \frac{R_{0,k} + 2\beta R_{1,k} + \beta^2 R_{2,k}}{1 + \beta q_k}
      + \text{termination}}_{\text{PML}, \ \beta = \alpha / \hat w}
      + \underbrace{\frac{i\omega}{c} B + \frac{1}{R} B
      + \frac{R}{2(1 + i\omega R/c)} G}_{\text{ABC}},

``alpha = -i`` (``s = 1 - i sigma / omega``), ``K_a`` the Laplacian on the fluid plus the
tangential PML part, ``M_a`` the fluid and PML mass over ``c^2``, ``T`` the layer's
tangential and cross terms, ``M_1, M_2, M_3`` the layer's mass weighted by the coefficients
of ``det J`` (over ``c^2``), ``R_{m,k}`` its radial stiffness weighted by the Lagrange
polynomial ``L_k(q)`` of the interpolated radial factor and ``1``, ``tau``, ``tau^2 + sigma^2
|P grad rho|^2`` (the map of :mod:`vibroacoustic.physics.acoustics`), ``B`` and ``G`` the
boundary mass and surface-gradient matrices; the termination is that of
:meth:`AcousticModel._assemble_pml_termination` (7 terms). With ``K`` nodes this is ``6 + 3K +
7`` terms (51 for 15 nodes), all on the pattern of the P2 fluid matrix: evaluating the
operator at a frequency is one weighted sum of stored arrays, no assembly (timings:
``benchmarks/README.md``; deviations from closed forms per mesh kind: ``docs/pml.md``).

A box layer (:class:`~vibroacoustic.physics.box_pml.BoxPMLProfile`) has the same kinds of
terms: ``det J`` as ``beta M_1 + beta^2 M_2 + beta^3 M_3``, the diagonal tensor through the
interpolated ``1 / (1 + beta sigma_i)`` (three matrices per node, summed over the three
directions) and, on its outer walls, the plane-wave condition (three matrices): ``4 + 3K
+ 3`` terms besides the fluid's two.

Every coefficient is data (:mod:`vibroacoustic.system.coefficients`): the kinds
``pml_tangential``, ``pml_mass`` (power 1 to 3), ``pml_radial`` (term 0 to 2, per node
``q_k``), ``pml_i_omega``, ``pml_bgt_curvature`` and ``pml_bgt_curvature_slope`` with the
profile's ``alpha`` and ``omega_s`` as parameters, and ``bgt_curvature`` ``(R, c)`` for the
ABC.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike
from skfem import Basis, ElementTetP1, ElementTetP2, FacetBasis
from skfem.mesh import Mesh

from ..materials import FluidMaterial
from ..mesh import facet_sides
from ..mesh.mapping import robust_mapping
from ..mesh.oriented import oriented_facets
from ..physics.acoustics import (
    PMLProfile,
    StretchInterpolant,
    boundary_mass_form,
    boundary_source_form,
    helmholtz_mass_form,
    helmholtz_stiffness_form,
    radial_cross_form,
    surface_gradient_form,
    tangential_stiffness_form,
    weighted_mass_form,
    weighted_surface_gradient_form,
)
from ..physics.box_pml import BoxPMLProfile
from . import box_layer
from .layer_forms import WeightedDirectionalForm as _WeightedRadialForm
from .layer_forms import pml_coefficient as _pml_coefficient
from .structure import WHOLE_MESH
from .affine import (
    I_OMEGA,
    MINUS_OMEGA_SQUARED,
    ONE,
    AffineLoad,
    AffineOperator,
    Coefficient,
)

__all__ = ["AcousticModel", "AffineLoad", "MIN_ELEMENTS_PER_WAVELENGTH", "robust_mapping"]

logger = logging.getLogger(__name__)

#: Below this many P2 elements per wavelength :meth:`AcousticModel.check_resolution`
#: warns (about 8 nodes per wavelength; the sphere tests measured 0.05 dB at 4-5).
MIN_ELEMENTS_PER_WAVELENGTH = 3.0


def _groups(mapping: dict | None) -> dict[str, np.ndarray]:
    return {k: np.asarray(v) for k, v in (mapping or {}).items() if not k.startswith("gmsh:")}


def _volume_groups(mesh: Mesh) -> dict[str, np.ndarray]:
    groups = _groups(mesh.subdomains)
    return groups if groups else {WHOLE_MESH: np.arange(mesh.nelements)}


def _pick(groups: dict[str, np.ndarray], wanted: Sequence[str], kind: str) -> np.ndarray:
    missing = [n for n in wanted if n not in groups]
    if missing:
        raise ValueError(f"{kind} {missing} not in the mesh: it has {sorted(groups)}")
    if not wanted:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.concatenate([groups[n] for n in wanted]))


class AcousticModel:
    """Helmholtz (P2 by default, or P1) in a fluid, with a spherical PML and/or a Bayliss-Turkel boundary.

    Parameters
    ----------
    mesh : skfem.MeshTet1 or MeshTet2
        With named ``subdomains`` and ``boundaries``.
    fluid : FluidMaterial
        The medium (water, air, any density and sound speed).
    fluid_subdomains : sequence of str
        Volume groups of physical fluid (``"all"`` for a mesh without volume groups).
    pml_subdomains : sequence of str, optional
        Volume groups of the PML (requires ``pml``).
    pml : PMLProfile or BoxPMLProfile, optional
        Its absorption profile: a spherical layer (``inner_radius`` measured from
        ``centre``) or a Cartesian layer on a box
        (:class:`~vibroacoustic.physics.box_pml.BoxPMLProfile`, :meth:`_assemble_box_pml`).
    centre : 3-vector, optional
        Centre of the PML and absorbing spheres, m (default origin).
    absorbing_boundary : str, optional
        Surface group carrying the Bayliss-Turkel condition (a sphere about ``centre``).
    abc_order : int, optional
        0 (plane wave, ``d_n p = -ik p``: exact for a plane wave at normal incidence, on
        any boundary shape), 1 or 2 (Bayliss-Turkel on a sphere, default 2).
    abc_radius : float, optional
        Radius of that sphere; default the mean distance of its facet nodes from
        ``centre``.
    pml_outer : str, optional
        The PML's outer surface group. Given, it carries the Bayliss-Turkel condition in the
        stretched coordinate (:meth:`_assemble_pml_termination`); left out, the outer wall
        is rigid. Give it: at low ``kR`` the layer compresses the near field rather than
        absorbing it, and the rigid wall then reflects it (measured on the sphere tests).
        With a box layer it carries the plane-wave condition in the stretched coordinate
        (:meth:`_assemble_box_termination`), and must be given exactly when the profile's
        ``termination`` is ``"plane_wave"``.
    pml_termination_order : int, optional
        1 or 2 (default) for that condition.
    intorder : int, optional
        Quadrature order (default 4).
    element_order : int, optional
        Pressure element: 2 (``ElementTetP2``, default) or 1 (``ElementTetP1``). See
        ``benchmarks/bench_fluid_element_order.py`` for accuracy per cost.

    Attributes
    ----------
    basis : skfem.Basis
        Scalar ``element`` on the fluid and PML elements; its global numbering is the pressure
        numbering (``n_dofs``), of which ``dofs`` are unknowns.
    element : skfem.Element
        The scalar pressure element (``ElementTetP2()`` or ``ElementTetP1()``); every
        pressure basis of this model (facet, coupling, post-processing) uses it.
    element_order : int
    element_mask : ndarray of bool
        True for the fluid and PML elements.
    assembly_time_s : float
    """

    def __init__(self, mesh: Mesh, fluid: FluidMaterial, fluid_subdomains: Sequence[str], *,
                 pml_subdomains: Sequence[str] = (),
                 pml: PMLProfile | BoxPMLProfile | None = None,
                 centre: Sequence[float] = (0.0, 0.0, 0.0),
                 absorbing_boundary: str | None = None, abc_order: int = 2,
                 abc_radius: float | None = None, pml_outer: str | None = None,
                 pml_termination_order: int = 2, intorder: int = 4,
                 element_order: int = 2) -> None:
        if not isinstance(fluid, FluidMaterial):
            raise ValueError(f"fluid={fluid!r} is not allowed: must be a FluidMaterial")
        if not fluid_subdomains:
            raise ValueError("fluid_subdomains=() is not allowed: name the fluid volume(s)")
        if bool(pml_subdomains) != (pml is not None):
            raise ValueError(f"pml_subdomains={list(pml_subdomains)!r} and pml={pml!r}: give "
                             "both (a PML) or neither")
        if pml_outer is not None and pml is None:
            raise ValueError(f"pml_outer={pml_outer!r} needs a PML (pml=...)")
        if pml is not None and not isinstance(pml, (PMLProfile, BoxPMLProfile)):
            raise ValueError(f"pml={pml!r} is not allowed: a PMLProfile (spherical layer) or "
                             "a BoxPMLProfile (Cartesian layer)")
        if isinstance(pml, BoxPMLProfile) and (pml_outer is None) != (pml.termination == "rigid"):
            raise ValueError(f"pml_outer={pml_outer!r} with the box layer's termination="
                             f"{pml.termination!r}: the plane-wave termination needs the "
                             "outer surface group, a rigid one takes none")
        if pml_termination_order not in (1, 2):
            raise ValueError(f"pml_termination_order={pml_termination_order!r} is not "
                             "allowed: 1 or 2")
        if isinstance(abc_order, bool) or abc_order not in (0, 1, 2):
            raise ValueError(f"abc_order={abc_order!r} is not allowed: 0 (plane wave), 1 or "
                             "2 (Bayliss-Turkel)")
        if isinstance(element_order, bool) or element_order not in (1, 2):
            raise ValueError(f"element_order={element_order!r} is not allowed: 1 (P1) or "
                             "2 (P2)")
        if pml is not None and pml.sound_speed != fluid.sound_speed:
            raise ValueError(f"pml.sound_speed={pml.sound_speed!r} differs from the fluid's "
                             f"{fluid.sound_speed!r}")
        volumes = _volume_groups(mesh)
        self.mesh = mesh
        self.fluid = fluid
        self.pml = pml
        self.centre = np.asarray(centre, dtype=float).reshape(3)
        self.intorder = intorder
        self.element_order = int(element_order)
        self.element = ElementTetP2() if element_order == 2 else ElementTetP1()
        self.fluid_elements = _pick(volumes, fluid_subdomains, "fluid subdomain(s)")
        self.pml_elements = _pick(volumes, pml_subdomains, "PML subdomain(s)")
        if np.intersect1d(self.fluid_elements, self.pml_elements).size:
            raise ValueError("fluid and PML subdomains overlap")
        self.elements = np.union1d(self.fluid_elements, self.pml_elements)
        self.element_mask = np.zeros(mesh.nelements, dtype=bool)
        self.element_mask[self.elements] = True
        self.basis = Basis(mesh, self.element, intorder=intorder, elements=self.elements)
        self.n_dofs = self.basis.N
        self.dofs = np.unique(self.basis.element_dofs)
        self.absorbing_boundary = absorbing_boundary
        self.abc_order = abc_order
        self.abc_radius: float | None = None
        #: The interpolation of the PML's radial factor (``None`` without a PML).
        self.pml_stretch: StretchInterpolant | None = None

        self._assembly_options = (abc_radius, pml_outer, pml_termination_order)
        self._terms: list[tuple[Coefficient, sp.spmatrix]] | None = None
        start = time.perf_counter()
        self._terms = self._assemble_terms()
        self.assembly_time_s = time.perf_counter() - start
        logger.info("acoustics: %d DOF, %d affine terms, assembled in %.2f s",
                    self.dofs.size, len(self._terms), self.assembly_time_s)

    @property
    def terms(self) -> list[tuple[Coefficient, sp.spmatrix]]:
        """The affine terms ``(f_j, A_j)`` over the pressure numbering; assembled again
        (and kept) on first use after :meth:`release_terms`."""
        if self._terms is None:
            start = time.perf_counter()
            self._terms = self._assemble_terms()
            logger.info("acoustics: %d released affine terms assembled again in %.2f s",
                        len(self._terms), time.perf_counter() - start)
        return self._terms

    def release_terms(self) -> None:
        """Drop the assembled terms: a caller that keeps its own copy of them (restricted,
        embedded in a coupled operator) need not hold both. :attr:`terms` assembles them
        again where they are asked for later."""
        self._terms = None

    def _assemble_terms(self) -> list[tuple[Coefficient, sp.spmatrix]]:
        """The Helmholtz, PML and boundary terms of the model's options."""
        abc_radius, pml_outer, pml_termination_order = self._assembly_options
        pml, mesh, element, intorder = self.pml, self.mesh, self.element, self.intorder
        c2 = self.fluid.sound_speed ** 2
        fb = Basis(mesh, element, intorder=intorder, elements=self.fluid_elements)
        stiffness = helmholtz_stiffness_form.assemble(fb)
        mass = helmholtz_mass_form.assemble(fb) / c2
        terms: list[tuple[Coefficient, sp.spmatrix]] = []
        if isinstance(pml, BoxPMLProfile):
            pml_terms, pml_k, pml_m = self._assemble_box_pml(pml, c2)
            stiffness = stiffness + pml_k
            mass = mass + pml_m
            terms += pml_terms
        elif pml is not None:
            pml_terms, pml_k, pml_m = self._assemble_pml(pml, c2)
            stiffness = stiffness + pml_k
            mass = mass + pml_m
            terms += pml_terms
        terms = [(ONE, stiffness), (MINUS_OMEGA_SQUARED, mass)] + terms
        if self.absorbing_boundary is not None:
            terms += self._assemble_abc(self.absorbing_boundary, self.abc_order, abc_radius)
        if pml_outer is not None and isinstance(pml, BoxPMLProfile):
            terms += self._assemble_box_termination(pml_outer)
        elif pml_outer is not None:
            terms += self._assemble_pml_termination(pml_outer, pml_termination_order)
        return terms

    # --- assembly -----------------------------------------------------------------

    def _assemble_pml(self, pml: PMLProfile, c2: float
                      ) -> tuple[list[tuple[Coefficient, sp.spmatrix]], sp.spmatrix, sp.spmatrix]:
        """The layer's matrices for the map ``x~ = x + beta Sigma(rho) e_r`` of
        :mod:`vibroacoustic.physics.acoustics`; returns the terms with frequency-dependent
        coefficients and the parts with coefficients ``1`` and ``-omega^2``."""
        mesh, elems, order = self.mesh, self.pml_elements, self.intorder
        p2 = Basis(mesh, self.element, intorder=order, elements=elems)
        p1 = Basis(mesh, ElementTetP1(), intorder=order, elements=elems)
        self._check_pml_radii(pml, mesh.p[:, np.unique(mesh.t[:, elems])])
        nodal_rho = np.linalg.norm(p1.doflocs - self.centre[:, None], axis=0)
        rho = p1.interpolate(nodal_rho)  # continuous, linear in each reference element
        x = np.asarray(p2.global_coordinates()) - self.centre[:, None, None]
        w = pml.map_weights(x, np.asarray(rho), np.asarray(rho.grad))
        interp = StretchInterpolant.fit(float(w.q.min(initial=0.0)), float(w.q.max(initial=0.0)),
                                        float(pml.frequency_shift or 0.0), pml.stretch_scale,
                                        pml.stretch_tolerance)
        self.pml_stretch = interp
        kw = {"rhat": w.rhat}
        ones = np.ones_like(w.tau)
        t0 = tangential_stiffness_form.assemble(p2, weight=ones, **kw)
        t_beta = (tangential_stiffness_form.assemble(p2, weight=w.q, **kw)
                  - radial_cross_form.assemble(p2, v=w.cross, **kw))
        tau, q = w.tau, w.q
        m0 = weighted_mass_form.assemble(p2, weight=ones) / c2
        m1 = weighted_mass_form.assemble(p2, weight=2 * tau + q) / c2
        m2 = weighted_mass_form.assemble(p2, weight=tau ** 2 + 2 * q * tau) / c2
        m3 = weighted_mass_form.assemble(p2, weight=q * tau ** 2) / c2
        terms: list[tuple[Coefficient, sp.spmatrix]] = [
            (_pml_coefficient("alpha/omega^", "pml_tangential", pml), t_beta),
            (_pml_coefficient("-omega^2 alpha/omega^", "pml_mass", pml, 1), m1),
            (_pml_coefficient("-omega^2 alpha^2/omega^^2", "pml_mass", pml, 2), m2),
            (_pml_coefficient("-omega^2 alpha^3/omega^^3", "pml_mass", pml, 3), m3),
        ]
        # (1 + beta tau)^2 + beta^2 sigma^2 |g_t|^2 = 1 + 2 beta tau + beta^2 radial2, over
        # 1 + beta q ~ sum_k L_k(q) / (1 + beta q_k): three matrices per node.
        radial = _WeightedRadialForm(p2, w.rhat)
        for k, (qk, lk) in enumerate(zip(interp.nodes, interp.weights(q))):
            for m, (name, weight) in enumerate((
                    (f"omega^/(omega^+alpha q_{k})", lk),
                    (f"2 alpha/(omega^+alpha q_{k})", lk * tau),
                    (f"alpha^2/(omega^(omega^+alpha q_{k}))", lk * w.radial2))):
                terms.append((_pml_coefficient(name, "pml_radial", pml, float(qk), m),
                               radial.assemble(weight)))
        logger.info("PML: %d interpolation nodes for q in [%.4g, %.4g] 1/s (error %.1e)",
                    interp.nodes.size, float(q.min()), float(q.max()), interp.max_error)
        return terms, t0, m0

    def _assemble_box_pml(self, pml: BoxPMLProfile, c2: float
                          ) -> tuple[list[tuple[Coefficient, sp.spmatrix]], sp.spmatrix,
                                     sp.spmatrix]:
        """The Cartesian layer (:func:`~vibroacoustic.system.box_layer.box_layer_terms`)."""
        elems = self.pml_elements
        box_layer.check_box_layer(pml, self.mesh.p[:, np.unique(self.mesh.t[:, elems])])
        p2 = Basis(self.mesh, self.element, intorder=self.intorder, elements=elems)
        terms, zero, m0, self.pml_stretch = box_layer.box_layer_terms(p2, pml, c2)
        return terms, zero, m0

    def _assemble_box_termination(self, boundary: str) -> list[tuple[Coefficient, sp.spmatrix]]:
        """The plane-wave condition on the box layer's outer walls
        (:func:`~vibroacoustic.system.box_layer.box_termination_terms`)."""
        assert isinstance(self.pml, BoxPMLProfile)
        return box_layer.box_termination_terms(self.facet_basis(boundary), self.pml,
                                               self.fluid.sound_speed, boundary)

    def _check_pml_radii(self, pml: PMLProfile, points: np.ndarray) -> None:
        """The layer's vertices must span ``R .. R + L`` about the centre (both ends to 5 %
        of ``L``; the spheres are polyhedral): otherwise the profile is not that of the
        mesh."""
        r = np.linalg.norm(points - self.centre[:, None], axis=0)
        lo, hi = pml.inner_radius, pml.inner_radius + pml.thickness
        slack = 0.05 * pml.thickness
        if abs(r.min() - lo) > slack or abs(r.max() - hi) > slack:
            raise ValueError(f"the PML elements span r = {r.min():.4g} .. {r.max():.4g} m about "
                             f"{self.centre.tolist()}, but the profile is for {lo:.4g} .. "
                             f"{hi:.4g} m: is the PML profile's inner_radius/thickness (or the "
                             "centre) that of the mesh?")

    def _assemble_abc(self, boundary: str, order: int, radius: float | None
                      ) -> list[tuple[Coefficient, sp.spmatrix]]:
        fb = self.facet_basis(boundary)
        if radius is None:
            pts = self.mesh.p[:, np.unique(self.mesh.facets[:, fb.find])]
            radius = float(np.linalg.norm(pts - self.centre[:, None], axis=0).mean())
        self.abc_radius = radius
        c = self.fluid.sound_speed
        bmass = boundary_mass_form.assemble(fb)
        terms: list[tuple[Coefficient, sp.spmatrix]] = [(I_OMEGA, bmass / c)]
        if order >= 1:
            terms.append((ONE, bmass / radius))
        if order == 2:
            grad_s = surface_gradient_form.assemble(fb)
            terms.append((Coefficient("R/(2(1+i omega R/c))", kind="bgt_curvature",
                                      parameters=(radius, c)), grad_s))
        return terms

    def _assemble_pml_termination(self, boundary: str, order: int
                                  ) -> list[tuple[Coefficient, sp.spmatrix]]:
        """Bayliss-Turkel condition in the stretched coordinate at the PML's outer wall.

        On the wall ``rho = R + L``, so the map is ``x~ = x + beta Sigma_o e_r``: ``r~ = r
        s~``, ``s~ = 1 + beta tau``, ``tau = Sigma_o / r`` with ``r = |x|`` the distance of
        each quadrature point (``R_o`` on a curved wall, less on flat facets). Nanson's
        formula with the map's Jacobian gives ``(n~ . e_r) dS~ = s~^2 (n . e_r) dS``, so the
        radial condition ``d_r~ p = -(ik + 1/r~) p + r~ Delta_Gamma~ p / (2(1 + ik r~))``
        gives the boundary terms ``(n . e_r) (ik s~^2 + s~ / r)``, i.e. five matrices with
        the weights ``(n . e_r) [1, tau, tau^2] / c`` and ``(n . e_r) [1, tau] / r`` and the
        coefficients ``i omega [1, 2 beta, beta^2]`` and ``[1, beta]``, plus ``f(r~) G``,
        ``f(r~) = r~/(2(1 + ik r~))`` (``dS~ = s~^2 dS`` and ``grad_Gamma~ = grad_Gamma /
        s~`` cancel in it), to first order in ``r - R_o``: ``f(r~_o) G_o + f'(r~_o) G_o[r -
        R_o]``. The local ``r`` matters on flat-faceted walls: with
        ``R_o`` throughout, a straight-sided layered sphere mesh gave +0.08 dB for the
        monopole at 100 Hz in water; curving only its outer wall gave -0.001 dB. The
        condition makes the truncation exact for the monopole and dipole parts of the field
        that are left at the outer wall, which at low ``kR`` is most of it (the near field
        is compressed, not absorbed, by the layer).
        """
        pml = self.pml
        assert isinstance(pml, PMLProfile)
        fb = self.facet_basis(boundary)
        r_out = pml.inner_radius + pml.thickness
        sigma_o = float(pml.integrated_sigma(r_out))
        x = np.asarray(fb.global_coordinates()) - self.centre[:, None, None]
        r = np.linalg.norm(x, axis=0)
        n_r = np.sum(np.asarray(fb.normals) * x, axis=0) / r
        tau = sigma_o / r
        c = self.fluid.sound_speed

        def mass(weight: np.ndarray) -> sp.spmatrix:
            return weighted_mass_form.assemble(fb, weight=n_r * weight)

        terms: list[tuple[Coefficient, sp.spmatrix]] = [
            (I_OMEGA, mass(np.ones_like(r)) / c),
            (_pml_coefficient("i omega 2 alpha/omega^", "pml_i_omega", pml, 1),
             mass(2 * tau) / c),
            (_pml_coefficient("i omega (alpha/omega^)^2", "pml_i_omega", pml, 2),
             mass(tau ** 2) / c),
            (ONE, mass(1.0 / r)),
            (_pml_coefficient("alpha/omega^", "pml_tangential", pml), mass(tau / r))]
        if order == 2:
            stretch = (sigma_o / r_out, c, r_out)  # s~_o = 1 + alpha tau_o / omega^
            terms += [
                (_pml_coefficient("r~/(2(1+i k r~))", "pml_bgt_curvature", pml, *stretch),
                 surface_gradient_form.assemble(fb)),
                # first order in r - R_o (flat facets): d/dr~ [r~/(2(1 + ik r~))]
                (_pml_coefficient("1/(2(1+i k r~)^2)", "pml_bgt_curvature_slope", pml,
                                  *stretch),
                 weighted_surface_gradient_form.assemble(fb, weight=r - r_out))]
        return terms

    # --- public API ---------------------------------------------------------------

    def operator(self) -> AffineOperator:
        """``A_a(omega)`` on the pressure numbering (``n_dofs``)."""
        return AffineOperator(self.terms)

    def facets(self, boundary: str) -> np.ndarray:
        """Facet indices of the named surface group, which must touch the fluid."""
        groups = _groups(self.mesh.boundaries)
        if boundary not in groups:
            raise ValueError(f"boundary={boundary!r} is not in the mesh: it has "
                             f"{sorted(groups)}")
        facets = np.asarray(groups[boundary])
        side0, side1 = facet_sides(self.mesh, facets, self.element_mask)
        touches = side0 | side1
        if not touches.all():
            raise ValueError(f"boundary={boundary!r}: {int((~touches).sum())} of its facets "
                             "touch no fluid element")
        return facets

    def facet_basis(self, boundary: str, intorder: int | None = None) -> FacetBasis:
        """Pressure (``element``) facet basis on ``boundary`` with traces from the fluid side; ``w.n`` points
        out of the fluid (into the structure on a wet surface, outward on the outer
        boundary). On a surface with fluid on both sides the side is that of the facet's
        first fluid element."""
        facets = self.facets(boundary)
        side0, _ = facet_sides(self.mesh, facets, self.element_mask)
        ori = np.where(side0, 0, 1)
        oriented = oriented_facets(np.asarray(facets, dtype=np.int32), ori)
        return FacetBasis(self.mesh, self.element, facets=oriented,
                          mapping=robust_mapping(self.mesh),
                          intorder=self.intorder if intorder is None else intorder)

    def normal_velocity_load(self, boundary: str,
                             normal_velocity: complex | Callable[[np.ndarray, np.ndarray],
                                                                 np.ndarray]) -> AffineLoad:
        """``b(omega) = i omega rho \\int v_n q dS`` for a wall moving with normal velocity
        ``v_n`` (m/s, along the normal *into the fluid*).

        ``normal_velocity`` is a constant or a function ``(x, n) -> v_n`` of the points
        ``x`` (3, ...) and the normals ``n`` (3, ...) into the fluid.
        """
        fb = self.facet_basis(boundary)
        n_into_fluid = -fb.normals
        x = np.asarray(fb.global_coordinates())
        if callable(normal_velocity):
            vn = np.asarray(normal_velocity(x, n_into_fluid))
        else:
            vn = complex(normal_velocity) * np.ones(x.shape[1:])
        vec = boundary_source_form.assemble(fb, vn=vn) * self.fluid.density
        return AffineLoad([(I_OMEGA, vec)])

    def max_element_size(self) -> float:
        """Longest edge of the fluid and PML elements, m."""
        t = self.mesh.t[:, self.elements]
        x = self.mesh.p[:, t]
        longest = 0.0
        for i, j in ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)):
            longest = max(longest, float(np.linalg.norm(x[:, i] - x[:, j], axis=0).max()))
        return longest

    def elements_per_wavelength(self, frequency_hz: float) -> float:
        """``lambda / h_max`` at ``frequency_hz``."""
        return self.fluid.sound_speed / frequency_hz / self.max_element_size()

    def check_resolution(self, frequencies_hz: ArrayLike,
                         minimum: float = MIN_ELEMENTS_PER_WAVELENGTH) -> float:
        """Warn (``UserWarning``, naming the number) if at the highest frequency there
        are fewer than ``minimum`` P2 elements per wavelength; return that number."""
        fmax = float(np.max(frequencies_hz))
        n = self.elements_per_wavelength(fmax)
        if n < minimum:
            warnings.warn(f"only {n:.2f} P2 elements per wavelength at {fmax:g} Hz in "
                          f"{self.fluid.name} (h_max = {self.max_element_size():.4g} m); "
                          f"at least {minimum:g} are advised", UserWarning, stacklevel=2)
        return n
