"""Outputs: radiated sound power (through the wet surface, of the outgoing field on a
sphere, and its compact-body estimate at low frequency), pressure at field points and far
away, VTU fields."""

from .acceleration import SurfaceAcceleration
from .field import (
    AIR_PRESSURE_REFERENCE,
    WATER_PRESSURE_REFERENCE,
    far_field_pattern,
    kirchhoff_pressure,
    locate_points,
    pressure_at,
    sound_pressure_level_db,
)
from .low_frequency import (
    COMPACT_KA,
    CompactBody,
    LowFrequencyPower,
    compact_body,
    dipole_power,
    low_frequency_power,
    monopole_power,
)
from .outgoing import OutgoingField, OutgoingWavePower, outgoing_amplitudes
from .power import closed_surface_power, prescribed_velocity_power, wet_surface_power
from .vtu import write_vtu

__all__ = [
    "SurfaceAcceleration",
    "AIR_PRESSURE_REFERENCE",
    "COMPACT_KA",
    "CompactBody",
    "LowFrequencyPower",
    "OutgoingField",
    "OutgoingWavePower",
    "WATER_PRESSURE_REFERENCE",
    "closed_surface_power",
    "compact_body",
    "dipole_power",
    "far_field_pattern",
    "kirchhoff_pressure",
    "locate_points",
    "low_frequency_power",
    "monopole_power",
    "outgoing_amplitudes",
    "prescribed_velocity_power",
    "pressure_at",
    "sound_pressure_level_db",
    "wet_surface_power",
    "write_vtu",
]
