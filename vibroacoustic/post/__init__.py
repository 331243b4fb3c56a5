"""Outputs: radiated sound power, pressure at field points and far away, VTU fields."""

from .acceleration import SurfaceAcceleration
from .field import (
    AIR_PRESSURE_REFERENCE,
    WATER_PRESSURE_REFERENCE,
    far_field_pattern,
    kirchhoff_pressure,
    pressure_at,
    sound_pressure_level_db,
)
from .power import closed_surface_power, prescribed_velocity_power, wet_surface_power
from .vtu import write_vtu

__all__ = [
    "SurfaceAcceleration",
    "AIR_PRESSURE_REFERENCE",
    "WATER_PRESSURE_REFERENCE",
    "closed_surface_power",
    "far_field_pattern",
    "kirchhoff_pressure",
    "prescribed_velocity_power",
    "pressure_at",
    "sound_pressure_level_db",
    "wet_surface_power",
    "write_vtu",
]
