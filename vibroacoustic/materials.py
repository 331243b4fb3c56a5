"""Immutable solid and fluid materials, the paper's presets, and rubber from Shore hardness.

Solids carry an optional structural loss factor ``eta``: the complex Young's modulus is
``E (1 + i eta)`` under the ``exp(+i omega t)`` convention (a positive ``eta`` dissipates).

Rubber follows Liu et al. (2022), Eqs. (14)-(18): a two-parameter Mooney-Rivlin solid

.. math::

    W = C_{10} (I_1 - 3) + C_{01} (I_2 - 3) + \\tfrac{K_0}{2} (J - 1)^2,
    \\quad C_{01} = 0.25\\, C_{10},\\quad E = 6 (C_{10} + C_{01}),

    E\\,[\\mathrm{MPa}] = \\frac{15.75 + 2.15\\, H_A}{100 - H_A},\\quad
    K_0 = \\frac{E}{3 (1 - 2 \\nu)},

with ``H_A`` the Shore A hardness (the hardness-modulus relation of Kunz & Studer,
Kunststoffe 6/2006, stated for 30 <= H_A <= 95). Small harmonic motion about the unstrained
state linearises ``W`` to an isotropic solid with shear modulus ``mu = 2 (C10 + C01) = E/3``
and bulk modulus ``K0``; :meth:`MooneyRivlinRubber.linearised` gives that solid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import _validate as check

__all__ = [
    "SolidMaterial",
    "FluidMaterial",
    "MooneyRivlinRubber",
    "rubber_from_shore",
    "shore_a_youngs_modulus",
    "SHORE_A_RANGE",
    "ALUMINIUM",
    "RUBBER",
    "WATER",
    "AIR",
    "MEDIA",
    "medium",
]

#: Shore A hardness range in which the Kunz-Studer relation (Eq. 17) is stated to hold.
SHORE_A_RANGE = (30.0, 95.0)


def _check_name(name: object) -> str:
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"name={name!r} is not allowed: must be a non-empty string")
    return name


@dataclass(frozen=True)
class SolidMaterial:
    """Linear isotropic solid.

    Parameters
    ----------
    name : str
        Label used in results and metadata.
    density : float
        Mass density, kg/m^3 (> 0).
    youngs_modulus : float
        Young's modulus ``E``, Pa (> 0).
    poisson_ratio : float
        Poisson ratio ``nu``, in the open interval (-1, 0.5).
    loss_factor : float, optional
        Structural loss factor ``eta >= 0``; the complex modulus is ``E (1 + i eta)``.
    """

    name: str
    density: float
    youngs_modulus: float
    poisson_ratio: float
    loss_factor: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        object.__setattr__(self, "density", check.positive("density", self.density))
        object.__setattr__(
            self, "youngs_modulus", check.positive("youngs_modulus", self.youngs_modulus)
        )
        object.__setattr__(
            self,
            "poisson_ratio",
            check.in_interval(
                "poisson_ratio", self.poisson_ratio, -1.0, 0.5, closed_low=False, closed_high=False
            ),
        )
        object.__setattr__(self, "loss_factor", check.non_negative("loss_factor", self.loss_factor))

    @property
    def complex_youngs_modulus(self) -> complex:
        """``E (1 + i eta)``, Pa."""
        return self.youngs_modulus * (1.0 + 1j * self.loss_factor)

    @property
    def shear_modulus(self) -> complex:
        """Complex shear modulus ``mu = E* / (2 (1 + nu))``, Pa."""
        return self.complex_youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def bulk_modulus(self) -> complex:
        """Complex bulk modulus ``K = E* / (3 (1 - 2 nu))``, Pa."""
        return self.complex_youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    @property
    def lame_parameters(self) -> tuple[complex, complex]:
        """Complex Lamé parameters ``(lambda, mu)``, Pa."""
        nu = self.poisson_ratio
        e = self.complex_youngs_modulus
        lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        return lam, self.shear_modulus

    @property
    def bar_wave_speed(self) -> float:
        """Longitudinal bar (rod) wave speed ``sqrt(E / rho)``, m/s."""
        return math.sqrt(self.youngs_modulus / self.density)

    @property
    def shear_wave_speed(self) -> float:
        """Shear wave speed ``sqrt(mu / rho)`` of the lossless solid, m/s."""
        return math.sqrt(self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio)) / self.density)

    def with_loss_factor(self, loss_factor: float) -> SolidMaterial:
        """A copy with another loss factor."""
        return SolidMaterial(
            self.name, self.density, self.youngs_modulus, self.poisson_ratio, loss_factor
        )


@dataclass(frozen=True)
class FluidMaterial:
    """Lossless acoustic fluid.

    Parameters
    ----------
    name : str
        Label used in results and metadata.
    density : float
        Mass density ``rho``, kg/m^3 (> 0).
    sound_speed : float
        Speed of sound ``c``, m/s (> 0).
    """

    name: str
    density: float
    sound_speed: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        object.__setattr__(self, "density", check.positive("density", self.density))
        object.__setattr__(self, "sound_speed", check.positive("sound_speed", self.sound_speed))

    @property
    def bulk_modulus(self) -> float:
        """Adiabatic bulk modulus ``rho c^2``, Pa."""
        return self.density * self.sound_speed**2

    @property
    def characteristic_impedance(self) -> float:
        """Characteristic impedance ``rho c``, Pa s/m."""
        return self.density * self.sound_speed

    def wavenumber(self, frequency_hz: float) -> float:
        """Acoustic wavenumber ``k = 2 pi f / c``, rad/m."""
        return 2.0 * math.pi * check.positive("frequency_hz", frequency_hz) / self.sound_speed

    def wavelength(self, frequency_hz: float) -> float:
        """Acoustic wavelength ``c / f``, m."""
        return self.sound_speed / check.positive("frequency_hz", frequency_hz)


def shore_a_youngs_modulus(hardness: float) -> float:
    """Young's modulus in Pa from Shore A hardness, Eq. (17).

    ``E = (15.75 + 2.15 H_A) / (100 - H_A)`` MPa, for ``H_A`` in :data:`SHORE_A_RANGE`.
    """
    ha = check.in_interval("hardness", hardness, *SHORE_A_RANGE)
    return 1e6 * (15.75 + 2.15 * ha) / (100.0 - ha)


@dataclass(frozen=True)
class MooneyRivlinRubber:
    """Two-parameter Mooney-Rivlin rubber defined by its Shore A hardness (Eqs. 14-18).

    Build it with :func:`rubber_from_shore`. All moduli are in Pa.

    Attributes
    ----------
    hardness : float
        Shore A hardness ``H_A``.
    poisson_ratio : float
        Poisson ratio ``nu`` that fixes the bulk modulus, Eq. (18).
    density : float
        kg/m^3.
    loss_factor : float
        Structural loss factor of the linearised solid (0: the paper's undamped rubber).
    youngs_modulus : float
        ``E`` from Eq. (17).
    c10, c01 : float
        Mooney-Rivlin constants, ``C10 = E / 7.5`` and ``C01 = 0.25 C10`` (Eqs. 15-16).
    bulk_modulus : float
        ``K0 = E / (3 (1 - 2 nu))``, Eq. (18).
    """

    hardness: float
    poisson_ratio: float = 0.49
    density: float = 1100.0
    loss_factor: float = 0.0
    youngs_modulus: float = field(init=False)
    c10: float = field(init=False)
    c01: float = field(init=False)
    bulk_modulus: float = field(init=False)

    def __post_init__(self) -> None:
        e = shore_a_youngs_modulus(self.hardness)
        nu = check.in_interval(
            "poisson_ratio", self.poisson_ratio, -1.0, 0.5, closed_low=False, closed_high=False
        )
        object.__setattr__(self, "hardness", float(self.hardness))
        object.__setattr__(self, "poisson_ratio", nu)
        object.__setattr__(self, "density", check.positive("density", self.density))
        object.__setattr__(self, "loss_factor", check.non_negative("loss_factor", self.loss_factor))
        c10 = e / 7.5  # E = 6 (C10 + C01) = 7.5 C10
        object.__setattr__(self, "youngs_modulus", e)
        object.__setattr__(self, "c10", c10)
        object.__setattr__(self, "c01", 0.25 * c10)
        object.__setattr__(self, "bulk_modulus", e / (3.0 * (1.0 - 2.0 * nu)))

    @property
    def shear_modulus(self) -> float:
        """Small-strain shear modulus ``mu = 2 (C10 + C01)``, Pa."""
        return 2.0 * (self.c10 + self.c01)

    def linearised(self) -> SolidMaterial:
        """The isotropic linear solid with shear modulus ``mu`` and bulk modulus ``K0``.

        ``E_lin = 9 K0 mu / (3 K0 + mu)`` and ``nu_lin = (3 K0 - 2 mu) / (2 (3 K0 + mu))``.
        Because ``mu = E/3`` is the incompressible value while ``K0`` is finite,
        ``E_lin`` is slightly below ``E`` (0.66 % at ``nu = 0.49``) and ``nu_lin`` slightly
        above ``nu``.
        """
        mu = self.shear_modulus
        k = self.bulk_modulus
        e_lin = 9.0 * k * mu / (3.0 * k + mu)
        nu_lin = (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu))
        return SolidMaterial(
            f"rubber_HS{self.hardness:g}", self.density, e_lin, nu_lin, self.loss_factor
        )


def rubber_from_shore(
    hardness: float,
    *,
    poisson_ratio: float = 0.49,
    density: float = 1100.0,
    loss_factor: float = 0.0,
) -> MooneyRivlinRubber:
    """Mooney-Rivlin rubber from Shore A hardness through Eqs. (14)-(18).

    Parameters
    ----------
    hardness : float
        Shore A hardness, in :data:`SHORE_A_RANGE` (30 to 95).
    poisson_ratio : float, optional
        Poisson ratio for the bulk modulus, Eq. (18); Table 1 uses 0.49.
    density : float, optional
        kg/m^3; Table 1 uses 1100.
    loss_factor : float, optional
        Structural loss factor of the linearised solid.

    Examples
    --------
    >>> r = rubber_from_shore(60)
    >>> round(r.youngs_modulus / 1e6, 4)  # (15.75 + 129) / 40 MPa
    3.6187
    """
    return MooneyRivlinRubber(hardness, poisson_ratio, density, loss_factor)


#: Aluminium of the glider structure, Table 1.
ALUMINIUM = SolidMaterial("aluminium", 2780.0, 7.2e10, 0.3)
#: Isolator rubber, Table 1.
RUBBER = SolidMaterial("rubber", 1100.0, 1.0e7, 0.49)
#: Sea water, nominal.
WATER = FluidMaterial("water", 1000.0, 1500.0)
#: Air at about 20 degC.
AIR = FluidMaterial("air", 1.21, 343.0)

#: The media a model can be in, by name: the fluid, or ``None`` in vacuo (the structure
#: without fluid loading, the paper's "in air").
MEDIA: dict[str, FluidMaterial | None] = {"vacuum": None, "water": WATER, "air": AIR}


def medium(name: str) -> FluidMaterial | None:
    """The fluid of the medium called ``name`` in :data:`MEDIA` (``None`` for ``"vacuum"``).

    Raises
    ------
    ValueError
        If ``name`` is not one of the names of :data:`MEDIA`.

    Examples
    --------
    >>> medium("water").sound_speed
    1500.0
    >>> medium("vacuum") is None
    True
    """
    if not isinstance(name, str) or name not in MEDIA:
        raise ValueError(f"medium={name!r} is not allowed: must be one of {sorted(MEDIA)}")
    return MEDIA[name]
