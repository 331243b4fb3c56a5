"""What :mod:`geometry` needs to know of a material: the wave speeds and densities it sizes
meshes and weighs parts with.

:mod:`geometry` names parts and builds meshes; which material fills a part is decided by
the model layer (:mod:`vibroacoustic.models.isolation`). Builders and sizing functions
therefore take any object with the attributes below (structural typing):
:class:`vibroacoustic.materials.SolidMaterial` is an :class:`ElasticMedium` and
:class:`vibroacoustic.materials.FluidMaterial` an :class:`AcousticMedium`.

:class:`SizingSolid` holds just the elastic constants a mesh is sized for, so that a
builder can have a default without importing a material library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from . import _validate as check

__all__ = ["ElasticMedium", "AcousticMedium", "SizingSolid"]


@runtime_checkable
class ElasticMedium(Protocol):
    """A linear isotropic solid as far as mesh sizing and part masses go.

    Attributes
    ----------
    name : str
        Label.
    density : float
        Mass density, kg/m^3.
    youngs_modulus : float
        Young's modulus ``E``, Pa (real: the lossless part).
    poisson_ratio : float
        Poisson ratio ``nu``.
    shear_wave_speed : float
        ``sqrt(E / (2 (1 + nu)) / rho)``, m/s.
    """

    @property
    def name(self) -> str: ...

    @property
    def density(self) -> float: ...

    @property
    def youngs_modulus(self) -> float: ...

    @property
    def poisson_ratio(self) -> float: ...

    @property
    def shear_wave_speed(self) -> float: ...


@runtime_checkable
class AcousticMedium(Protocol):
    """A fluid as far as mesh sizing goes.

    Attributes
    ----------
    name : str
        Label.
    density : float
        Mass density, kg/m^3.
    sound_speed : float
        Speed of sound ``c``, m/s.
    """

    @property
    def name(self) -> str: ...

    @property
    def density(self) -> float: ...

    @property
    def sound_speed(self) -> float: ...


@dataclass(frozen=True)
class SizingSolid:
    """The elastic constants a mesh is sized for (an :class:`ElasticMedium`).

    Parameters
    ----------
    name : str
        Label.
    density : float
        kg/m^3 (> 0).
    youngs_modulus : float
        Pa (> 0).
    poisson_ratio : float
        In the open interval (-1, 0.5).
    """

    name: str
    density: float
    youngs_modulus: float
    poisson_ratio: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"name={self.name!r} is not allowed: must be a non-empty string")
        object.__setattr__(self, "density", check.positive("density", self.density))
        object.__setattr__(
            self, "youngs_modulus", check.positive("youngs_modulus", self.youngs_modulus)
        )
        object.__setattr__(
            self,
            "poisson_ratio",
            check.in_interval("poisson_ratio", self.poisson_ratio, -1.0, 0.5,
                              closed_low=False, closed_high=False),
        )

    @property
    def shear_wave_speed(self) -> float:
        """``sqrt(mu / rho)``, m/s, with ``mu = E / (2 (1 + nu))``."""
        return math.sqrt(self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio)) / self.density)
