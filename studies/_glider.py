"""Shared pieces of the glider studies (Figs. 15-17 and air vs water, Sec. 4.3-4.4).

Each study runs :class:`vibroacoustic.models.glider.GliderSweep` for the media it needs
(three isolation configurations each, one assembly per medium) and turns the results into
panels whose columns are named ``<configuration>_<medium>``, e.g. ``two_stage_water``;
the lumped model's curves (:mod:`vibroacoustic.lumped.glider`) are ``<configuration>_lumped``.

Resolution of the fluid: a medium's curves are ``nan`` above the sweep's
:attr:`~vibroacoustic.models.glider.GliderSweep.resolved_frequency_hz` (488 Hz for air and
2.15 kHz for water on the coarse mesh), and the metadata says where each medium
was cut (``resolved_frequency_hz``). Power levels are also ``nan`` where the computed
power is not positive (the near-field error of a coarse mesh at low ``ka``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias, cast

import numpy as np

from geometry.sizing import MeshSizing, fluid_element_size, sizing_preset
from vibroacoustic.conventions import acceleration_level_db, insertion_loss_db
from vibroacoustic.models.glider import GliderSweep, GliderSweepResult
from vibroacoustic.models.glider_result import glider_dataset
from vibroacoustic.models.isolation import CONFIGURATIONS, REFERENCE_CONFIGURATION
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.results import Panel, StudyResult

from vibroacoustic.lumped.glider import LumpedGlider, lumped_glider

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "FREQ_HZ",
    "SNAPSHOTS_HZ",
    "CONFIGURATIONS",
    "ISOLATED",
    "glider_study",
    "medium_sizing",
    "run_media",
    "acceleration_panel",
    "power_panel",
    "insertion_loss_panel",
    "lumped_acceleration_curves",
    "lumped_insertion_loss_curves",
    "metadata",
]

logger = logging.getLogger(__name__)

#: 10 Hz, then 50-2000 Hz in 50 Hz steps (41 frequencies): the paper's band. The coarse
#: mesh resolves the water's wavelength over the whole band and air's up to 488 Hz
#: (geometry.sizing presets); ``--mesh reference`` is sized for 2 kHz.
FREQ_HZ = np.concatenate([[10.0], np.arange(50.0, 2000.0 + 1e-9, 50.0)])

#: Field snapshots (VTU) the studies write by default, Hz (the nearest sweep frequency).
SNAPSHOTS_HZ = (500.0, 1000.0, 2000.0)

#: The isolated configurations (all but the reference).
ISOLATED = tuple(c for c in CONFIGURATIONS if c != REFERENCE_CONFIGURATION)


def glider_study(name: str, media: Sequence[str],
                 panels: Callable[[GliderData, LumpedGlider | None], Sequence[Panel]],
                 *, lumped: bool = False) -> Callable[..., StudyResult]:
    """The ``run`` function of a glider study: sweep ``media``, then build its panels.

    Parameters
    ----------
    name : str
        The study's name (:attr:`StudyResult.name`).
    media : sequence of str
        Media swept (:func:`run_media`).
    panels : callable
        ``panels(dataset, lumped)`` -> the study's panels, from the glider dataset of the
        sweeps (:func:`vibroacoustic.models.glider_result.glider_dataset`: coordinates
        ``medium``, ``configuration``, ``freq_hz``) and the lumped model (``None`` unless
        ``lumped``).
    lumped : bool, optional
        Build the lumped 3-DOF model of the same parts
        (:func:`vibroacoustic.lumped.glider.lumped_glider`) for the panels and the metadata.
    """
    media = tuple(media)

    def run(mesh: str = "coarse", freq_hz: Sequence[float] = FREQ_HZ,
            fields_dir: str | Path | None = None,
            snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
            sweep_options: Mapping[str, Any] | None = None) -> StudyResult:
        results = run_media(media, mesh, freq_hz, fields_dir=fields_dir,
                            snapshots_hz=snapshots_hz, sweep_options=sweep_options)
        model = lumped_glider() if lumped else None
        # The panels (CSV, PNG) are read from the same dataset that results.nc holds.
        dataset = glider_dataset(results)
        return StudyResult(name, tuple(panels(dataset, model)),
                           metadata(results, mesh, model, fields_dir), dataset=dataset)

    run.__doc__ = f"""Sweep the glider in {' and '.join(media)} and return the panels of {name}.

    Parameters
    ----------
    mesh : str
        Mesh preset (``coarse``, ``reference``, ``fine``).
    freq_hz : sequence of float
        Frequencies, Hz.
    fields_dir : path-like, optional
        Folder for VTU field snapshots (none written if ``None``).
    snapshots_hz : sequence of float
        Snapshot frequencies, Hz (the nearest sweep frequency is used).
    sweep_options : mapping, optional
        Passed to :meth:`vibroacoustic.models.glider.GliderSweep.run` (``checkpoint_dir``,
        ``scheduler``, ``n_workers``, ``method``, ``tol``).
    """
    return run


def medium_sizing(medium: str, mesh: str) -> MeshSizing:
    """The mesh sizing of a medium's sweep: the preset, except that air is never meshed
    finer than water.

    The presets size the fluid from the medium's own wavelength, ``c / (f_max n_f)``:
    on ``reference`` that is 3.4 cm in air against 15 cm in water, an air model some 85
    times larger than the water one (far beyond 2 cores). Air's fluid elements are
    therefore made as large as water's (``n_f`` scaled by ``c_air / c_water``), and the
    air curves stop at the mesh's resolved frequency (809 Hz on ``reference``, where the
    fluid is refined towards the glider). On ``coarse`` both media already hit
    ``fluid_max_size`` (0.14 m): nothing changes.
    """
    sizing = sizing_preset(mesh)
    if medium == "air" and fluid_element_size(AIR, sizing) < fluid_element_size(WATER, sizing):
        ratio = AIR.sound_speed / WATER.sound_speed
        sizing = sizing.with_(
            fluid_elements_per_wavelength=sizing.fluid_elements_per_wavelength * ratio)
    return sizing


def run_media(media: Sequence[str], mesh: str, freq_hz: Sequence[float], *,
              fields_dir: str | Path | None = None,
              snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
              sweep_options: Mapping[str, Any] | None = None) -> dict[str, GliderSweepResult]:
    """One sweep per medium, all three configurations each.

    A fluid is swept only at the frequencies its mesh resolves
    (:attr:`~vibroacoustic.models.glider.GliderSweep.resolved_frequency_hz`); its result
    is ``nan`` above them, and snapshots above them are not written.

    Parameters
    ----------
    media : sequence of str
        Media of :data:`vibroacoustic.materials.MEDIA`.
    mesh : str
        Mesh preset (the sizing per medium is :func:`medium_sizing`).
    freq_hz : sequence of float
        Frequencies, Hz.
    fields_dir : path-like, optional
        Write VTU snapshots at ``snapshots_hz`` there (none if ``None``).
    snapshots_hz : sequence of float, optional
        Snapshot frequencies, Hz.
    sweep_options : mapping, optional
        Keyword arguments of :meth:`~vibroacoustic.models.glider.GliderSweep.run`
        (``checkpoint_dir``, ``scheduler``, ``n_workers``, ``method``, ``tol``).
    """
    freq = np.asarray(freq_hz, dtype=float)
    options = dict(sweep_options or {})
    reserved = sorted(set(options) & {"frequencies_hz", "configurations", "snapshots_hz",
                                      "snapshot_dir", "progress"})
    if reserved:
        raise ValueError(f"sweep_options {reserved} are not allowed: the study sets them")
    out = {}
    for medium in media:
        logger.info("glider sweep: %s, %s mesh, %d frequencies", medium, mesh, freq.size)
        sweep = GliderSweep(CONFIGURATIONS, medium=medium, sizing=medium_sizing(medium, mesh))
        limit = sweep.resolved_frequency_hz
        keep = np.ones(freq.size, bool) if limit is None else freq <= limit
        if not keep.all():
            logger.info("%s: %d of %d frequencies above the resolved %.0f Hz are not swept",
                        medium, int((~keep).sum()), freq.size, limit)
        if not keep.any():
            raise ValueError(f"freq_hz from {freq.min():g} Hz is not allowed for {medium} on "
                             f"the {mesh} mesh: it resolves {medium} only up to {limit:.0f} Hz")
        snaps = None
        if fields_dir is not None:
            snaps = [f for f in snapshots_hz if limit is None or f <= limit] or None
        result = sweep.run(freq[keep], snapshots_hz=snaps,
                           snapshot_dir=None if snaps is None else fields_dir, **options)
        out[medium] = result if keep.all() else _padded(result, freq, keep)
        del sweep  # its matrices, before the next medium's are assembled
    return out


def _padded(result: GliderSweepResult, freq: np.ndarray, keep: np.ndarray
            ) -> GliderSweepResult:
    """``result`` (swept at ``freq[keep]``) on the whole grid ``freq``, ``nan`` elsewhere."""
    def spread(values: np.ndarray) -> np.ndarray:
        full = np.full((freq.size,) + values.shape[1:], np.nan, dtype=values.dtype)
        full[keep] = values
        return full

    metadata = dict(result.metadata)
    metadata["frequencies_swept_hz"] = metadata.pop("frequencies_hz")
    metadata["frequencies_hz"] = freq.tolist()
    return GliderSweepResult(result.medium, freq,
                             {c: spread(v) for c, v in result.accel.items()},
                             {c: spread(v) for c, v in result.accel_vector.items()},
                             {c: spread(v) for c, v in result.power.items()}, metadata)


#: An ``xarray.Dataset`` of :func:`vibroacoustic.models.glider_result.glider_dataset`.
GliderData: TypeAlias = "xr.Dataset"


def _dataset(results: GliderData | Mapping[str, GliderSweepResult]) -> GliderData:
    """The glider dataset itself, or the dataset of a dict of results per medium (an
    ``xarray.Dataset`` is a mapping too: tell them apart by the results' type)."""
    if isinstance(results, Mapping) and all(isinstance(r, GliderSweepResult)
                                            for r in results.values()):
        return glider_dataset(cast("Mapping[str, GliderSweepResult]", results))
    return cast("xr.Dataset", results)


def _curves(ds: GliderData, variable: str, configurations: Sequence[str]
            ) -> dict[str, np.ndarray]:
    """``<configuration>_<medium>`` columns of one variable of the dataset, ``nan`` above
    the frequency each medium's mesh resolves."""
    freq = ds["freq_hz"].values
    curves = {}
    for medium in ds["medium"].values.tolist():
        limit = float(ds["resolved_frequency_hz"].sel(medium=medium))
        keep = np.ones(freq.size, bool) if np.isnan(limit) else freq <= limit
        for c in configurations:
            values = ds[variable].sel(medium=medium, configuration=c).values
            curves[f"{c}_{medium}"] = np.where(keep, values, np.nan)
    return curves


def _cut_note(ds: GliderData) -> str:
    freq = ds["freq_hz"].values
    cut = [f"{m} > {float(limit):.0f} Hz" for m, limit in
           zip(ds["medium"].values.tolist(), ds["resolved_frequency_hz"].values)
           if np.isfinite(limit) and limit < freq.max()]
    return f" (not resolved, blank: {', '.join(cut)})" if cut else ""


def acceleration_panel(name: str, title: str,
                       results: GliderData | Mapping[str, GliderSweepResult],
                       configurations: Sequence[str] = CONFIGURATIONS,
                       extra: dict[str, np.ndarray] | None = None) -> Panel:
    """Wing acceleration level (dB re 1e-6 m/s^2) per configuration and medium of the
    glider dataset (or of results per medium), plus ``extra`` curves (e.g. the lumped
    model's)."""
    ds = _dataset(results)
    curves = _curves(ds, "wing_accel_level_db", configurations)
    curves.update(extra or {})
    return Panel(name, title + _cut_note(ds), ds["freq_hz"].values, curves,
                 "Wing acceleration level (dB re 1e-6 m/s²)")


def power_panel(name: str, title: str, results: GliderData | Mapping[str, GliderSweepResult],
                configurations: Sequence[str] = CONFIGURATIONS) -> Panel:
    """Radiated sound power level (dB re 1e-12 W); ``nan`` where the computed power is not
    positive (the near-field error of a coarse mesh at low ka) or the mesh does not
    resolve the medium."""
    ds = _dataset(results)
    return Panel(name, title + _cut_note(ds), ds["freq_hz"].values,
                 _curves(ds, "sound_power_level_db", configurations),
                 "Sound power level (dB re 1e-12 W)")


def insertion_loss_panel(name: str, title: str,
                         results: GliderData | Mapping[str, GliderSweepResult],
                         extra: dict[str, np.ndarray] | None = None) -> Panel:
    """Insertion loss of the wing acceleration against no isolation, Eq. (24), dB, plus
    ``extra`` curves."""
    ds = _dataset(results)
    curves = _curves(ds, "insertion_loss_db", ISOLATED)
    curves.update(extra or {})
    return Panel(name, title + _cut_note(ds), ds["freq_hz"].values, curves,
                 "Insertion loss (dB)")


def lumped_acceleration_curves(lumped, freq_hz: Sequence[float]) -> dict[str, np.ndarray]:
    """``<configuration>_lumped``: the lumped wing-mass acceleration level under 1 N, dB
    re 1e-6 m/s^2 (``lumped`` a :class:`vibroacoustic.lumped.glider.LumpedGlider`)."""
    return {f"{c}_lumped": acceleration_level_db(lumped.wing_acceleration(c, freq_hz))
            for c in CONFIGURATIONS}


def lumped_insertion_loss_curves(lumped, freq_hz: Sequence[float]) -> dict[str, np.ndarray]:
    """``<configuration>_lumped``: the lumped model's insertion loss (Eq. 24), dB."""
    ref = lumped.wing_acceleration("none", freq_hz)
    return {f"{c}_lumped": insertion_loss_db(lumped.wing_acceleration(c, freq_hz), ref)
            for c in ISOLATED}


def metadata(results: dict[str, GliderSweepResult], mesh: str, lumped=None,
             fields_dir: str | Path | None = None) -> dict:
    """Per-medium sweep metadata (mesh, DOFs, solver, timings, resolved frequency), the
    lumped model's parameters and where the field snapshots went."""
    out = {"mesh": mesh, "sweeps": {m: r.metadata for m, r in results.items()},
           "resolved_frequency_hz": {m: r.metadata.get("resolved_frequency_hz")
                                     for m, r in results.items()},
           "resolution_rule": "a fluid's curves are nan above resolved_frequency_hz: 90 % of "
                              "the fluid element edges give >= 3 quadratic elements per "
                              "wavelength below it",
           "fields_dir": None if fields_dir is None else str(fields_dir)}
    if lumped is not None:
        out["lumped"] = lumped.metadata
    return out
