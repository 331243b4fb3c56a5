"""Dynamic stiffness of rubber ring isolators (Liu et al. 2022, Sec. 4.1, Eqs. 11-13).

The outer cylindrical surface of the ring is fixed (bonded to its housing) and the inner
one (bonded to the part it carries) is moved rigidly by a harmonic displacement
``delta d`` in a direction ``d``. With ``A(omega) = K - omega^2 M`` of the P2 ring and the
prescribed DOFs eliminated (:class:`~vibroacoustic.solve.harmonic.HarmonicProblem`), the
reaction on the inner surface gives

.. math:: K_D(\\omega) = \\frac{d \\cdot \\sum_{i \\in \\text{inner}} r_i}{\\delta}
          \\quad [\\mathrm{N/m}],

the force needed per unit displacement: Eq. (13) condensed onto the driven surface. It is
complex where the rubber has a loss factor. The ring's matrices are assembled once; the
rubber (hardness, loss factor) and the frequency enter as scalars.

Ring axes follow :mod:`geometry.rings`: the ring's axis is ``x``; a C-ring's gap is
centred on ``-z``. Directions:

``axial``
    ``d = e_x``: shear of the rubber layer along the axis.
``radial``
    ``d = e_y``: sideways, for a C-ring perpendicular to the gap's centre line.
``radial_gap``
    ``d = e_z``: sideways along the gap's centre line (for an O-ring the same as
    ``radial`` by symmetry).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from skfem.mesh import Mesh

from . import _validate as check
from .materials import SolidMaterial
from .solve.harmonic import HarmonicProblem
from .system.structure import StructuralModel

__all__ = ["DIRECTIONS", "RingStiffnessModel", "RingStiffnessResult"]

logger = logging.getLogger(__name__)

#: Drive directions (unit vectors) of the inner surface.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "axial": (1.0, 0.0, 0.0),
    "radial": (0.0, 1.0, 0.0),
    "radial_gap": (0.0, 0.0, 1.0),
}


@dataclass(frozen=True)
class RingStiffnessResult:
    """Complex dynamic stiffness ``K_D`` (N/m) per direction, against frequency (Hz)."""

    frequency_hz: np.ndarray
    stiffness: dict[str, np.ndarray]
    metadata: dict[str, Any] = field(default_factory=dict)

    def magnitude(self, direction: str) -> np.ndarray:
        """``|K_D|`` in N/m."""
        return np.abs(self.stiffness[direction])


class RingStiffnessModel:
    """A meshed ring, assembled once, whose dynamic stiffness is asked for many times.

    Parameters
    ----------
    mesh : skfem mesh
        From :func:`vibroacoustic.mesh.load_mesh` of a :func:`geometry.rings.build_ring_mesh`
        file: volume ``volume`` and surfaces ``inner`` and ``outer``.
    volume, inner, outer : str
        Group names (defaults: :mod:`geometry.names` ``ring``, ``ring_inner``,
        ``ring_outer``).
    material : SolidMaterial
        The rubber used where a call does not give one.
    mixed : bool, optional
        Model the ring in the locking-free mixed P2/P1 form (default). The pure P2
        displacement form overestimates the radial stiffness of a thin bonded rubber
        layer badly on practical meshes (volumetric locking; see docs/ring_stiffness.md).
    """

    def __init__(self, mesh: Mesh, material: SolidMaterial, *, volume: str = "ring",
                 inner: str = "ring_inner", outer: str = "ring_outer", mixed: bool = True
                 ) -> None:
        self.structure = StructuralModel(mesh, {volume: material}, mixed=(volume,) if mixed else ())
        self.volume = volume
        self.inner_dofs = self.structure.boundary_dofs(inner)
        self.outer_dofs = self.structure.boundary_dofs(outer)
        shared = np.intersect1d(self.inner_dofs, self.outer_dofs)
        if shared.size:
            raise ValueError(f"surfaces {inner!r} and {outer!r} share {shared.size} DOFs: "
                             "the ring would be driven and fixed at once")
        self.material = material
        self.n_free_dofs = int(self.structure.dofs.size - self.inner_dofs.size
                               - self.outer_dofs.size)

    def _problem(self, material: SolidMaterial, directions: Sequence[str], amplitude: float
                 ) -> HarmonicProblem:
        """One problem, one load case (column) per direction: they share A_ff(omega)."""
        for direction in directions:
            if direction not in DIRECTIONS:
                raise ValueError(f"direction={direction!r} is not allowed: must be one of "
                                 f"{sorted(DIRECTIONS)}")
        drive = np.array([DIRECTIONS[d] for d in directions]).T  # (3, n_directions)
        dofs = np.concatenate([self.inner_dofs, self.outer_dofs])
        values = np.zeros((dofs.size, len(directions)), dtype=complex)
        values[: self.inner_dofs.size] = amplitude * drive[self.inner_dofs % 3]
        order = np.argsort(dofs)
        return HarmonicProblem(self.structure.operator({self.volume: material}),
                               prescribed_dofs=dofs[order], prescribed_values=values[order],
                               active_dofs=self.structure.dofs)

    def dynamic_stiffness(self, frequencies_hz: ArrayLike,
                          directions: Sequence[str] = ("radial", "axial"), *,
                          material: SolidMaterial | None = None, amplitude: float = 1e-6,
                          backend: str = "auto", progress: bool = False
                          ) -> RingStiffnessResult:
        """``K_D(f)`` (N/m, complex) in each direction.

        Parameters
        ----------
        frequencies_hz : array
            Frequencies, Hz (> 0).
        directions : sequence of str
            Keys of :data:`DIRECTIONS`.
        material : SolidMaterial, optional
            Rubber to use instead of the model's (no re-assembly).
        amplitude : float
            Imposed displacement ``delta``, m (the problem is linear: it only scales).
        """
        freqs = check.positive_array("frequencies_hz", frequencies_hz)
        amp = check.positive("amplitude", amplitude)
        mat = self.material if material is None else material
        start = time.perf_counter()
        problem = self._problem(mat, directions, amp)
        inner_rows = np.searchsorted(problem.prescribed_dofs, self.inner_dofs)
        weights = np.array([DIRECTIONS[d] for d in directions]).T[self.inner_dofs % 3]

        def forces(sol):
            # Reaction on the inner surface along each drive direction: (n_directions,)
            return np.einsum("ij,ij->j", weights, sol.reactions[inner_rows])

        values, solver = problem.sweep(freqs, forces, backend=backend, progress=progress)
        kd = np.asarray(values) / amp  # (n_freq, n_directions)
        out = {d: kd[:, j] for j, d in enumerate(directions)}
        meta = {
            "material": {"name": mat.name, "density": mat.density,
                         "youngs_modulus": mat.youngs_modulus,
                         "poisson_ratio": mat.poisson_ratio, "loss_factor": mat.loss_factor},
            "n_dofs": int(self.structure.dofs.size), "n_free_dofs": self.n_free_dofs,
            "n_elements": int(self.structure.elements.size),
            "assembly_time_s": round(self.structure.assembly_time_s, 4),
            "sweep_time_s": round(time.perf_counter() - start, 4),
            "solver": solver,
        }
        return RingStiffnessResult(freqs, out, meta)
