r"""Radiated power of a compact body (``ka << 1``) from its motion: monopole and dipole.

An estimate of the sound power that needs no acoustic solve: the wet surface's volume
velocity ``Q`` and dipole moment ``D`` from incompressible potential flow, then the
radiation resistances of a point monopole and a point dipole,

.. math::

    W \approx W_0 + W_1,\qquad
    W_0 = \frac{\rho c k^2 |Q|^2}{8\pi},\qquad
    W_1 = \frac{\rho c k^4 |\mathbf D|^2}{24\pi},\qquad
    Q = \oint_S v_n\,dS,\qquad
    \mathbf D = -\Big(V\,\mathsf I + \frac{\mathsf M_a}{\rho}\Big)\mathbf U

for a body translating rigidly with velocity ``U`` (m/s), ``V`` its displaced volume
(m^3), ``M_a`` its added-mass tensor (kg), ``k = omega / c`` (a rotating body adds the
translation-rotation added mass, step 4 below). Amplitudes (not rms), time
convention ``exp(+i omega t)``, ``n`` from the structure into the fluid, as everywhere in
the package (``W = 1/2 Re oint p conj(v_n) dS``).

Derivation
----------
(Matched asymptotic expansions of a compact source: Howe, *Acoustics of Fluid-Structure
Interactions*, Cambridge 1998, Sec. 1.10 and 3.2-3.3 (the compact Green's function);
Pierce, *Acoustics*, 1981/2019, Sec. 4.3-4.5 (monopole and dipole radiation); added mass:
Lamb, *Hydrodynamics*, 6th ed. 1932, Sec. 117-121 and 373; Newman, *Marine
Hydrodynamics*, 1977, Sec. 4.13.)

1. *Inner region.* Within ``r << lambda`` of a body of size ``a`` with ``ka << 1`` the
   fluid is incompressible to ``O((ka)^2)``: the velocity potential (``v = grad phi``,
   ``p = -rho d_t phi = -i omega rho phi``) solves ``Laplace phi = 0`` with
   ``d_n phi = v_n`` on the wet surface ``S`` and ``phi -> 0`` far away. Green's second
   identity with ``G_0 = 1 / (4 pi |x - y|)`` gives, for ``|x - c| = r`` large against
   ``a`` (``c`` an origin in the body),

   .. math::

       \phi(x) = \oint_S \big(\phi\,\partial_{n_y} G_0 - G_0\,v_n\big)\,dS_y
       \simeq -\frac{Q}{4\pi r} + \frac{\mathbf D\cdot(x - c)}{4\pi r^3},\qquad
       \mathbf D = \oint_S \big(\phi\,\mathbf n - (y - c)\,v_n\big)\,dS .

2. *Outer region.* The outgoing solutions that match these terms are the point monopole
   and dipole, ``phi = -Q g - D . grad g`` with ``g = exp(-ikr) / (4 pi r)``. In the far
   field ``grad g ~ -ik x^ g``, so ``p = i omega rho (Q - ik D . x^) g`` and

   .. math::

       W = \frac{r^2}{2\rho c}\oint |p|^2\,d\Omega
         = \frac{\rho c k^2 |Q|^2}{8\pi} + \frac{\rho c k^4 |\mathbf D|^2}{24\pi},

   using ``oint dOmega = 4 pi``, ``oint (D . x^)^2 dOmega = 4 pi |D|^2 / 3`` and
   ``oint x^ dOmega = 0``: the two terms do not interfere in the total power.

3. *Rigid translation* ``v = U``: ``v_n = U . n``, so ``Q = oint n dS . U = 0``. With
   the unit potentials ``phi_j`` (``d_n phi_j = n_j``), ``phi = U_j phi_j``; the fluid's
   kinetic energy ``T = rho/2 int |grad phi|^2 dV = -rho/2 oint phi d_n phi dS =
   1/2 U . M_a U`` gives the added mass

   .. math:: (\mathsf M_a)_{ij} = -\rho\oint_S \phi_j\, n_i\,dS

   (symmetric, positive definite), and the divergence theorem in the body gives
   ``oint (y - c)_i n_j dS = V delta_ij``. Hence ``D = -(V I + M_a / rho) U``.

4. *Rigid motion* ``v = U + Omega x (y - c)`` with ``c`` the centroid of the displaced
   volume: the rotation adds nothing through ``V`` (``oint (y - c) (Omega x (y - c)) . n
   dS = Omega x int_B (y - c) dV = 0``) but adds the translation-rotation added mass,

   .. math::

       \mathbf D = -\Big(V\mathbf U + \frac{\mathsf M_a\mathbf U
           + \mathsf M_c\boldsymbol\Omega}{\rho}\Big),\qquad
       (\mathsf M_c)_{ij} = -\rho\oint_S \phi_i\,\big((y - c)\times\mathbf n\big)_j\,dS,

   (``M_c`` by reciprocity from the translation potentials, step 5). A body pushed off
   its axis rotates as it translates; the translation alone then gives a ``D`` that
   depends on the point ``U`` is taken at (measured on the glider: 2 dB too high for a
   vertical force, the wings' heave-pitch coupling ``M_c,zy = -1.97 kg m`` in water).

5. *Any wet-surface motion.* Green's second identity for ``phi`` and ``phi_i`` (both
   decay, so the sphere at infinity drops out) gives ``oint phi n_i dS = oint phi_i v_n
   dS``, so ``D_i = oint (phi_i - (y - c)_i) v_n dS`` for any normal velocity: the
   :attr:`LowFrequencyPower.surface_estimate` uses it on the FE velocity (elastic
   deformation included); for a rigid motion it equals step 4.

The rigid-body velocity
-----------------------
``U`` and ``Omega`` are the least-squares rigid motion of the FE wet-surface velocity
``v = i omega u`` (:meth:`CompactBody.rigid_fit`), ``U`` taken at ``c``: the wet surface
is what displaces the fluid, so its motion, not the structure's momentum, enters ``D``;
the share the fit misses (``rigid_residual``) says how rigid the hull moves. The
structure's total momentum over its total mass (the centre-of-mass velocity) is the
check: with the fit moved to the centre of mass ``c_m`` it agrees to 5e-5 .. 3e-3 on the
unisolated glider at 10-20 Hz. It is not used for ``D``: with rubber rings the inner
modules move apart from the hull above their resonance, and a pushed body rotates, so
the centre-of-mass velocity is not the hull's at ``c``.

Checks against closed forms (tests/test_low_frequency_power.py): the pulsating sphere
(``Q = 4 pi a^2 U``): ``W_0 = 2 pi rho c a^2 (ka)^2 |U|^2``, the exact
``... / (1 + (ka)^2)``; the oscillating rigid sphere (``phi_z = -a^3 cos(theta) /
(2 r^2)``, ``M_a = rho V / 2``, ``D = -2 pi a^3 U``): ``W_1 = pi rho c a^2 (ka)^4 |U|^2
/ 6``, the exact ``... / (1 + (ka)^4 / 4)``.

Validity
--------
The neglected terms are of relative order ``(ka)^2`` (compressibility in the inner
region, retardation across the body), ``a`` the radius about ``c`` that encloses the
wet surface (:attr:`CompactBody.radius`): at :data:`COMPACT_KA` = 0.3 that is about
0.09, 0.4 dB (the sphere's monopole: exactly ``(ka)^2``; its dipole only
``(ka)^4 / 4``). A moment drive (a torque) moves the body without a dipole moment when
the body has two mirror planes through the torque's axis: it radiates through the
quadrupole, ``W_2 ~ k^6``, which this estimate leaves out.

The potential problem
---------------------
Solved by finite elements on the fluid mesh of an
:class:`~vibroacoustic.system.acoustic.AcousticModel` (its element, P2 by default),
independently of the acoustic operator: ``int grad phi_i . grad psi dV + oint_out beta
phi_i psi dS = -oint_S n_i psi dS`` for all ``psi`` (the fluid's outward normal on ``S``
is ``-n``) on the fluid (and PML) elements, with an exterior condition on the outer
sphere of radius ``R`` about the model's centre:

* ``exterior="dipole"`` (default): ``d_r phi = -2 phi / r`` (``beta = 2 / r``), exact for
  the ``1/r^2`` dipole field that the ``phi_i`` are at large ``r`` (their fluxes ``oint
  n_i dS`` vanish, so they have no monopole); on a sphere about the centre the added mass
  is then exact for any ``R``;
* ``exterior="dirichlet"``: ``phi = 0``; for the sphere the added mass is
  ``(1 - e)/(1 + e/2)`` of the exact one, ``e = (a / R)^3`` (about ``-3/2 (a/R)^3``).

The Galerkin added mass converges to the exact one from below (it is a flux-driven
energy), plus the error of the polygonal (P2-curved) wet surface.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike
from skfem import Basis, BilinearForm, ElementTetP2, ElementVector, FacetBasis, LinearForm
from skfem.models.poisson import laplace

from geometry import names

from .. import _validate as check
from ..materials import FluidMaterial, SolidMaterial
from ..mesh import facet_sides
from ..mesh.mapping import robust_mapping
from ..mesh.oriented import oriented_facets
from ..solve.direct import factorize
from .power import wet_surface_power

if TYPE_CHECKING:
    from ..solve.problem import FrequencyProblem
    from ..system.acoustic import AcousticModel
    from ..system.coupled import CoupledModel
    from ..system.structure import StructuralModel

__all__ = [
    "COMPACT_KA",
    "EXTERIOR_CONDITIONS",
    "CompactBody",
    "CoupledSweep",
    "ESTIMATES",
    "LowFrequencyPower",
    "compact_body",
    "dipole_power",
    "low_frequency_power",
    "monopole_power",
]

logger = logging.getLogger(__name__)

#: Largest ``ka`` (``a`` = :attr:`CompactBody.radius`) at which the compact estimate is
#: taken as valid: the neglected terms are ``O((ka)^2)``, about 0.09 (0.4 dB) there.
COMPACT_KA = 0.3
#: The exterior conditions of the potential problem (see the module docstring).
EXTERIOR_CONDITIONS: Mapping[str, str] = {
    "dipole": "d_r phi = -2 phi / r on the outer sphere (exact for a 1/r^2 dipole field)",
    "dirichlet": "phi = 0 on the outer boundary",
}
#: Largest ``|oint n dS| / oint dS`` of a wet surface taken as closed.
_CLOSURE_TOLERANCE = 1e-6


@LinearForm
def _surface_source(v, w):
    """``oint g psi dS``."""
    return w.g * v


@BilinearForm
def _weighted_boundary_mass(u, v, w):
    """``oint weight phi psi dS``."""
    return w.weight * u * v


def monopole_power(volume_velocity: complex, omega: float, fluid: FluidMaterial) -> float:
    r"""Power of a compact monopole, ``W_0 = rho c k^2 |Q|^2 / (8 pi)``, W.

    Parameters
    ----------
    volume_velocity : complex
        ``Q = oint v_n dS``, m^3/s (amplitude).
    omega : float
        Angular frequency, rad/s (> 0).
    fluid : FluidMaterial
        Density ``rho`` (kg/m^3) and sound speed ``c`` (m/s); ``k = omega / c``.
    """
    omega = check.positive("omega", omega)
    k = omega / fluid.sound_speed
    return float(fluid.characteristic_impedance * k**2 * abs(complex(volume_velocity))**2
                 / (8.0 * np.pi))


def dipole_power(dipole_moment: ArrayLike, omega: float, fluid: FluidMaterial) -> float:
    r"""Power of a compact dipole, ``W_1 = rho c k^4 |D|^2 / (24 pi)``, W.

    Parameters
    ----------
    dipole_moment : array_like, shape (3,)
        ``D`` (complex), m^4/s: for a rigid translation ``-(V I + M_a / rho) U``
        (:meth:`CompactBody.dipole_moment`).
    omega : float
        Angular frequency, rad/s (> 0).
    fluid : FluidMaterial
    """
    omega = check.positive("omega", omega)
    d = np.asarray(dipole_moment, dtype=complex)
    if d.shape != (3,):
        raise ValueError(f"dipole_moment.shape={d.shape} is not allowed: must be (3,)")
    k = omega / fluid.sound_speed
    return float(fluid.characteristic_impedance * k**4 * np.sum(np.abs(d)**2) / (24.0 * np.pi))


@dataclass(frozen=True, eq=False)
class CompactBody:
    r"""A body's low-frequency radiation data from incompressible potential flow.

    Made by :func:`compact_body`. Surface quantities live at the quadrature points of
    :attr:`surface` (a facet basis of the wet surface with traces from the fluid side).

    Attributes
    ----------
    fluid : FluidMaterial
    volume : float
        Displaced volume ``V = 1/3 oint (y - c0) . n dS``, m^3.
    centre : ndarray, shape (3,)
        Centroid of the displaced volume, ``c = 1/V int y dV``, m: the origin of ``D``
        and of the rigid-body fit.
    added_mass : ndarray, shape (3, 3)
        ``(M_a)_ij = -rho oint phi_j n_i dS``, kg (symmetrised; see :attr:`asymmetry`).
    coupling_added_mass : ndarray, shape (3, 3)
        Translation-rotation block about :attr:`centre`, ``(M_c)_ij = -rho oint phi_i
        ((y - c) x n)_j dS``, kg m: the fluid momentum along ``i`` per unit angular
        velocity about ``j`` (by reciprocity, the same as ``-rho oint phi_(3+j) n_i dS``
        with the rotation potentials, which are not solved for).
    asymmetry : float
        ``|M - M^T| / |M|`` before symmetrising (round-off of the solve).
    wet_area : float
        ``oint dS``, m^2.
    radius : float
        Largest distance of a wet-surface vertex from :attr:`centre`, m: the ``a`` of
        ``ka``.
    exterior : str
        The exterior condition used (:data:`EXTERIOR_CONDITIONS`).
    outer_radius : float
        Mean distance of the outer boundary's vertices from the model's centre, m.
    potentials : ndarray, shape (3, N)
        The unit potentials ``phi_i`` (``d_n phi_i = n_i``), m, in the acoustic model's
        pressure numbering.
    surface : skfem.FacetBasis
        Scalar basis of the wet surface; ``surface.normals`` point *into* the structure.
    normals : ndarray, shape (3, facets, points)
        ``n`` from the structure into the fluid at the quadrature points.
    points : ndarray, shape (3, facets, points)
        The quadrature points, m.
    solve_time_s : float
        Assembly and solve of the potential problem, s.
    """

    fluid: FluidMaterial
    volume: float
    centre: np.ndarray
    added_mass: np.ndarray
    coupling_added_mass: np.ndarray
    asymmetry: float
    wet_area: float
    radius: float
    exterior: str
    outer_radius: float
    potentials: np.ndarray
    surface: Any = field(repr=False)
    normals: np.ndarray = field(repr=False)
    points: np.ndarray = field(repr=False)
    solve_time_s: float = 0.0

    @property
    def added_mass_coefficients(self) -> np.ndarray:
        """``M_a / (rho V)``, the added mass per displaced fluid mass, ``(3, 3)``."""
        return self.added_mass / (self.fluid.density * self.volume)

    def compact_limit_hz(self, ka: float = COMPACT_KA) -> float:
        """Frequency at which ``k`` :attr:`radius` reaches ``ka``, Hz."""
        ka = check.positive("ka", ka)
        return float(ka * self.fluid.sound_speed / (2.0 * np.pi * self.radius))

    def ka(self, omega: float) -> float:
        """``k a`` at ``omega`` (rad/s), ``a`` = :attr:`radius`."""
        return float(omega / self.fluid.sound_speed * self.radius)

    def dipole_moment(self, velocity: ArrayLike, angular_velocity: ArrayLike | None = None
                      ) -> np.ndarray:
        """``D = -(V U + (M_a U + M_c Omega) / rho)`` of a rigid motion, m^4/s.

        ``velocity`` ``U`` (3, m/s) at :attr:`centre`, ``angular_velocity`` ``Omega``
        (3, rad/s; default none: ``D = -(V I + M_a / rho) U``, a pure translation). The
        rotation about the volume centroid adds nothing through ``V`` (``oint (y - c)
        ((Omega x (y - c)) . n) dS = Omega x int (y - c) dV = 0``) but adds the
        translation-rotation added mass ``M_c``.
        """
        u = np.asarray(velocity, dtype=complex)
        if u.shape != (3,):
            raise ValueError(f"velocity.shape={u.shape} is not allowed: must be (3,)")
        d = -(self.volume * u + self.added_mass @ u / self.fluid.density)
        if angular_velocity is not None:
            w = np.asarray(angular_velocity, dtype=complex)
            if w.shape != (3,):
                raise ValueError(f"angular_velocity.shape={w.shape} is not allowed: must "
                                 "be (3,)")
            d = d - self.coupling_added_mass @ w / self.fluid.density
        return d

    def _normal_velocity(self, normal_velocity: Any) -> np.ndarray:
        shape = self.surface.dx.shape
        if callable(normal_velocity):
            vn = np.asarray(normal_velocity(self.points, self.normals))
        else:
            vn = np.asarray(normal_velocity)
            if vn.ndim == 0:
                vn = complex(vn) * np.ones(shape)
        if vn.shape != shape:
            raise ValueError(f"normal_velocity has shape {vn.shape}: must be {shape} (the "
                             "wet surface's facets and quadrature points), a constant or a "
                             "function (x, n) -> v_n")
        return vn.astype(complex)

    def volume_velocity(self, normal_velocity: complex | np.ndarray |
                        Callable[[np.ndarray, np.ndarray], np.ndarray]) -> complex:
        """``Q = oint v_n dS``, m^3/s.

        ``normal_velocity`` (along ``n``, into the fluid, m/s): values at
        :attr:`points` ``(facets, points)``, a constant, or ``(x, n) -> v_n``.
        """
        vn = self._normal_velocity(normal_velocity)
        return complex(np.sum(vn * self.surface.dx))

    def surface_dipole_moment(self, normal_velocity: complex | np.ndarray |
                              Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
        """``D_i = oint (phi_i - (y - c)_i) v_n dS`` of any wet-surface motion (step 4 of
        the derivation), m^4/s; ``normal_velocity`` as in :meth:`volume_velocity`."""
        vn = self._normal_velocity(normal_velocity)
        phi = np.stack([np.asarray(self.surface.interpolate(p))
                        for p in self.potentials])
        arm = self.points - self.centre[:, None, None]
        return np.einsum("ifq,fq->i", (phi - arm) * vn[None], self.surface.dx)

    def rigid_fit(self, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Least-squares rigid motion ``v ~ U + Omega x (y - c)`` of a wet-surface velocity.

        Parameters
        ----------
        velocity : ndarray, shape (3, facets, points)
            Complex velocity at :attr:`points`, m/s.

        Returns
        -------
        U : ndarray, shape (3,)
            Translation at :attr:`centre`, m/s.
        Omega : ndarray, shape (3,)
            Rotation, rad/s.
        residual : float
            ``|v - fit| / |v|`` in the surface ``L2`` norm: the share that is not rigid.
        """
        v = np.asarray(velocity, dtype=complex)
        if v.shape != self.points.shape:
            raise ValueError(f"velocity.shape={v.shape} is not allowed: must be "
                             f"{self.points.shape}")
        r = self.points - self.centre[:, None, None]
        zero = np.zeros_like(r[0])
        # Omega x r = -[r]_x Omega; columns: U_x, U_y, U_z, Omega_x, Omega_y, Omega_z.
        cross = np.array([[zero, r[2], -r[1]], [-r[2], zero, r[0]], [r[1], -r[0], zero]])
        eye = np.broadcast_to(np.eye(3)[:, :, None, None], (3, 3) + zero.shape)
        b = np.concatenate([eye, cross], axis=1)  # (3, 6, f, q)
        dx = self.surface.dx
        normal = np.einsum("iafq,ibfq,fq->ab", b, b, dx)
        rhs = np.einsum("iafq,ifq,fq->a", b, v, dx)
        coef = np.linalg.solve(normal, rhs)
        fit = np.einsum("iafq,a->ifq", b, coef)
        total = float(np.sum(np.abs(v)**2 * dx))
        miss = float(np.sum(np.abs(v - fit)**2 * dx))
        return coef[:3], coef[3:], float(np.sqrt(miss / total)) if total > 0 else 0.0


def compact_body(acoustic: AcousticModel, wet_surface: str, outer_boundary: str, *,
                 exterior: str = "dipole", domain: str = "all", backend: str = "auto"
                 ) -> CompactBody:
    r"""Added mass, volume and unit potentials of the body inside an acoustic model's mesh.

    Solves the three potential problems of the module docstring on the fluid mesh (no
    acoustic operator is used).

    Parameters
    ----------
    acoustic : AcousticModel
        Its mesh, fluid and PML elements, element, quadrature order, centre and fluid.
    wet_surface : str
        Surface group of the body (closed; normals are taken from the fluid side).
    outer_boundary : str
        Surface group that bounds the chosen ``domain`` outside (e.g. ``pml_outer``, or
        ``fluid_pml_interface`` with ``domain="fluid"``), a sphere about
        ``acoustic.centre`` for ``exterior="dipole"``.
    exterior : {"dipole", "dirichlet"}, optional
        Condition on ``outer_boundary`` (:data:`EXTERIOR_CONDITIONS`).
    domain : {"all", "fluid"}, optional
        ``all`` (default): the fluid and PML elements (the PML only as more fluid, no
        stretch); ``fluid``: the fluid elements only.
    backend : str, optional
        Direct solver (:func:`vibroacoustic.solve.direct.factorize`).

    Returns
    -------
    CompactBody

    Raises
    ------
    ValueError
        An unknown ``exterior`` or ``domain``, a group missing from the mesh or touching
        no fluid, or a wet surface that is not closed.
    """
    if exterior not in EXTERIOR_CONDITIONS:
        raise ValueError(f"exterior={exterior!r} is not allowed: must be one of "
                         f"{list(EXTERIOR_CONDITIONS)}")
    if domain not in ("all", "fluid"):
        raise ValueError(f"domain={domain!r} is not allowed: must be 'all' (fluid and PML "
                         "elements) or 'fluid'")
    start = time.perf_counter()
    mesh = acoustic.mesh
    fluid = acoustic.fluid
    elements = acoustic.elements if domain == "all" else acoustic.fluid_elements
    basis = Basis(mesh, acoustic.element, intorder=acoustic.intorder, elements=elements)
    surface = acoustic.facet_basis(wet_surface)  # ValueError naming the group
    outer_facets = acoustic.facets(outer_boundary)
    inside = np.zeros(mesh.nelements, dtype=bool)
    inside[elements] = True
    side0, side1 = facet_sides(mesh, outer_facets, inside)
    if not np.all(side0 ^ side1):
        raise ValueError(f"outer_boundary={outer_boundary!r} does not bound domain="
                         f"{domain!r}: {int(np.sum(~(side0 ^ side1)))} of its facets have "
                         "that domain on both sides or on neither")
    outer = FacetBasis(mesh, acoustic.element,
                       facets=oriented_facets(np.asarray(outer_facets, dtype=np.int32),
                                               np.where(side0, 0, 1)),
                       intorder=acoustic.intorder, mapping=robust_mapping(mesh))
    n = -np.asarray(surface.normals)  # from the structure into the fluid
    x = np.asarray(surface.global_coordinates())
    dx = np.asarray(surface.dx)
    area = float(np.sum(dx))
    closure = float(np.linalg.norm(np.einsum("ifq,fq->i", n, dx))) / area
    if closure > _CLOSURE_TOLERANCE:
        raise ValueError(f"wet_surface={wet_surface!r} is not closed: |oint n dS| / area = "
                         f"{closure:.3g} > {_CLOSURE_TOLERANCE:g}; the displaced volume and "
                         "the dipole moment need a closed surface")
    c0 = x.reshape(3, -1).mean(axis=1)
    volume = float(np.einsum("ifq,ifq,fq->", x - c0[:, None, None], n, dx)) / 3.0
    # int_B y_i dV = oint (y_i - c0_i)^2 / 2 n_i dS + c0_i V
    centre = c0 + np.einsum("ifq,ifq,fq->i", (x - c0[:, None, None])**2 / 2, n, dx) / volume
    facets = np.unique(mesh.facets[:, surface.find])
    radius = float(np.linalg.norm(mesh.p[:, facets] - centre[:, None], axis=0).max())
    outer_vertices = np.unique(mesh.facets[:, outer.find])
    outer_radius = float(np.linalg.norm(mesh.p[:, outer_vertices] - acoustic.centre[:, None],
                                        axis=0).mean())

    # Weak form: int grad phi_i . grad psi dV + oint_out beta phi_i psi dS
    #   = oint_S d_nu phi_i psi dS, nu = -n the fluid's outward normal on S, d_nu phi_i = -n_i.
    rhs = np.stack([_surface_source.assemble(surface, g=np.asarray(surface.normals[i]))
                    for i in range(3)], axis=1)
    system = laplace.assemble(basis)
    dofs = np.unique(basis.element_dofs)
    fixed = np.zeros(0, dtype=np.int64)
    if exterior == "dipole":
        xo = np.asarray(outer.global_coordinates()) - acoustic.centre[:, None, None]
        system = system + _weighted_boundary_mass.assemble(
            outer, weight=2.0 / np.linalg.norm(xo, axis=0))
    else:
        fixed = np.asarray(basis.get_dofs(np.asarray(outer_facets)).all())
    free = np.setdiff1d(dofs, fixed)
    a = sp.csr_matrix(system)[free][:, free]
    phi = np.zeros((3, basis.N))
    solution = np.asarray(factorize(a, backend=backend).solve(rhs[free]))
    phi[:, free] = np.real(solution).T
    surface_phi = np.stack([np.asarray(surface.interpolate(p)) for p in phi])
    m = -fluid.density * np.einsum("jfq,ifq,fq->ij", surface_phi, n, dx)
    asymmetry = float(np.linalg.norm(m - m.T) / np.linalg.norm(m))
    moment_arm = np.cross(x - centre[:, None, None], n, axis=0)  # (y - c) x n
    coupling = -fluid.density * np.einsum("ifq,jfq,fq->ij", surface_phi, moment_arm, dx)
    body = CompactBody(fluid=fluid, volume=volume, centre=centre, added_mass=0.5 * (m + m.T),
                       coupling_added_mass=coupling,
                       asymmetry=asymmetry, wet_area=area, radius=radius, exterior=exterior,
                       outer_radius=outer_radius, potentials=phi, surface=surface, normals=n,
                       points=x, solve_time_s=time.perf_counter() - start)
    logger.info("compact body: V = %.5g m^3, M_a/(rho V) diagonal %s (%s, R = %.4g m), "
                "%.2f s", volume, np.round(np.diag(body.added_mass_coefficients), 4),
                exterior, outer_radius, body.solve_time_s)
    return body


class CoupledSweep(Protocol):
    """What :func:`low_frequency_power` reads of a sweep in a fluid
    (:class:`vibroacoustic.models.glider.GliderSweep` is one)."""

    @property
    def coupled(self) -> CoupledModel | None: ...

    @property
    def structure(self) -> StructuralModel: ...

    @property
    def active(self) -> np.ndarray: ...

    @property
    def n_full(self) -> int: ...

    @property
    def drives(self) -> Sequence[str]: ...

    @property
    def materials(self) -> Mapping[str, Mapping[str, SolidMaterial]]: ...

    @property
    def backend(self) -> str: ...

    def problem(self, configuration: str) -> FrequencyProblem: ...


#: The estimates a :class:`LowFrequencyPower` holds, in words.
ESTIMATES: Mapping[str, str] = {
    "estimate": "rigid motion: W_0(Q) + W_1(D), D = -(V U + (M_a U + M_c Omega) / rho)",
    "translation_estimate": "translation only: W_0(Q) + W_1(D), D = -(V I + M_a / rho) U",
    "surface_estimate": "any motion: W_0(Q) + W_1(D), D_i = oint (phi_i - (y - c)_i) v_n dS",
}


@dataclass(frozen=True, eq=False)
class LowFrequencyPower:
    r"""The FE radiated power next to the compact-body estimates, per frequency and drive.

    Arrays are ``(n_f, k)`` (``k`` drives) unless stated; powers in W, velocities in m/s.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n_f,)
    drives : tuple of str
    configuration : str
    fe_power : ndarray
        The FE radiated power by ``power_method``: the power of the outgoing part of the
        field on the fluid/PML interface (:class:`~vibroacoustic.post.outgoing.
        OutgoingWavePower`, the sweep's default) or the wet-surface power.
    wet_surface_power : ndarray
        ``1/2 Re oint p conj(v_n) dS`` of the same solution
        (:func:`~vibroacoustic.post.power.wet_surface_power`), whichever the method.
    power_method : str
        ``"outgoing"`` or ``"wet_surface"``.
    estimate : ndarray
        ``W_0(Q) + W_1(D)`` of the rigid motion ``(U, Omega)`` fitted to the wet-surface
        velocity, ``D = -(V U + (M_a U + M_c Omega) / rho)``.
    translation_estimate : ndarray
        The same with the translation alone, ``D = -(V I + M_a / rho) U``: it depends on
        the point ``U`` is taken at as soon as the body rotates.
    surface_estimate : ndarray
        ``W_0 + W_1`` with ``D_i = oint (phi_i - (y - c)_i) v_n dS`` of the FE wet-surface
        velocity itself (deformation included): equal to :attr:`estimate` for a rigid
        motion.
    monopole : ndarray
        ``W_0 = rho c k^2 |Q|^2 / (8 pi)``.
    velocity : ndarray, shape (n_f, k, 3)
        ``U``: the translation at the displaced volume's centroid of the least-squares
        rigid motion of the wet-surface velocity (what displaces the fluid).
    angular_velocity : ndarray, shape (n_f, k, 3)
        ``Omega`` of that fit, rad/s.
    rigid_residual : ndarray
        The share of the wet-surface velocity that the rigid fit misses (L2).
    momentum_velocity : ndarray, shape (n_f, k, 3)
        Total momentum over total mass of the structure, ``t_i^T M v / t_i^T M t_i``: the
        velocity of the centre of mass.
    momentum_mismatch : ndarray
        ``|U_m - (U + Omega x (c_m - c))| / |U_m|``: the rigid fit's velocity at the
        centre of mass ``c_m`` against the momentum (the inner modules included: on rubber
        rings they move apart from the hull above their resonance).
    volume_velocity : ndarray
        ``Q`` (complex), m^3/s.
    ka : ndarray, shape (n_f,)
        ``k a`` with ``a`` = :attr:`CompactBody.radius`.
    centre_of_mass : ndarray, shape (3,)
        ``c_m`` of the structure, m.
    body : CompactBody
    """

    frequencies_hz: np.ndarray
    drives: tuple[str, ...]
    configuration: str
    fe_power: np.ndarray
    wet_surface_power: np.ndarray
    estimate: np.ndarray
    translation_estimate: np.ndarray
    surface_estimate: np.ndarray
    monopole: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    rigid_residual: np.ndarray
    momentum_velocity: np.ndarray
    momentum_mismatch: np.ndarray
    volume_velocity: np.ndarray
    ka: np.ndarray
    centre_of_mass: np.ndarray
    body: CompactBody = field(repr=False)
    power_method: str = "outgoing"

    @property
    def compact(self) -> np.ndarray:
        """``ka <= COMPACT_KA`` per frequency: where the estimates hold."""
        return self.ka <= COMPACT_KA

    def difference_db(self, estimate: str = "estimate") -> np.ndarray:
        """``10 lg(W_FE / W_est)``, dB, NaN where either is not positive.

        ``estimate``: a name of :data:`ESTIMATES` (default the rigid-motion one).
        """
        if estimate not in ESTIMATES:
            raise ValueError(f"estimate={estimate!r} is not allowed: must be one of "
                             f"{list(ESTIMATES)}")
        ref = np.asarray(getattr(self, estimate))
        fe = self.fe_power
        with np.errstate(divide="ignore", invalid="ignore"):
            out = 10.0 * np.log10(fe / ref)
        return np.where((fe > 0) & (ref > 0), out, np.nan)

    def table(self) -> list[dict[str, Any]]:
        """One row per frequency and drive: ``frequency_hz``, ``drive``, ``ka``,
        ``fe_power_w``, ``estimate_w``, ``translation_estimate_w``, ``surface_estimate_w``,
        ``difference_db`` (FE against the estimate, NaN where the FE power is not
        positive), ``monopole_w``, ``velocity_m_s`` (``|U|``), ``angular_velocity_rad_s``
        (``|Omega|``), ``rigid_residual``, ``momentum_mismatch``."""
        diff = self.difference_db()
        rows = []
        for i, f in enumerate(self.frequencies_hz):
            for j, drive in enumerate(self.drives):
                rows.append({
                    "frequency_hz": float(f), "drive": drive, "ka": float(self.ka[i]),
                    "fe_power_w": float(self.fe_power[i, j]),
                    "estimate_w": float(self.estimate[i, j]),
                    "translation_estimate_w": float(self.translation_estimate[i, j]),
                    "surface_estimate_w": float(self.surface_estimate[i, j]),
                    "difference_db": float(diff[i, j]),
                    "monopole_w": float(self.monopole[i, j]),
                    "velocity_m_s": float(np.linalg.norm(self.velocity[i, j])),
                    "angular_velocity_rad_s": float(np.linalg.norm(self.angular_velocity[i, j])),
                    "rigid_residual": float(self.rigid_residual[i, j]),
                    "momentum_mismatch": float(self.momentum_mismatch[i, j]),
                })
        return rows


def low_frequency_power(sweep: CoupledSweep, frequencies_hz: Sequence[float] | np.ndarray,
                        configuration: str = "none", *, body: CompactBody | None = None,
                        outer_boundary: str = names.PML_OUTER, exterior: str = "dipole"
                        ) -> LowFrequencyPower:
    r"""FE radiated power and the compact-body estimates of a coupled sweep, per drive.

    At each frequency the configuration's operator is factorised and solved for every
    drive (the sweep's direct method, without its engine); the FE power is that of the
    sweep's ``power`` output, the estimates are built from the same solution's structural
    velocity ``v = i omega u`` on the wet surface (module docstring).

    Parameters
    ----------
    sweep : CoupledSweep
        A sweep in a fluid, e.g. ``GliderSweep(("none",), medium="water")``.
    frequencies_hz : sequence of float
        Frequencies, Hz (> 0). The estimates hold where ``ka <= COMPACT_KA``
        (:attr:`LowFrequencyPower.compact`, :meth:`CompactBody.compact_limit_hz`).
    configuration : str, optional
        One of the sweep's configurations (default ``"none"``).
    body : CompactBody, optional
        The potential-flow data (default :func:`compact_body` of the sweep's acoustic
        model on its wet surface, out to ``outer_boundary`` with ``exterior``).
    outer_boundary : str, optional
        Default the PML's outer sphere (``pml_outer``).
    exterior : {"dipole", "dirichlet"}, optional

    Returns
    -------
    LowFrequencyPower
    """
    coupled = sweep.coupled
    if coupled is None:
        raise ValueError("sweep.coupled=None is not allowed: the sweep has no fluid "
                         "(medium='vacuum'), so it radiates no power")
    freqs = check.positive_array("frequencies_hz", frequencies_hz)
    if configuration not in sweep.materials:
        raise ValueError(f"configuration={configuration!r} is not in this sweep: it has "
                         f"{list(sweep.materials)}")
    if body is None:
        body = compact_body(coupled.acoustic, coupled.wet_surface, outer_boundary,
                            exterior=exterior)
    power_method = str(getattr(sweep, "power_method", "outgoing"))
    if power_method not in ("outgoing", "wet_surface"):
        raise ValueError(f"sweep.power_method={power_method!r} is not allowed: 'outgoing' "
                         "or 'wet_surface'")
    outgoing = None
    if power_method == "outgoing":
        from .outgoing import OutgoingWavePower
        outgoing = OutgoingWavePower(coupled.acoustic, names.FLUID_PML_INTERFACE)
    problem = sweep.problem(configuration)
    structure = sweep.structure
    mesh = structure.mesh
    # The structural velocity at the body's quadrature points (the same oriented facets:
    # a P2 trace depends only on the facet's nodes, which both sides share).
    ub = FacetBasis(mesh, ElementVector(ElementTetP2()), facets=body.surface.find,
                    intorder=coupled.acoustic.intorder, mapping=robust_mapping(mesh))
    translations = structure.rigid_body_modes()[:, :3]
    mass_matrix = structure.mass(sweep.materials[configuration])
    momenta = np.asarray(mass_matrix @ translations)  # (n, 3): M t_i
    total_mass = float(translations[:, 0] @ momenta[:, 0])
    position = np.zeros(translations.shape[0])  # the field u_i = x_i
    n_u = structure.basis.N
    component = np.arange(n_u) % 3
    position[:n_u] = structure.basis.doflocs[component, np.arange(n_u)]
    centre_of_mass = (position @ momenta) / total_mass
    arm = centre_of_mass - body.centre
    drives = tuple(sweep.drives)
    k = len(drives)
    shape = (freqs.size, k)
    out = {name: np.zeros(shape) for name in (
        "fe_power", "wet_surface_power", "estimate", "translation_estimate",
        "surface_estimate", "monopole", "rigid_residual", "momentum_mismatch")}
    vectors = {name: np.zeros(shape + (3,), dtype=complex)
               for name in ("velocity", "angular_velocity", "momentum_velocity")}
    q = np.zeros(shape, dtype=complex)
    fluid = body.fluid
    for i, f in enumerate(freqs):
        omega = 2.0 * np.pi * float(f)
        x = factorize(problem.operator(omega), backend=sweep.backend).solve(
            problem.load_at(omega))
        full = np.zeros((sweep.n_full, k), dtype=complex)
        full[sweep.active] = np.asarray(x).reshape(sweep.active.size, k)
        for j in range(k):
            out["wet_surface_power"][i, j] = wet_surface_power(coupled, full[:, j], omega)
            u, p = coupled.split(full[:, j])
            out["fe_power"][i, j] = (out["wet_surface_power"][i, j] if outgoing is None
                                     else float(outgoing.power(p, omega)))
            v = 1j * omega * np.asarray(ub.interpolate(u[:ub.N]))  # (3, f, q)
            vn = np.einsum("ifq,ifq->fq", v, body.normals)
            translation, rotation, residual = body.rigid_fit(v)
            momentum = 1j * omega * (u @ momenta) / total_mass
            vectors["velocity"][i, j] = translation
            vectors["angular_velocity"][i, j] = rotation
            vectors["momentum_velocity"][i, j] = momentum
            out["rigid_residual"][i, j] = residual
            out["momentum_mismatch"][i, j] = float(
                np.linalg.norm(momentum - translation - np.cross(rotation, arm))
                / np.linalg.norm(momentum))
            q[i, j] = body.volume_velocity(vn)
            w0 = monopole_power(q[i, j], omega, fluid)
            out["monopole"][i, j] = w0
            out["estimate"][i, j] = w0 + dipole_power(
                body.dipole_moment(translation, rotation), omega, fluid)
            out["translation_estimate"][i, j] = w0 + dipole_power(
                body.dipole_moment(translation), omega, fluid)
            out["surface_estimate"][i, j] = w0 + dipole_power(
                body.surface_dipole_moment(vn), omega, fluid)
        logger.info("low-frequency power at %g Hz (ka = %.3g): FE %s W, estimate %s W",
                    f, body.ka(omega), out["fe_power"][i], out["estimate"][i])
    return LowFrequencyPower(
        frequencies_hz=freqs, drives=drives, configuration=configuration,
        volume_velocity=q, ka=np.array([body.ka(2.0 * np.pi * f) for f in freqs]),
        centre_of_mass=centre_of_mass, body=body, power_method=power_method, **vectors,
        **out)
