"""What the hull tests share: the case-file sections of an aluminium hull in water with a
spherical PML (after a ``[mesh]`` / ``[mesh.build]`` and a ``[frequencies]`` section of
their own), and the exact power and surface motion of the breathing spherical shell
(outer radius 0.1 m, wall 0.01 m) they are checked against."""

from __future__ import annotations

import gmsh
import numpy as np

from exact.spheres import elastic_shell_response, pulsating_sphere_impedance
from vibroacoustic.materials import ALUMINIUM, WATER

#: The shell of the closed-form checks: outer radius and wall, m.
A, H = 0.1, 0.01


def hull_in_water(load: str, value: str = "pressure_pa = 1.0") -> str:
    """``[medium]`` to ``[outputs]`` of a hull (volume ``hull``) in water with a PML, the
    load ``value`` on surface ``load``, the wet surface's acceleration as output."""
    return f"""
[medium]
kind = "water"
[materials.hull]
preset = "aluminium"
loss_factor = 0.0
[fluid]
volumes = ["fluid"]
wet_surface = "wet_surface"
[pml]
volumes = ["pml"]
outer_surface = "pml_outer"
[loads.{load}]
{value}
[outputs]
responses = ["wet_surface"]
"""


def breathing_shell(frequency_hz: float) -> tuple[float, float]:
    """Exact radiated power (W) and surface acceleration amplitude (m/s^2) of the shell in
    water under 1 Pa inside (Junger & Feit ch. 6-7):
    ``W = 1/2 Re(z0) |omega u_a|^2 4 pi a^2``."""
    omega = 2 * np.pi * frequency_hz
    u_a, _ = elastic_shell_response(
        inner_radius=A - H, outer_radius=A, omega=omega, internal_pressure=1.0,
        solid_density=ALUMINIUM.density, youngs_modulus=ALUMINIUM.youngs_modulus,
        poisson_ratio=ALUMINIUM.poisson_ratio, fluid_density=WATER.density,
        sound_speed=WATER.sound_speed)
    z0 = pulsating_sphere_impedance(radius=A, omega=omega, density=WATER.density,
                                    sound_speed=WATER.sound_speed)
    power = 0.5 * z0.real * abs(omega * u_a) ** 2 * 4 * np.pi * A ** 2
    return float(power), float(omega ** 2 * abs(u_a))


#: The capsule of the CAD tests (a STEP file in millimetres): radius and cylinder length.
R_MM, L_MM = 95.0, 900.0


def write_step(path, build):
    """Write the OpenCASCADE model that ``build(occ)`` makes to ``path`` (STEP: mm)."""
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("cad")
        build(gmsh.model.occ)
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return path


def capsule(occ):
    """A capsule along ``x``: radius :data:`R_MM`, cylinder :data:`L_MM`, mm."""
    body = occ.addCylinder(0, 0, 0, L_MM, 0, 0, R_MM)
    occ.fuse([(3, body)], [(3, occ.addSphere(0, 0, 0, R_MM)),
                           (3, occ.addSphere(L_MM, 0, 0, R_MM))])
