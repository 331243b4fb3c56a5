r"""Engineering constraints of an isolator design: static sag and the first isolator resonance.

A soft ring isolates well and lets the power module and the battery sag on it. For every
design (:class:`~vibroacoustic.models.designs.RingDesign`) this module gives, with the frame
held (the hull is what the modules hang from; in water it is carried by its buoyancy):

* the **static sag** of the power module and of the battery under their own weight, the
  displacement of each part's centre of mass along the gravity direction, vertical (``z``)
  and lateral (``y``, the glider rolled by 90 degrees), from ``K(d) u = F_g`` with the
  static moduli (``g(0) = 1``; the loss factors do not act statically);
* the **first isolator resonance**, the lowest natural frequency of the held structure,
  with the rubber's storage modulus at that frequency (``Re g(omega)``: a fixed point,
  since a rubber stiffens with frequency).

Both come from one reduced basis for all designs, the static analogue of
:func:`~vibroacoustic.solve.reduced.design_sweep`: at the design whose reduced residual is
largest, factorise ``K(d)`` and add its static responses to the six inertial loads (unit
accelerations along and about the axes, ``F = M R`` with ``R`` the rigid-body fields), their
sensitivities to each ring's modulus and three Krylov vectors each (``(K^-1 M)^j u``), until
every design's relative residual is below ``tol``. The inertial responses are the classical
Ritz vectors of a mass on springs, so the reduced eigenproblem ``V^T K V a = lambda V^T M V
a`` gives the isolator modes (checked against a direct eigensolution in the tests).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg

from geometry import names

from ..solve.direct import factorize
from ..system.affine import AffineOperator
from .designs import RingDesign
from .isolation import ISOLATION_CONFIGURATIONS

if TYPE_CHECKING:
    from .glider import GliderSweep

__all__ = ["GRAVITY", "SAG_DIRECTIONS", "SAG_PARTS", "ConstraintLimits",
           "IsolatorConstraints", "isolator_constraints"]

logger = logging.getLogger(__name__)

#: Standard gravity, m/s^2.
GRAVITY = 9.80665
#: The parts whose sag is reported.
SAG_PARTS = (names.POWER_MODULE, names.BATTERY)
#: Gravity directions of the sag: name to the axis index.
SAG_DIRECTIONS = {"vertical": 2, "lateral": 1}


@dataclass(frozen=True)
class ConstraintLimits:
    """A user's limits: the largest sag (m) and the band the first isolator resonance must
    lie in (Hz); ``None`` is no limit."""

    max_sag_m: float | None = None
    min_resonance_hz: float | None = None
    max_resonance_hz: float | None = None

    def __post_init__(self) -> None:
        for name in ("max_sag_m", "min_resonance_hz", "max_resonance_hz"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not np.isfinite(value)
                                      or value <= 0):
                raise ValueError(f"{name}={value!r} is not allowed: must be a finite number "
                                 "> 0 or None")


@dataclass
class IsolatorConstraints:
    """What :func:`isolator_constraints` returns.

    Attributes
    ----------
    designs : list of RingDesign
    configuration : str
    sag_m : dict
        ``(part, direction)`` to the sag of each design, m, ``(n_d,)`` (positive: along
        gravity).
    first_resonance_hz : ndarray, shape (n_d,)
    metadata : dict
    """

    designs: list[RingDesign]
    configuration: str
    sag_m: dict[tuple[str, str], np.ndarray]
    first_resonance_hz: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def max_sag_m(self) -> np.ndarray:
        """Each design's largest sag over the parts and directions, m."""
        return np.max(np.stack(list(self.sag_m.values())), axis=0)

    def violations(self, limits: ConstraintLimits) -> list[list[str]]:
        """Per design, the limits it breaks, each as a sentence naming the value."""
        out: list[list[str]] = []
        for i in range(len(self.designs)):
            broken = []
            if limits.max_sag_m is not None:
                for (part, direction), sag in self.sag_m.items():
                    if abs(sag[i]) > limits.max_sag_m:
                        broken.append(f"{part} sags {1e3 * abs(sag[i]):.3g} mm ({direction}) "
                                      f"> {1e3 * limits.max_sag_m:.3g} mm")
            f = self.first_resonance_hz[i]
            if limits.min_resonance_hz is not None and f < limits.min_resonance_hz:
                broken.append(f"first isolator resonance {f:.4g} Hz < "
                              f"{limits.min_resonance_hz:.4g} Hz")
            if limits.max_resonance_hz is not None and f > limits.max_resonance_hz:
                broken.append(f"first isolator resonance {f:.4g} Hz > "
                              f"{limits.max_resonance_hz:.4g} Hz")
            out.append(broken)
        return out


def _held_dofs(sweep: GliderSweep) -> np.ndarray:
    """The structure's unknowns that are free with the frame held (its displacement DOFs,
    the ones it shares with the rings and the wing included, removed)."""
    structure = sweep.structure
    frame = structure.mesh.subdomains[names.FRAME]
    held = np.unique(structure.basis.element_dofs[:, np.isin(structure.elements, frame)])
    return np.setdiff1d(structure.dofs, held)


def _part_loads(sweep: GliderSweep, materials: dict, free: np.ndarray
                ) -> dict[str, tuple[np.ndarray, float]]:
    """Per part, ``b_c = int_P rho phi_i e_c dV`` on the free unknowns, ``(n_free, 3)``,
    and its mass ``m``: the centre of mass of ``P`` moves by ``b_c^T u / m`` along ``c``."""
    structure = sweep.structure
    out = {}
    for part in SAG_PARTS:
        columns = [structure.gravity_load(np.eye(3)[c], parts=[part], materials=materials)
                   for c in range(3)]
        mass = float(columns[0].sum())  # the P2 shape functions sum to one
        out[part] = (np.column_stack(columns)[free], mass)
    return out


def isolator_constraints(sweep: GliderSweep, configuration: str,
                         designs: Sequence[RingDesign], *, tol: float = 1e-8,
                         max_points: int = 12, krylov_order: int = 3) -> IsolatorConstraints:
    """Static sag and first isolator resonance of every design in one configuration.

    Parameters
    ----------
    sweep : GliderSweep
        Its structure (any medium; the constraints are those of the structure alone).
    configuration : str
        An isolated configuration of ``sweep`` (``single_stage`` or ``two_stage``).
    designs : sequence of RingDesign
    tol : float, optional
        Largest relative residual of the reduced static responses (default 1e-8).
    max_points : int, optional
        Largest number of factorisations.
    krylov_order : int, optional
        Vectors ``(K^-1 M)^j u``, ``j = 1 .. krylov_order``, added per inertial response
        (the Ritz space of the resonance; default 3).

    Returns
    -------
    IsolatorConstraints
    """
    start = time.perf_counter()
    if isinstance(krylov_order, bool) or not isinstance(krylov_order, int) or krylov_order < 0:
        raise ValueError(f"krylov_order={krylov_order!r} is not allowed: must be an integer "
                         ">= 0")
    rings = ISOLATION_CONFIGURATIONS.get(configuration)
    if not rings or configuration not in sweep.configurations:
        raise ValueError(f"configuration={configuration!r} is not allowed: must be an isolated "
                         f"configuration of the sweep, one of "
                         f"{[c for c in sweep.configurations if ISOLATION_CONFIGURATIONS[c]]}")
    designs = list(designs)
    materials = sweep.materials[configuration]
    design = sweep.structure.design_operator(rings, materials)
    free = _held_dofs(sweep)
    operator = design.operator.submatrix(free, free)
    rubber = {ring: materials[ring] for ring in rings}
    scales = np.array([design.term_scales(d.modulus_factors(rubber, static=True)).real
                       for d in designs])
    exponents = design.term_exponents(rings)
    condensed = _Condensed(operator, free >= sweep.structure.basis.N,
                           [design.pressure_terms[r] for r in rings if r in design.pressure_terms])
    # the inertial loads of the whole mesh's mass (the rows at the held frame's nodes
    # dropped after the product, so the interface nodes carry their share of the weight)
    loads = (sweep.structure.mass(materials) @ sweep.structure.rigid_body_modes())[free][
        condensed.u]
    static_full = np.array([c.real for c in operator.coefficient_values(0.0)])
    basis = np.zeros((condensed.u.sum(), 0))
    factor_times: list[float] = []
    points: list[int] = []
    worst_residual = np.inf
    while True:
        reduced = condensed.reduced(basis, loads)
        residuals = np.array([reduced.residual(s) for s in scales]) if basis.shape[1] \
            else np.full(len(designs), np.inf)
        worst = int(np.argmax(residuals))
        worst_residual = float(residuals[worst])
        if worst_residual <= tol or len(points) >= max_points or worst in points:
            break  # met, out of points, or the worst design is expanded: rounding floor
        # The full (u, p) static system of that design: its responses to the six inertial
        # loads, their Krylov vectors (K^-1 M)^j x and their sensitivities to each ring's
        # modulus.
        weights = static_full * scales[worst]
        lu = factorize(_weighted(operator, weights).real)
        factor_times.append(lu.factor_time_s)
        full_loads = np.zeros((free.size, loads.shape[1]))
        full_loads[condensed.u] = loads
        x = np.real(lu.solve(full_loads))
        vectors = [x]
        for _ in range(krylov_order):  # (K^-1 M)^j x: the inertial Krylov space
            vectors.append(np.real(lu.solve(condensed.full_mass @ vectors[-1])))
        for row in exponents:
            vectors.append(np.real(lu.solve(_weighted(operator, weights * row).real @ x)))
        del lu
        points.append(worst)
        basis = _orthonormal(basis, np.column_stack(vectors)[condensed.u])
    reduced = condensed.reduced(basis, loads)
    part_loads = _part_loads(sweep, materials, free[condensed.u])
    sag = {(part, direction): np.zeros(len(designs))
           for part in SAG_PARTS for direction in SAG_DIRECTIONS}
    first = np.zeros(len(designs))
    for i, s in enumerate(scales):
        u = basis @ reduced.solve(s, 0.0).real            # responses to the six loads
        for part, (b, part_mass) in part_loads.items():
            for direction, c in SAG_DIRECTIONS.items():
                # the load of column c is M e_c: GRAVITY times it is the part's weight
                sag[(part, direction)][i] = GRAVITY * (b[:, c] @ u[:, c]) / part_mass
        first[i] = reduced.first_frequency_hz(s)
    metadata = {"configuration": configuration, "held": names.FRAME,
                "gravity_m_s2": GRAVITY, "directions": dict(SAG_DIRECTIONS),
                "factorizations": len(points), "expansion_designs": points,
                "basis_size": int(basis.shape[1]), "max_relative_residual": worst_residual,
                "tol": tol, "free_unknowns": int(free.size),
                "factor_time_s": [round(t, 4) for t in factor_times],
                "wall_time_s": round(time.perf_counter() - start, 3)}
    logger.info("isolator constraints %s: %d designs, %d factorisations, basis %d, residual "
                "%.2g", configuration, len(designs), len(points), basis.shape[1],
                worst_residual)
    return IsolatorConstraints(designs, configuration, sag, first, metadata)


def _weighted(operator: AffineOperator, weights: np.ndarray) -> sp.csr_matrix:
    """``sum_q w_q A_q``."""
    out = sp.csr_matrix(operator.shape, dtype=complex)
    for w, matrix in zip(weights, operator.matrices):
        if w != 0:
            out = out + w * matrix
    return sp.csr_matrix(out)


def _orthonormal(basis: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``basis`` with the directions of ``vectors`` it lacks, orthonormal; each vector is
    taken at unit length first (a response and its sensitivity differ by orders of
    magnitude, and a direction is dropped by its length against the longest)."""
    vectors = vectors / np.maximum(np.linalg.norm(vectors, axis=0), np.finfo(float).tiny)
    for _ in range(2):
        if basis.shape[1]:
            vectors = vectors - basis @ (basis.T @ vectors)
    q, r, _ = scipy.linalg.qr(vectors, mode="economic", pivoting=True)
    keep = np.abs(np.diag(r)) > 1e-12 * np.abs(r[0, 0])
    return np.column_stack([basis, q[:, keep]])


class _Condensed:
    """The held structure's operator with the rings' pressure condensed:
    ``K_c = K_uu - sum_r K_up,r K_pp,r^-1 K_pu,r``, where ring ``r``'s pressure block
    ``K_pp,r = w_r P_r`` lies in one term (``w_r = f_r(omega) s_r``: a designable ring's own,
    :class:`~vibroacoustic.system.design.DesignOperator`; a ring not designed lies in the
    constant term) and the couplings ``K_up, K_pu``
    lie in terms of constant coefficient and scale 1 (the mixed form's ``int p div v``): a
    displacement-only form, positive definite, that a Ritz basis of displacements projects
    without the saddle point's spurious modes."""

    def __init__(self, operator: AffineOperator, pressure_rows: np.ndarray,
                 pressure_terms: Sequence[int]) -> None:
        self.operator = operator
        self.u = ~pressure_rows
        p = pressure_rows
        self.pressure_terms = list(pressure_terms)
        masses = [q for q, c in enumerate(operator.coefficients)
                  if c.kind == "minus_omega_squared"]
        self.full_mass = sp.csr_matrix(_weighted(operator, np.isin(
            np.arange(len(operator.matrices)), masses).astype(float)).real)
        self.mass = self.full_mass[self.u][:, self.u]
        self.stiff_terms = [q for q in range(len(operator.matrices))
                            if q not in masses and q not in self.pressure_terms]
        self.blocks = [operator.matrices[q][self.u][:, self.u] for q in self.stiff_terms]
        coupling = [q for q in self.stiff_terms if operator.matrices[q][p][:, self.u].nnz]
        for q in coupling:
            if operator.coefficients[q].kind != "constant":
                raise ValueError(f"term {operator.coefficients[q].name!r} couples the rings' "
                                 "pressure to the displacement with a frequency-dependent "
                                 "coefficient: the condensation needs a constant one")
        chosen = _weighted(operator, np.isin(np.arange(len(operator.matrices)),
                                             coupling).astype(float))
        self.coupling = chosen[p][:, self.u]                                     # K_pu
        self.coupling_up = chosen[self.u][:, p]
        # every term's pressure block (a designable ring's own term; a ring that is not
        # designed, e.g. the aluminium ring 2 of single_stage, in the constant term), its
        # rows and its factorisation; the blocks must not share rows
        self.rings = []
        taken = np.zeros(int(p.sum()), dtype=bool)
        for q in [*self.pressure_terms, *self.stiff_terms]:
            block = operator.matrices[q][p][:, p].tocsr()
            if block.nnz == 0:
                continue
            rows = np.flatnonzero(np.diff(block.indptr))
            if taken[rows].any():
                raise ValueError(f"term {operator.coefficients[q].name!r} has pressure rows "
                                 "of another term's block: the condensation needs each "
                                 "mixed part's pressure block in one term")
            taken[rows] = True
            self.rings.append((q, rows, scipy.sparse.linalg.splu(
                block[rows][:, rows].tocsc().astype(complex))))

    def reduced(self, basis: np.ndarray, loads: np.ndarray) -> _Reduced:
        return _Reduced(self, basis, loads)


class _Reduced:
    """``V^T K_q V``, ``V^T B_r^T P_r^-1 B_r V``, ``V^T M V``, ``V^T F`` and the products
    ``K_q V``, ``B_r^T P_r^-1 B_r V`` (for the residual) on a displacement basis ``V``."""

    def __init__(self, condensed: _Condensed, basis: np.ndarray, loads: np.ndarray) -> None:
        self.condensed, self.loads = condensed, loads
        self.products = [block @ basis for block in condensed.blocks]
        self.ring_products = []
        coupled = condensed.coupling @ basis if basis.shape[1] else None
        for q, rows, lu in condensed.rings:
            if coupled is None:
                self.ring_products.append(np.zeros_like(basis, dtype=complex))
                continue
            self.ring_products.append(condensed.coupling_up[:, rows] @ lu.solve(
                np.asarray(coupled[rows], dtype=complex)))
        self.stiff = [basis.T @ p for p in self.products]
        self.ring_stiff = [basis.T @ p for p in self.ring_products]
        self.mass = basis.T @ (condensed.mass @ basis)
        self.rhs = basis.T @ loads
        self.norm = np.linalg.norm(loads, axis=0)

    def _weights(self, scales: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
        values = self.condensed.operator.coefficient_values(omega)
        own = np.array([values[q] * scales[q] for q in self.condensed.stiff_terms])
        rings = np.array([-1.0 / (values[q] * scales[q]) for q, _, _ in self.condensed.rings])
        return own, rings

    def matrix(self, scales: np.ndarray, omega: float) -> np.ndarray:
        """The condensed reduced stiffness ``V^T K_c V`` of a design at ``omega``."""
        own, rings = self._weights(scales, omega)
        out = np.zeros(self.mass.shape, dtype=complex)
        for w, k in zip([*own, *rings], [*self.stiff, *self.ring_stiff]):
            out += w * k
        return out

    def solve(self, scales: np.ndarray, omega: float) -> np.ndarray:
        return np.linalg.solve(self.matrix(scales, omega).real, self.rhs)

    def residual(self, scales: np.ndarray) -> float:
        """Largest relative static residual ``||K_c V y - F|| / ||F||`` over the loads."""
        own, rings = self._weights(scales, 0.0)
        y = self.solve(scales, 0.0)
        ky = sum(w.real * (p.real @ y) for w, p in zip(own, self.products))
        ky = ky + sum(w.real * (p.real @ y) for w, p in zip(rings, self.ring_products))
        return float(np.max(np.linalg.norm(ky - self.loads, axis=0) / self.norm))

    def first_frequency_hz(self, scales: np.ndarray, iterations: int = 30) -> float:
        """Lowest ``omega`` with ``det(Re K_c(omega) - omega^2 M) = 0`` in the basis (a
        fixed point in ``omega``: the rubber's storage modulus rises with frequency)."""
        # M-orthonormal coordinates (directions the basis holds only to rounding dropped)
        m_values, m_vectors = np.linalg.eigh(self.mass)
        keep = m_values > 1e-12 * m_values.max()
        to_m = m_vectors[:, keep] / np.sqrt(m_values[keep])
        omega = 0.0
        for _ in range(iterations):
            standard = to_m.T @ self.matrix(scales, omega).real @ to_m
            lam = scipy.linalg.eigh(0.5 * (standard + standard.T), eigvals_only=True,
                                    subset_by_index=[0, 0])[0]
            new = float(np.sqrt(max(lam, 0.0)))
            converged = abs(new - omega) <= 1e-9 * new
            omega = new
            if converged:
                break
        return omega / (2 * np.pi)
