r"""The lumped 3-DOF prediction beside the finite-element glider (Figs. 15 and 17).

The parts are those of the paper's model (Sec. 3): power system A, battery B, wing C (frame
and wing), with the masses of :func:`lumped_masses` from the exact CAD solids
(:func:`vibroacoustic.models.isolation.part_properties`; each ring's mass split between
the two parts it joins). The glider of the
finite-element study is free (no supports), so the chain is free too: the paper's ground
spring ``k_C`` is left out, and the parts are rigid (``k_A, k_B, k_C`` far above the
rings', the regime of the paper's Fig. 6a). With ``exp(+i omega t)`` and a force ``F`` on A,

.. math::

    \left(\begin{bmatrix} k_1 & -k_1 & 0 \\ -k_1 & k_1 + k_2 & -k_2 \\ 0 & -k_2 & k_2
    \end{bmatrix} - \omega^2 \operatorname{diag}(m_A, m_B, m_C)\right) x
    = \begin{bmatrix} F \\ 0 \\ 0 \end{bmatrix},
    \qquad a_C = -\omega^2 x_C ,

``k_1`` and ``k_2`` the stiffnesses of ring 1 (O-ring, power module to battery) and ring 2
(C-ring, battery to frame). In each configuration a ring is rubber or aluminium
(:func:`vibroacoustic.models.isolation.material_map`): the same ring with the other
material.

Ring stiffness, per drive direction
-----------------------------------
The chain is solved per drive direction of the force on A. ``x`` is the glider axis, the
rings' axis: it shears each rubber layer along the axis, the ``axial`` direction of
:mod:`vibroacoustic.ring_stiffness`. ``y`` and ``z`` push the parts sideways: the rings'
``radial`` stiffness, and for the C-ring (ring 2, its gap centred on ``-z``) ``radial`` for
``y`` and ``radial_gap`` for ``z`` (:data:`RING_DIRECTIONS`). Rotations are left out.

Each spring is the ring's blocked transfer stiffness ``K_21`` (ISO 10846-1, the force on
the blocked outer surface per unit displacement of the inner one), taken quasi-statically
and scaled by the ring material's complex modulus,

.. math::

    k_j(\omega) = K_{21,j}(0)\,(1 + i\eta_j)\,g_j(\omega),

with ``K_21(0)`` the finite-element ring study's value at :data:`STATIC_HZ` for the
material without damping, on the ring's coarse mesh (one quadratic element through the
rubber), and ``(1 + i eta) g(omega) = E*(omega) / E`` of the material
(:meth:`~vibroacoustic.materials.SolidMaterial.complex_youngs_modulus_at`; ``g = 1``
without a viscoelastic model). Quasi-statically every ring stiffness is proportional to
the modulus (constant Poisson ratio), so this is exact as ``omega -> 0``.

Why not the finite-element ``K_21(omega)`` interpolated over frequency: the springs here are
massless and the rings' mass is already lumped into the parts (half to each). A
frequency-dependent ``K_21`` carries the rubber's own inertia, and using it without the
ring's driving-point stiffnesses ``K_11, K_22`` (its full two-port) would count that
inertia twice or not consistently. The quasi-static spring is what the massless chain
can hold; the layer's internal resonances (its half-wave frequency ``c_s / (2h)``, 2.0 kHz
for ring 1 and 1.65 kHz for ring 2 in Table 1's undamped rubber) are outside this model.
Measured on the HS 60 O-ring with the damped rubber: ``|K_21|`` of the finite-element ring
is within 0.1 % of ``K_21(0) |g|`` at 100 Hz, 4 % below it radially and 24 % above it
axially at 1 kHz (docs/lumped_model.md).

The finite-element ring study is imported inside :func:`lumped_glider` so that this
package needs no finite-element layer to be imported.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from geometry import names
from geometry.glider import GliderGeometry

from .. import _validate as check
from ..conventions import angular_frequency
from ..materials import SolidMaterial
from ..models.isolation import (
    ISOLATION_CONFIGURATIONS,
    PartProperties,
    material_map,
    part_properties,
)

if TYPE_CHECKING:
    from geometry.hull_glider import HullGlider

__all__ = [
    "STATIC_HZ",
    "DRIVE_DIRECTIONS",
    "RING_DIRECTIONS",
    "FreeGliderChain",
    "LumpedGlider",
    "lumped_glider",
    "lumped_masses",
]

logger = logging.getLogger(__name__)

#: Frequency at which the ring study's ``K_21`` is taken as the static stiffness, Hz (the
#: rubber's inertia term is ``(f / f_ring)^2 ~ 1e-6`` of it there).
STATIC_HZ = 1.0
#: Drive directions of the force on the power module: the glider axis and the two lateral.
DRIVE_DIRECTIONS = ("x", "y", "z")
#: Ring stiffness direction (:data:`vibroacoustic.ring_stiffness.DIRECTIONS`) that each
#: drive loads, per ring: axial for ``x``; radial for ``y``; for ``z`` radial (ring 1, an
#: O-ring, symmetric) and along the C-ring's gap centre line (ring 2).
RING_DIRECTIONS: dict[str, dict[str, str]] = {
    "x": {names.RING1: "axial", names.RING2: "axial"},
    "y": {names.RING1: "radial", names.RING2: "radial"},
    "z": {names.RING1: "radial", names.RING2: "radial_gap"},
}
#: Ring element size as a fraction of min(h, b): the ring study's ``coarse`` mesh.
RING_MESH_FRACTION = 1.0


def lumped_masses(properties: Mapping[str, PartProperties]) -> tuple[float, float, float]:
    """Masses ``(m_A, m_B, m_C)`` of the paper's 3-DOF model from the part properties, kg.

    ``m_A`` is the power module, ``m_B`` the battery, ``m_C`` the frame and wing; the mass
    of each ring is split equally between the two parts it joins.

    Parameters
    ----------
    properties : mapping
        Volume name to :class:`~vibroacoustic.models.isolation.PartProperties`, as
        :func:`~vibroacoustic.models.isolation.part_properties` gives them (masses in kg).
    """
    m = {k: p.mass for k, p in properties.items()}
    r1 = 0.5 * m[names.RING1]
    r2 = 0.5 * m[names.RING2]
    return (
        m[names.POWER_MODULE] + r1,
        m[names.BATTERY] + r1 + r2,
        m[names.FRAME] + m[names.WING] + r2,
    )


def _modulus_factor(material: SolidMaterial | None, omega: np.ndarray) -> np.ndarray:
    """``E*(omega) / E = (1 + i eta) g(omega)`` of a material, 1 for ``None``."""
    if material is None:
        return np.ones(omega.shape, dtype=complex)
    return np.asarray(material.complex_youngs_modulus_at(omega), dtype=complex) \
        / material.youngs_modulus


@dataclass(frozen=True)
class FreeGliderChain:
    """Free chain ``m_A - k_1 - m_B - k_2 - m_C`` driven on ``m_A``.

    Parameters
    ----------
    configuration : str
        Isolation configuration it stands for.
    masses : tuple of float
        ``(m_A, m_B, m_C)``, kg.
    k1, k2 : float
        Quasi-static stiffness of ring 1 and ring 2 in the drive's direction, N/m.
    material1, material2 : SolidMaterial, optional
        Materials of the rings: the springs are ``k_j (1 + i eta_j) g_j(omega)``
        (complex and frequency dependent, :meth:`spring_stiffness`); ``None``: ``k_j``.
    drive : str, optional
        The drive direction it stands for (a label).
    """

    configuration: str
    masses: tuple[float, float, float]
    k1: float
    k2: float
    material1: SolidMaterial | None = None
    material2: SolidMaterial | None = None
    drive: str = "x"

    def __post_init__(self) -> None:
        if len(self.masses) != 3:
            raise ValueError(f"masses={self.masses!r} is not allowed: give (m_A, m_B, m_C)")
        object.__setattr__(self, "masses", tuple(check.positive(f"masses[{i}]", m)
                                                 for i, m in enumerate(self.masses)))
        object.__setattr__(self, "k1", check.positive("k1", self.k1))
        object.__setattr__(self, "k2", check.positive("k2", self.k2))

    def spring_stiffness(self, frequency_hz: ArrayLike) -> np.ndarray:
        """``(k_1(omega), k_2(omega))``, complex, shape ``(n_freq, 2)``, N/m."""
        omega = angular_frequency(np.atleast_1d(np.asarray(frequency_hz, dtype=float)))
        return np.stack([self.k1 * _modulus_factor(self.material1, omega),
                         self.k2 * _modulus_factor(self.material2, omega)], axis=-1)

    def stiffness_matrix(self, frequency_hz: ArrayLike | None = None) -> np.ndarray:
        """``K`` of the free chain, N/m (singular: the rigid translation): real with the
        quasi-static springs (``frequency_hz`` None), else complex, ``(n_freq, 3, 3)``."""
        if frequency_hz is None:
            k = np.array([[self.k1, self.k2]], dtype=complex)
        else:
            k = self.spring_stiffness(frequency_hz)
        k1, k2 = k[:, 0], k[:, 1]
        out = np.zeros((k.shape[0], 3, 3), dtype=complex)
        out[:, 0, 0], out[:, 0, 1], out[:, 1, 0] = k1, -k1, -k1
        out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = k1 + k2, -k2, -k2, k2
        return out.real[0] if frequency_hz is None else out

    def displacement(self, frequency_hz: ArrayLike, force: float = 1.0) -> np.ndarray:
        """``x = (K(omega) - omega^2 M)^{-1} [F, 0, 0]``, complex, shape ``(n_freq, 3)``, m."""
        freq = check.positive_array("frequency_hz", frequency_hz)
        omega = angular_frequency(freq)
        z = self.stiffness_matrix(freq) - omega[:, None, None] ** 2 * np.diag(self.masses)
        rhs = np.zeros((freq.size, 3, 1), dtype=complex)
        rhs[:, 0, 0] = check.real_number("force", force)
        return np.linalg.solve(z, rhs)[..., 0]

    def wing_acceleration(self, frequency_hz: ArrayLike, force: float = 1.0) -> np.ndarray:
        """``|a_C| = omega^2 |x_C|`` of the wing mass, m/s^2."""
        freq = check.positive_array("frequency_hz", frequency_hz)
        return angular_frequency(freq) ** 2 * np.abs(self.displacement(freq, force)[:, 2])

    def natural_frequencies(self) -> np.ndarray:
        """The two elastic natural frequencies of the quasi-static, undamped springs (the
        third is the rigid mode at 0), Hz."""
        import scipy.linalg

        w2 = scipy.linalg.eigh(self.stiffness_matrix(), np.diag(self.masses),
                               eigvals_only=True)
        return np.sqrt(np.clip(w2[1:], 0.0, None)) / (2.0 * np.pi)


@dataclass(frozen=True)
class LumpedGlider:
    """The chains per drive direction and configuration, and how their parameters were
    obtained.

    Attributes
    ----------
    chains_by_drive : dict of str to dict of str to FreeGliderChain
        ``chains_by_drive[drive][configuration]``, drives :data:`DRIVE_DIRECTIONS`.
    metadata : dict
    """

    chains_by_drive: dict[str, dict[str, FreeGliderChain]]
    metadata: dict[str, Any]

    @property
    def chains(self) -> dict[str, FreeGliderChain]:
        """The axial (``x``) drive's chains, by configuration."""
        return self.chains_by_drive["x"]

    def chain(self, configuration: str, drive: str = "x") -> FreeGliderChain:
        """The chain of one configuration and drive direction."""
        if drive not in self.chains_by_drive:
            raise ValueError(f"drive={drive!r} is not allowed: must be one of "
                             f"{list(self.chains_by_drive)}")
        chains = self.chains_by_drive[drive]
        if configuration not in chains:
            raise ValueError(f"configuration={configuration!r} is not allowed: must be one "
                             f"of {list(chains)}")
        return chains[configuration]

    def wing_acceleration(self, configuration: str, frequency_hz: ArrayLike,
                          drive: str = "x") -> np.ndarray:
        """``|a_C|`` (m/s^2) under a 1 N force on the power module along ``drive``."""
        return self.chain(configuration, drive).wing_acceleration(frequency_hz)


def _ring_materials(rubber: SolidMaterial | None, structure: SolidMaterial | None = None
                    ) -> dict[str, SolidMaterial]:
    """Every material a ring takes in some isolation configuration, by name, the softest
    (the rubber) first."""
    out: dict[str, SolidMaterial] = {}
    for configuration in ISOLATION_CONFIGURATIONS:
        for volume, material in _material_map(configuration, rubber,
                                              structure=structure).items():
            if volume in names.ISOLATOR_VOLUMES:
                out.setdefault(material.name, material)
    return dict(sorted(out.items(), key=lambda item: item[1].youngs_modulus))


def _material_map(configuration: str, rubber: SolidMaterial | None,
                  buoyancy: str = "neutral", structure: SolidMaterial | None = None
                  ) -> dict[str, SolidMaterial]:
    given = {k: v for k, v in (("rubber", rubber), ("structure", structure)) if v is not None}
    return material_map(configuration, buoyancy=buoyancy, **given)


def _ring_stiffness(glider: GliderGeometry, rubber: SolidMaterial | None,
                    structure: SolidMaterial | None = None
                    ) -> tuple[dict[str, dict[str, dict[str, float]]], dict]:
    """Quasi-static transfer stiffness ``K_21`` (N/m) of ring 1 and ring 2 in each material
    they take (without its damping) and each direction a drive loads:
    ``out[volume][material name][direction]``."""
    # The finite-element ring study, imported here: the chain itself needs none of it.
    from geometry.cache import cached_ring_mesh

    from ..mesh import load_mesh
    from ..ring_stiffness import RingStiffnessModel

    materials = _ring_materials(rubber, structure)
    out: dict[str, dict[str, dict[str, float]]] = {}
    sizes: dict[str, Any] = {}
    for volume, ring in ((names.RING1, glider.ring1), (names.RING2, glider.ring2)):
        directions = tuple(dict.fromkeys(RING_DIRECTIONS[d][volume] for d in DRIVE_DIRECTIONS))
        size = RING_MESH_FRACTION * min(ring.thickness, ring.width)
        mesh = load_mesh(cached_ring_mesh(ring, mesh_size=size))
        # assembled with the rubber, as the ring study is; each call below names its material
        model = RingStiffnessModel(mesh, next(iter(materials.values())))
        out[volume] = {}
        for name, mat in materials.items():
            elastic = mat.with_damping(loss_factor=0.0, viscoelastic=None)
            res = model.dynamic_stiffness([STATIC_HZ], directions, material=elastic)
            out[volume][name] = {d: float(res.stiffness(d, "transfer")[0].real)
                                 for d in directions}
        sizes[volume] = {"mesh_size_m": size, "n_dofs": int(model.structure.dofs.size)}
    return out, sizes


def _damping_label(material: SolidMaterial) -> dict[str, Any]:
    model = material.viscoelastic
    return {"loss_factor": material.loss_factor,
            "viscoelastic": None if model is None else dict(zip(
                ("high_frequency_ratio", "relaxation_time_s", "order"), model.parameters))}


def lumped_glider(glider: GliderGeometry | HullGlider | None = None, *,
                  rubber: SolidMaterial | None = None, buoyancy: str = "neutral",
                  structure: SolidMaterial | None = None) -> LumpedGlider:
    """Masses from the geometry, ring stiffness from the ring study (two rings, each in
    its materials, one static solve each).

    Parameters
    ----------
    glider : GliderGeometry or HullGlider, optional
        Dimensions, m (default the paper's), or the section placed in a user's hull (the
        masses are its parts', the rings its section's).
    rubber : SolidMaterial, optional
        The rings' rubber where a configuration isolates, with its damping: a loss factor
        and/or a viscoelastic model enter as ``(1 + i eta) g(omega)`` of the springs.
        Default: :func:`~vibroacoustic.models.isolation.material_map`'s
        (:data:`~vibroacoustic.materials.DAMPED_RUBBER`); the paper's undamped Table-1
        rubber is :data:`~vibroacoustic.materials.RUBBER`.
    buoyancy : {"neutral", "paper"}, optional
        The parts' densities (:func:`~vibroacoustic.models.isolation.material_map`): a
        neutrally buoyant section (default) or the paper's all-aluminium parts.
    structure : SolidMaterial, optional
        The structure's material, that of a ring where a configuration does not isolate
        (default :func:`~vibroacoustic.models.isolation.material_map`'s,
        :data:`~vibroacoustic.materials.DAMPED_ALUMINIUM`).

    Returns
    -------
    LumpedGlider
        One :class:`FreeGliderChain` per drive direction (:data:`DRIVE_DIRECTIONS`) and
        isolation configuration
        (:data:`~vibroacoustic.models.isolation.ISOLATION_CONFIGURATIONS`), with the masses
        (kg), the quasi-static ring stiffness per direction (N/m), the damping and the
        natural frequencies (Hz) in its metadata.
    """
    start = time.perf_counter()
    g = GliderGeometry() if glider is None else glider
    stiffness, ring_meshes = _ring_stiffness(g.section, rubber, structure)
    chains: dict[str, dict[str, FreeGliderChain]] = {d: {} for d in DRIVE_DIRECTIONS}
    masses: dict[str, list[float]] = {}
    springs: dict[str, dict[str, dict[str, float]]] = {d: {} for d in DRIVE_DIRECTIONS}
    damping: dict[str, dict[str, Any]] = {}
    for configuration in ISOLATION_CONFIGURATIONS:
        mats = _material_map(configuration, rubber, buoyancy, structure)
        m = lumped_masses(part_properties(g, configuration, materials=mats))
        masses[configuration] = [round(v, 4) for v in m]
        ring_mats = (mats[names.RING1], mats[names.RING2])
        damping[configuration] = {v: {"material": mat.name, **_damping_label(mat)}
                                  for v, mat in zip((names.RING1, names.RING2), ring_mats)}
        for drive in DRIVE_DIRECTIONS:
            k1, k2 = (stiffness[v][mat.name][RING_DIRECTIONS[drive][v]]
                      for v, mat in zip((names.RING1, names.RING2), ring_mats))
            chains[drive][configuration] = FreeGliderChain(configuration, m, k1, k2,
                                                           *ring_mats, drive=drive)
            springs[drive][configuration] = {"k1": k1, "k2": k2}
    meta = {
        "model": "free 3-mass chain m_A - k1 - m_B - k2 - m_C per drive direction, rigid "
                 "parts, massless rings k_j(omega) = K_21,j(0) (1 + i eta_j) g_j(omega), "
                 "force on m_A, response |a| of m_C",
        "masses_kg": masses,
        "buoyancy": buoyancy,
        "ring_stiffness_n_per_m": springs,
        "ring_stiffness_quantity": "blocked transfer stiffness K_21 = F_2/u_1 (ISO 10846-1), "
                                   "quasi-static, of the material without its damping",
        "ring_directions": RING_DIRECTIONS,
        "ring_direction_reason": "x is the glider axis, the rings' axis: axial shear of the "
                                 "rubber layer; y, z lateral: the rings' radial stiffness "
                                 "(ring 2's gap centred on -z: radial_gap for z)",
        "ring_damping": damping,
        "ring_stiffness_at_hz": STATIC_HZ,
        "ring_meshes": ring_meshes,
        "natural_frequencies_hz": {
            drive: {c: [round(f, 2) for f in ch.natural_frequencies()]
                    for c, ch in by_configuration.items()}
            for drive, by_configuration in chains.items()},
        "time_s": round(time.perf_counter() - start, 2),
    }
    logger.info("lumped glider: k1 = %.4g N/m, k2 = %.4g N/m (rubber, axial), %.1f s",
                springs["x"]["two_stage"]["k1"], springs["x"]["two_stage"]["k2"],
                meta["time_s"])
    return LumpedGlider(chains, meta)
