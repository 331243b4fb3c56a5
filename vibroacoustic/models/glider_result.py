"""The glider sweep's result: responses per isolation configuration, levels, insertion loss,
and the labelled dataset (``xarray.Dataset``) the studies write as ``results.nc``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..conventions import acceleration_level_db, insertion_loss_db, sound_power_level_db
from .isolation import REFERENCE_CONFIGURATION

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["GliderSweepResult", "glider_dataset"]


@dataclass(frozen=True)
class GliderSweepResult:
    """What :meth:`vibroacoustic.models.glider.GliderSweep.run` returns.

    Attributes
    ----------
    medium : str
    freq_hz : ndarray, shape (n,)
    accel : dict of str to ndarray (n,)
        Area-averaged ``|a|`` on ``wing_front`` per configuration, m/s^2.
    accel_vector : dict of str to ndarray (n, 3), complex
        Area-averaged complex acceleration vector on ``wing_front``, m/s^2.
    power : dict of str to ndarray (n,)
        Radiated sound power through the wet surface, W (empty in vacuo).
    metadata : dict
    """

    medium: str
    freq_hz: np.ndarray
    accel: Mapping[str, np.ndarray]
    accel_vector: Mapping[str, np.ndarray]
    power: Mapping[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def configurations(self) -> tuple[str, ...]:
        return tuple(self.accel)

    def _check(self, configuration: str) -> None:
        if configuration not in self.accel:
            raise ValueError(f"configuration={configuration!r} is not in this result: it has "
                             f"{list(self.accel)}")

    def acceleration_level_db(self, configuration: str) -> np.ndarray:
        """``20 lg(a / 1e-6 m/s^2)`` of the area-averaged ``|a|``, dB."""
        self._check(configuration)
        return np.asarray(acceleration_level_db(self.accel[configuration]))

    def sound_power_level_db(self, configuration: str) -> np.ndarray:
        """``10 lg(W / 1e-12 W)``, dB (``nan`` where ``W <= 0``)."""
        self._check(configuration)
        if configuration not in self.power:
            raise ValueError(f"no sound power in medium={self.medium!r} (in vacuo nothing "
                             "radiates)")
        w = np.asarray(self.power[configuration], float)
        return np.where(w > 0, sound_power_level_db(np.where(w > 0, w, 1.0)), np.nan)

    def insertion_loss_db(self, configuration: str,
                          reference: str = REFERENCE_CONFIGURATION) -> np.ndarray:
        """Eq. (24) on the wing acceleration: ``20 lg(a / a_ref)``, dB (negative: the
        isolation helps)."""
        self._check(configuration)
        self._check(reference)
        return np.asarray(insertion_loss_db(self.accel[configuration], self.accel[reference]))

    def power_insertion_loss_db(self, configuration: str,
                                reference: str = REFERENCE_CONFIGURATION) -> np.ndarray:
        """Insertion loss on the radiated power, ``10 lg(W / W_ref)`` (= ``20 lg`` of the
        amplitude ``sqrt W``, i.e. the difference of sound power levels), dB."""
        self._check(configuration)
        self._check(reference)
        if not self.power:
            raise ValueError(f"no sound power in medium={self.medium!r}")
        return np.asarray(insertion_loss_db(np.sqrt(np.abs(self.power[configuration])),
                                            np.sqrt(np.abs(self.power[reference]))))

    def to_dataset(self) -> xr.Dataset:
        """This result as an ``xarray.Dataset`` (see :func:`glider_dataset`)."""
        return glider_dataset({self.medium: self})


def glider_dataset(results: Mapping[str, GliderSweepResult]) -> xr.Dataset:
    """Glider results of one or more media as one ``xarray.Dataset``.

    Coordinates ``medium``, ``configuration``, ``freq_hz`` (Hz) and ``axis`` (``x, y, z``);
    variables ``wing_accel`` (m/s^2, area average of ``|a|`` on the wing front),
    ``wing_accel_vector`` (complex, m/s^2), ``wing_accel_level_db`` (dB re 1e-6 m/s^2),
    ``insertion_loss_db`` (Eq. 24 against ``none``, dB), and, where a medium radiates,
    ``sound_power_w`` (W) and ``sound_power_level_db`` (dB re 1e-12 W); ``nan`` where a
    medium was not swept or has no such quantity; and ``resolved_frequency_hz`` per medium
    (Hz, ``nan`` in vacuo), above which a fluid's values are not to be trusted. All media
    must share one frequency grid.
    """
    import xarray as xr

    from ..dataset import ACCELERATION_REFERENCE_TEXT, SOUND_POWER_REFERENCE_TEXT

    if not results:
        raise ValueError("results={} is not allowed: give at least one medium's result")
    media = list(results)
    first = results[media[0]]
    freq = np.asarray(first.freq_hz, dtype=float)
    configurations = list(first.configurations)
    for medium, r in results.items():
        if not np.array_equal(np.asarray(r.freq_hz, dtype=float), freq):
            raise ValueError(f"medium {medium!r} has {len(r.freq_hz)} frequencies, "
                             f"{media[0]!r} {freq.size}: the dataset needs one grid")
        if list(r.configurations) != configurations:
            raise ValueError(f"medium {medium!r} has configurations {list(r.configurations)}, "
                             f"{media[0]!r} {configurations}: they must match")
    shape = (len(media), len(configurations), freq.size)
    accel = np.full(shape, np.nan)
    vector = np.full(shape + (3,), np.nan, dtype=complex)
    level = np.full(shape, np.nan)
    loss = np.full(shape, np.nan)
    power = np.full(shape, np.nan)
    power_level = np.full(shape, np.nan)
    has_reference = REFERENCE_CONFIGURATION in configurations
    resolved = np.full(len(media), np.nan)
    for i, medium in enumerate(media):
        r = results[medium]
        limit = r.metadata.get("resolved_frequency_hz")
        resolved[i] = np.nan if limit is None else float(limit)
        for j, c in enumerate(configurations):
            accel[i, j] = r.accel[c]
            vector[i, j] = r.accel_vector[c]
            level[i, j] = r.acceleration_level_db(c)
            if has_reference:
                loss[i, j] = r.insertion_loss_db(c)
            if c in r.power:
                power[i, j] = r.power[c]
                power_level[i, j] = r.sound_power_level_db(c)
    dims = ("medium", "configuration", "freq_hz")
    data = {
        "wing_accel": (dims, accel, {"units": "m/s^2", "long_name": "area average of |a| "
                                     "on the wing front (amplitude)"}),
        "wing_accel_vector": (dims + ("axis",), vector, {
            "units": "m/s^2", "long_name": "area average of the complex acceleration vector "
                                          "on the wing front (amplitude)"}),
        "wing_accel_level_db": (dims, level, {
            "units": "dB", "reference": ACCELERATION_REFERENCE_TEXT,
            "long_name": "wing acceleration level 20 lg(a / a_ref)"}),
        "insertion_loss_db": (dims, loss, {
            "units": "dB", "reference": f"configuration {REFERENCE_CONFIGURATION!r}",
            "long_name": "insertion loss 20 lg(a / a_none) of the wing acceleration, Eq. (24); "
                         "negative: the isolation helps"}),
    }
    if any(r.power for r in results.values()):
        data["sound_power_w"] = (dims, power, {
            "units": "W", "long_name": "radiated sound power 1/2 Re int p conj(v_n) dS over "
                                       "the wet surface (nan in vacuo)"})
        data["sound_power_level_db"] = (dims, power_level, {
            "units": "dB", "reference": SOUND_POWER_REFERENCE_TEXT,
            "long_name": "sound power level 10 lg(W / W_ref)"})
    data["resolved_frequency_hz"] = (("medium",), resolved, {
        "units": "Hz", "long_name": "highest frequency the fluid mesh resolves (90 % of the "
                                    "fluid element edges give >= 3 quadratic elements per "
                                    "wavelength); nan: no fluid, nothing to resolve"})
    coords = {"medium": media, "configuration": configurations,
              "freq_hz": ("freq_hz", freq, {"units": "Hz", "long_name": "frequency"}),
              "axis": ["x", "y", "z"]}
    return xr.Dataset(data, coords=coords, attrs=_validity(results))


def _validity(results: Mapping[str, GliderSweepResult]) -> dict[str, str]:
    """What the numbers hold for, from the sweeps' own metadata: the drive, the damping
    (the materials' loss factors) and the mesh of each medium."""
    attrs: dict[str, str] = {}
    parameters = [r.metadata.get("parameters", {}) for r in results.values()]
    forces = {str(p.get("force_n")) for p in parameters if "force_n" in p}
    if len(forces) == 1:
        surface = parameters[0].get("load_surface", "")
        attrs["drive"] = f"harmonic force {forces.pop()} N on {surface!r}"
    losses = {(c, v, m.get("loss_factor", 0.0)) for p in parameters
              for c, mats in p.get("materials", {}).items() for v, m in mats.items()}
    if losses:
        damped = sorted({f"{v} {eta:g}" for _, v, eta in losses if eta > 0})
        attrs["damping"] = ("undamped (every loss factor 0)" if not damped
                            else "structural loss factors: " + ", ".join(damped))
    meshes = {m: r.metadata["mesh"]["file"] for m, r in results.items()
              if "file" in r.metadata.get("mesh", {})}
    if meshes:
        attrs["mesh"] = "; ".join(f"{m}: {f}" for m, f in meshes.items())
    return attrs
