"""The glider sweep's result: responses per isolation configuration, levels, insertion loss,
and the labelled dataset (``xarray.Dataset``) the studies write as ``results.nc``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from geometry import names

from ..bands import (
    ThirdOctaveBands,
    band_acceleration_level_db,
    band_average,
    band_sound_power_level_db,
    third_octave_bands,
)
from ..conventions import acceleration_level_db, insertion_loss_db, sound_power_level_db
from ..post.acceleration import SURFACE_AVERAGES
from .drives import DEFAULT_DRIVES, DRIVES, check_drives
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
    accel : dict of str to ndarray (n, k)
        Surface average of ``|a|`` on ``wing_front`` per configuration and drive (the RMS
        or the mean magnitude: ``metadata["parameters"]["surface_average"]``), m/s^2.
    accel_vector : dict of str to ndarray (n, k, 3), complex
        Area-averaged complex acceleration vector on ``wing_front``, m/s^2.
    power : dict of str to ndarray (n, k)
        Radiated sound power through the wet surface, W (empty in vacuo).
    metadata : dict
    drives : tuple of str
        The drives (:data:`vibroacoustic.models.drives.DRIVES`), in the order of the
        arrays' second dimension.

    The methods take ``drive=`` (default the first drive) and return ``(n,)`` arrays.

    Raises
    ------
    ValueError
        If an array's shape is not the one above.
    """

    medium: str
    freq_hz: np.ndarray
    accel: Mapping[str, np.ndarray]
    accel_vector: Mapping[str, np.ndarray]
    power: Mapping[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)
    drives: tuple[str, ...] = DEFAULT_DRIVES

    def __post_init__(self) -> None:
        object.__setattr__(self, "drives", check_drives(self.drives))
        n, k = np.shape(self.freq_hz)[0], len(self.drives)
        for name, values, shape in (("accel", self.accel, (n, k)),
                                    ("accel_vector", self.accel_vector, (n, k, 3)),
                                    ("power", self.power, (n, k))):
            for c, v in values.items():
                if np.shape(v) != shape:
                    raise ValueError(f"{name}[{c!r}] has shape {np.shape(v)}: must be {shape} "
                                     f"({n} frequencies, drives {list(self.drives)})")

    @property
    def configurations(self) -> tuple[str, ...]:
        return tuple(self.accel)

    @property
    def surface_average(self) -> str | None:
        """``rms`` or ``mean_abs``: which surface average :attr:`accel` holds (``None`` if
        the metadata does not say)."""
        return self.metadata.get("parameters", {}).get("surface_average")

    def _check(self, configuration: str) -> None:
        if configuration not in self.accel:
            raise ValueError(f"configuration={configuration!r} is not in this result: it has "
                             f"{list(self.accel)}")

    def drive_index(self, drive: str | None = None) -> int:
        """Position of ``drive`` (default the first) in :attr:`drives`."""
        if drive is None:
            return 0
        if drive not in self.drives:
            raise ValueError(f"drive={drive!r} is not in this result: it has "
                             f"{list(self.drives)}")
        return self.drives.index(drive)

    def acceleration(self, configuration: str, drive: str | None = None) -> np.ndarray:
        """The wing's ``accel`` of one configuration and drive, m/s^2, ``(n,)``."""
        self._check(configuration)
        return np.asarray(self.accel[configuration])[:, self.drive_index(drive)]

    def sound_power_w(self, configuration: str, drive: str | None = None) -> np.ndarray:
        """The radiated power of one configuration and drive, W, ``(n,)``."""
        self._check(configuration)
        if configuration not in self.power:
            raise ValueError(f"no sound power in medium={self.medium!r} (in vacuo nothing "
                             "radiates)")
        return np.asarray(self.power[configuration], float)[:, self.drive_index(drive)]

    def acceleration_level_db(self, configuration: str, drive: str | None = None
                              ) -> np.ndarray:
        """``20 lg(a / 1e-6 m/s^2)`` of the wing's ``accel``, dB."""
        return np.asarray(acceleration_level_db(self.acceleration(configuration, drive)))

    def sound_power_level_db(self, configuration: str, drive: str | None = None
                             ) -> np.ndarray:
        """``10 lg(W / 1e-12 W)``, dB (``nan`` where ``W <= 0``)."""
        w = self.sound_power_w(configuration, drive)
        return np.where(w > 0, sound_power_level_db(np.where(w > 0, w, 1.0)), np.nan)

    def insertion_loss_db(self, configuration: str,
                          reference: str = REFERENCE_CONFIGURATION,
                          drive: str | None = None) -> np.ndarray:
        """Eq. (24) on the wing acceleration: ``20 lg(a / a_ref)``, dB (negative: the
        isolation helps)."""
        return np.asarray(insertion_loss_db(self.acceleration(configuration, drive),
                                            self.acceleration(reference, drive)))

    def power_insertion_loss_db(self, configuration: str,
                                reference: str = REFERENCE_CONFIGURATION,
                                drive: str | None = None) -> np.ndarray:
        """Insertion loss on the radiated power, ``10 lg(W / W_ref)`` (= ``20 lg`` of the
        amplitude ``sqrt W``, i.e. the difference of sound power levels), dB."""
        self._check(configuration)
        self._check(reference)
        if not self.power:
            raise ValueError(f"no sound power in medium={self.medium!r}")
        return np.asarray(insertion_loss_db(
            np.sqrt(np.abs(self.sound_power_w(configuration, drive))),
            np.sqrt(np.abs(self.sound_power_w(reference, drive)))))

    def to_dataset(self) -> xr.Dataset:
        """This result as an ``xarray.Dataset`` (see :func:`glider_dataset`)."""
        return glider_dataset({self.medium: self})


def _filled_bands(freq: np.ndarray) -> tuple[ThirdOctaveBands, np.ndarray]:
    """The 1/3-octave bands whose centres lie in the swept range, and which of them lie
    fully inside it (``lower >= f_min`` and ``upper <= f_max``)."""
    bands = third_octave_bands(float(freq.min()), float(freq.max()))
    inside = (bands.lower >= freq.min()) & (bands.upper <= freq.max())
    return bands, inside


def _band_mean(freq: np.ndarray, values: np.ndarray, bands: ThirdOctaveBands,
               inside: np.ndarray) -> np.ndarray:
    """Band means along the last axis; ``nan`` for a band not fully inside the sweep."""
    mean = band_average(freq, values, bands.lower, bands.upper, axis=-1)
    return np.where(inside, mean, np.nan)


def glider_dataset(results: Mapping[str, GliderSweepResult]) -> xr.Dataset:
    """Glider results of one or more media as one ``xarray.Dataset``.

    Dimensions ``medium``, ``configuration``, ``drive`` (the drive names), ``freq_hz``
    (Hz), ``axis`` (``x, y, z``) and ``band_hz`` (nominal 1/3-octave centres, Hz, with
    coordinates ``band_lower_hz`` and ``band_upper_hz``). Variables on ``(medium,
    configuration, drive, freq_hz)``: ``wing_accel`` (m/s^2, the sweep's surface average
    of ``|a|`` on the wing front, attrs say which), ``wing_accel_vector`` (complex,
    m/s^2, with ``axis``), ``wing_accel_level_db`` (dB re 1e-6 m/s^2),
    ``insertion_loss_db`` (Eq. 24 against ``none``, dB), and, where a medium radiates,
    ``sound_power_w`` (W) and ``sound_power_level_db`` (dB re 1e-12 W); on ``(medium,
    configuration, drive, band_hz)``: ``band_wing_accel_level_db`` (from the band mean of
    ``|a|^2``), ``band_insertion_loss_db`` (difference of band levels against ``none``),
    and with a fluid ``band_sound_power_level_db`` (from the band mean of ``W``) and
    ``band_power_insertion_loss_db`` (:mod:`vibroacoustic.bands`: the level of the
    response to a unit harmonic load at every frequency of the band). Only bands lying
    fully inside the swept range are filled; ``nan`` where a medium was not swept or has no
    such quantity; ``resolved_frequency_hz`` per medium (Hz, ``nan`` in vacuo), above
    which a fluid's values are not to be trusted, and ``valid_up_to_hz`` per medium (Hz),
    up to which every element of the mesh resolves its waves (structure and fluid). All
    media must share one frequency grid, one set of configurations and one set of drives.
    """
    import xarray as xr

    from ..dataset import ACCELERATION_REFERENCE_TEXT, SOUND_POWER_REFERENCE_TEXT

    if not results:
        raise ValueError("results={} is not allowed: give at least one medium's result")
    media = list(results)
    first = results[media[0]]
    freq = np.asarray(first.freq_hz, dtype=float)
    configurations = list(first.configurations)
    drives = list(first.drives)
    for medium, r in results.items():
        if not np.array_equal(np.asarray(r.freq_hz, dtype=float), freq):
            raise ValueError(f"medium {medium!r} has {len(r.freq_hz)} frequencies, "
                             f"{media[0]!r} {freq.size}: the dataset needs one grid")
        if list(r.configurations) != configurations:
            raise ValueError(f"medium {medium!r} has configurations {list(r.configurations)}, "
                             f"{media[0]!r} {configurations}: they must match")
        if list(r.drives) != drives:
            raise ValueError(f"medium {medium!r} has drives {list(r.drives)}, "
                             f"{media[0]!r} {drives}: they must match")
    bands, inside = _filled_bands(freq)
    shape = (len(media), len(configurations), len(drives))
    accel = np.full(shape + (freq.size,), np.nan)
    vector = np.full(shape + (freq.size, 3), np.nan, dtype=complex)
    power = np.full(shape + (freq.size,), np.nan)
    for i, medium in enumerate(media):
        r = results[medium]
        for j, c in enumerate(configurations):
            accel[i, j] = np.asarray(r.accel[c], float).T
            vector[i, j] = np.moveaxis(np.asarray(r.accel_vector[c]), 1, 0)
            if c in r.power:
                power[i, j] = np.asarray(r.power[c], float).T
    level = acceleration_level_db(accel)
    band_level = band_acceleration_level_db(_band_mean(freq, accel ** 2, bands, inside))
    with np.errstate(invalid="ignore"):
        positive = np.where(power > 0, power, np.nan)
    power_level = sound_power_level_db(positive)
    band_power_level = band_sound_power_level_db(_band_mean(freq, power, bands, inside))
    loss = np.full(accel.shape, np.nan)
    band_loss = np.full(band_level.shape, np.nan)
    band_power_loss = np.full(band_level.shape, np.nan)
    if REFERENCE_CONFIGURATION in configurations:
        ref = configurations.index(REFERENCE_CONFIGURATION)
        loss = np.asarray(insertion_loss_db(accel, accel[:, ref:ref + 1]))
        band_loss = band_level - band_level[:, ref:ref + 1]
        band_power_loss = band_power_level - band_power_level[:, ref:ref + 1]
    average = {r.surface_average for r in results.values()}
    average_text = (SURFACE_AVERAGES.get(next(iter(average)) or "", "surface average")
                    if len(average) == 1 else "surface average (differs between media)")
    dims = ("medium", "configuration", "drive", "freq_hz")
    band_dims = ("medium", "configuration", "drive", "band_hz")
    band_note = ("per 1/3-octave band (IEC 61260-1), the band average of the response to "
                 "a unit harmonic load at every frequency of the band; nan for a band not "
                 "lying fully inside the swept range")
    data = {
        "wing_accel": (dims, accel, {
            "units": "m/s^2", "surface": names.WING_FRONT,
            "surface_average": ", ".join(sorted(str(a) for a in average)),
            "long_name": f"{average_text} on the wing front (amplitude)"}),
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
        "band_wing_accel_level_db": (band_dims, band_level, {
            "units": "dB", "reference": ACCELERATION_REFERENCE_TEXT,
            "long_name": "band wing acceleration level 10 lg(<a^2> / a_ref^2), <.> the band "
                         "mean of the narrowband a^2 " + band_note}),
        "band_insertion_loss_db": (band_dims, band_loss, {
            "units": "dB", "reference": f"configuration {REFERENCE_CONFIGURATION!r}",
            "long_name": "band insertion loss: band wing acceleration level minus that of "
                         f"{REFERENCE_CONFIGURATION!r}; negative: the isolation helps"}),
    }
    if any(r.power for r in results.values()):
        data["sound_power_w"] = (dims, power, {
            "units": "W", "long_name": "radiated sound power, by the metadata's power_method "
                                       "(outgoing-wave power on the fluid/PML interface, or "
                                       "1/2 Re int p conj(v_n) dS over the wet surface); nan "
                                       "in vacuo"})
        data["sound_power_level_db"] = (dims, power_level, {
            "units": "dB", "reference": SOUND_POWER_REFERENCE_TEXT,
            "long_name": "sound power level 10 lg(W / W_ref) (nan where W <= 0)"})
        data["band_sound_power_level_db"] = (band_dims, band_power_level, {
            "units": "dB", "reference": SOUND_POWER_REFERENCE_TEXT,
            "long_name": "band sound power level 10 lg(<W> / W_ref), <W> the band mean of "
                         "the narrowband power " + band_note})
        data["band_power_insertion_loss_db"] = (band_dims, band_power_loss, {
            "units": "dB", "reference": f"configuration {REFERENCE_CONFIGURATION!r}",
            "long_name": "band power insertion loss: band sound power level minus that of "
                         f"{REFERENCE_CONFIGURATION!r}; negative: the isolation helps"})
    resolved = np.array([np.nan if (f := results[m].metadata.get("resolved_frequency_hz"))
                         is None else float(f) for m in media])
    data["resolved_frequency_hz"] = (("medium",), resolved, {
        "units": "Hz", "long_name": "highest frequency the fluid mesh resolves (every fluid "
                                    "and PML element has >= 3 quadratic elements per "
                                    "wavelength on its longest edge); nan: no fluid"})
    valid = np.array([np.nan if (f := results[m].metadata.get("valid_up_to_hz")) is None
                      else float(f) for m in media])
    data["valid_up_to_hz"] = (("medium",), valid, {
        "units": "Hz", "long_name": "highest frequency up to which every element resolves "
                                    "its waves (shear in every solid, bending in the thin "
                                    "walls, the fluid: >= 3 quadratic elements per "
                                    "wavelength on its longest edge); nan: not recorded"})
    coords = {"medium": media, "configuration": configurations, "drive": drives,
              "freq_hz": ("freq_hz", freq, {"units": "Hz", "long_name": "frequency"}),
              "axis": ["x", "y", "z"],
              "band_hz": ("band_hz", bands.nominal, {
                  "units": "Hz", "long_name": "nominal 1/3-octave band centre (IEC 61260-1, "
                                              "base 10)"}),
              "band_centre_hz": ("band_hz", bands.centre, {
                  "units": "Hz", "long_name": "exact band centre 1000 * 10^(n/10)"}),
              "band_lower_hz": ("band_hz", bands.lower, {
                  "units": "Hz", "long_name": "lower band edge"}),
              "band_upper_hz": ("band_hz", bands.upper, {
                  "units": "Hz", "long_name": "upper band edge"})}
    attrs = _validity(results)
    attrs["bands"] = ("1/3-octave bands (IEC 61260-1, base 10) whose centres lie in "
                      f"{freq.min():g}-{freq.max():g} Hz; filled where the band lies fully "
                      "inside the swept range, nan otherwise")
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _validity(results: Mapping[str, GliderSweepResult]) -> dict[str, str]:
    """What the numbers hold for, from the sweeps' own metadata: the load of each drive,
    the surface average, the damping (the materials' loss factors and viscoelastic laws)
    and the mesh of each medium."""
    attrs: dict[str, str] = {}
    parameters = [r.metadata.get("parameters", {}) for r in results.values()]
    first = next(iter(results.values()))
    surface = parameters[0].get("load_surface", names.DRIVE)
    attrs["drive"] = "; ".join(f"{d}: harmonic {DRIVES[d].describe()} on {surface!r}"
                               for d in first.drives)
    averages = {r.surface_average for r in results.values()} - {None}
    if len(averages) == 1:
        attrs["surface_average"] = str(averages.pop())
    materials = [(v, m) for p in parameters for mats in p.get("materials", {}).values()
                 for v, m in mats.items()]
    if materials:
        damped = sorted({_damping_text(v, m) for v, m in materials} - {""})
        attrs["damping"] = ("undamped (every loss factor 0, no viscoelastic model)"
                            if not damped else "; ".join(damped))
    split = {m: r.metadata["bands"] for m, r in results.items() if r.metadata.get("bands")}
    if split:
        attrs["fluid_models"] = "; ".join(
            f"{m}: " + ", ".join(_band_text(b) for b in bands) for m, bands in split.items())
    meshes = {m: r.metadata["mesh"]["file"] for m, r in results.items()
              if "file" in r.metadata.get("mesh", {})}
    if meshes:
        attrs["mesh"] = "; ".join(f"{m}: {f}" for m, f in meshes.items())
    return attrs


def _band_text(band: Mapping[str, Any]) -> str:
    """One band of a split sweep (:mod:`vibroacoustic.models.band_split`) in words."""
    shape = (band.get("fluid_domain") or {}).get("shape", "?")
    top = band.get("to_hz")
    limit = band.get("resolved_frequency_hz")
    if limit is not None and (top is None or limit < top):
        top = limit
    upper = "" if top is None else f"{float(top):.0f}"
    return (f"{shape} {float(band['from_hz']):.0f}-{upper} Hz "
            f"({band.get('power_method', '?')} power)")


def _damping_text(volume: str, material: Mapping[str, Any]) -> str:
    """The damping of one part's material (its metadata: ``asdict`` of a
    :class:`~vibroacoustic.materials.SolidMaterial`) in words; ``""`` if undamped."""
    eta = float(material.get("loss_factor", 0.0) or 0.0)
    law = material.get("viscoelastic")
    parts = []
    if law:
        parts.append("fractional Zener modulus E0 (1 + b (i omega tau)^alpha) / "
                     "(1 + (i omega tau)^alpha) with b = {:g}, tau = {:g} s, alpha = {:g}"
                     .format(law.get("high_frequency_ratio"), law.get("relaxation_time_s"),
                             law.get("order")))
    if eta > 0:
        parts.append(f"loss factor {eta:g}")
    if not parts:
        return ""
    return f"{volume} ({material.get('name', '?')}): " + " and ".join(parts)
