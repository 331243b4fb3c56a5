"""Shared pieces of the glider studies (Figs. 15-17 and air vs water, Sec. 4.3-4.4).

Each study runs :class:`vibroacoustic.models.glider.GliderSweep` for the media it needs
(three isolation configurations each, one assembly per medium, every drive direction as a
right-hand side of the same solve) and turns the results into panels, one per drive
direction: ``<panel>_<drive>`` (e.g. ``fig17a_x``) over the narrowband grid and
``<panel>_<drive>_bands`` over the 1/3-octave bands (IEC 61260-1 centres 12.5 Hz-2 kHz,
:mod:`vibroacoustic.bands`). Columns are ``<configuration>_<medium>``, e.g.
``two_stage_water``; the lumped model's curves (:mod:`vibroacoustic.lumped.glider`) are
``<configuration>_lumped``.

The model (:class:`GliderModel`): by default the rubber is damped with its
frequency-dependent modulus (:data:`vibroacoustic.materials.DAMPED_RUBBER`), the glider is
neutrally buoyant, the drives are 1 N along ``x``, ``y`` and ``z`` on the power module, the
wing response is the spatial RMS acceleration over the wing's front face, and the grid is
1 Hz from 10 to 2000 Hz (:data:`FREQ_HZ`, 1991 frequencies, swept by the reduced-order
model). :data:`PAPER_MODEL` with :data:`PAPER_FREQ_HZ` is the paper's configuration:
undamped rubber, all-aluminium densities, the axial drive only, the mean of ``|a|``, every
50 Hz.

Validity: every panel's caption says which damping, drive, mesh and surface average its
numbers hold for, and the plot shades the band above the frequency the mesh resolves
(``resolved_frequency_hz`` of the sweep, also in ``metadata.json``); a fluid's curves are
``nan`` above it. Power levels are also ``nan`` where the computed power is not positive
(the near-field error of a coarse mesh at low ``ka``).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias, cast

import numpy as np

from geometry.glider import GliderGeometry
from geometry.sizing import MeshSizing, fluid_element_size, sizing_preset
from vibroacoustic.conventions import acceleration_level_db, insertion_loss_db
from vibroacoustic.models.drives import DEFAULT_DRIVES, DRIVES as DRIVE_LOADS, check_drives
from vibroacoustic.models.band_split import (TOP_FLUID_SIZE, TOP_PML_THICKNESS, box_domain,
                                             box_sizing, medium_material, sweep_in_bands)
from vibroacoustic.models.glider import GliderSweep, GliderSweepResult
from vibroacoustic.models.glider_result import glider_dataset
from vibroacoustic.models.isolation import CONFIGURATIONS, REFERENCE_CONFIGURATION
from vibroacoustic.materials import (AIR, ALUMINIUM, DAMPED_ALUMINIUM, DAMPED_RUBBER, RUBBER,
                                    WATER, SolidMaterial)
from vibroacoustic.results import Panel, StudyResult

from vibroacoustic.lumped.glider import DRIVE_DIRECTIONS as LUMPED_DRIVES
from vibroacoustic.lumped.glider import LumpedGlider, lumped_glider

if TYPE_CHECKING:
    import xarray as xr

    from geometry.hull_glider import HullGlider

__all__ = [
    "FREQ_HZ",
    "PAPER_FREQ_HZ",
    "SNAPSHOTS_HZ",
    "CONFIGURATIONS",
    "ISOLATED",
    "DRIVES",
    "DEFAULT_MESH",
    "GliderModel",
    "DEFAULT_MODEL",
    "PAPER_MODEL",
    "glider_study",
    "medium_sizing",
    "run_media",
    "split_bands",
    "acceleration_panels",
    "power_panels",
    "insertion_loss_panels",
    "lumped_acceleration_curves",
    "lumped_insertion_loss_curves",
    "metadata",
]

logger = logging.getLogger(__name__)

#: 1 Hz from 10 to 2000 Hz (1991 frequencies): the paper's band, resolved so that no
#: resonance falls between samples; the reduced-order sweep costs about the same for it as
#: for 41 frequencies (benchmarks/README.md).
FREQ_HZ = np.arange(10.0, 2000.0 + 0.5, 1.0)

#: Media swept in bands, a sphere below and boxes hugging the glider above
#: (:mod:`vibroacoustic.models.band_split`): air, whose short wavelength the sphere's
#: mesh does not resolve above a few hundred Hz.
SPLIT_MEDIA = ("air",)

#: The paper's sampling: 10 Hz, then 50-2000 Hz in 50 Hz steps (41 frequencies).
PAPER_FREQ_HZ = np.concatenate([[10.0], np.arange(50.0, 2000.0 + 1e-9, 50.0)])

#: Field snapshots (VTU) the studies write by default, Hz (the nearest sweep frequency).
SNAPSHOTS_HZ = (500.0, 1000.0, 2000.0)

#: The isolated configurations (all but the reference).
ISOLATED = tuple(c for c in CONFIGURATIONS if c != REFERENCE_CONFIGURATION)

#: Drive directions the studies sweep by default: 1 N along the glider axis x and across
#: it (y, z) on the power module (:data:`vibroacoustic.models.drives.DRIVES`; ``rx``, a
#: moment about the axis, on request).
DRIVES = DEFAULT_DRIVES

#: The mesh preset of the glider studies (geometry.sizing.PRESETS).
DEFAULT_MESH = "default"

#: Damping choices of :class:`GliderModel` besides a constant loss factor.
DAMPING_CHOICES = ("viscoelastic", "none")


@dataclass(frozen=True)
class GliderModel:
    """What the glider studies model, besides the mesh and the frequencies.

    Parameters
    ----------
    damping : {"viscoelastic", "none"} or float
        ``viscoelastic`` (default): the rings' rubber with its frequency-dependent complex
        modulus (:data:`vibroacoustic.materials.DAMPED_RUBBER`) and the aluminium structure
        with a loss factor of 2e-3 (:data:`vibroacoustic.materials.DAMPED_ALUMINIUM`);
        ``none``: the paper's undamped Table-1 rubber and aluminium; a number: a constant
        loss factor of the rubber (the structure as by default).
    drives : sequence of str
        Drive directions (:data:`vibroacoustic.models.drives.DRIVES`), solved together.
    surface_average : {"rms", "mean_abs"}
        The wing response: the spatial RMS acceleration over the wing's front face
        (default) or the mean of ``|a|`` (the paper's "acceleration of the front surface").
    buoyancy : {"neutral", "paper"}
        Module densities: a neutrally buoyant section (default) or the paper's
        all-aluminium parts.
    glider : GliderGeometry or HullGlider, optional
        The glider's dimensions (default the built-in glider's), or the section placed in
        a user's hull (:class:`geometry.hull_glider.HullGlider`).
    """

    damping: str | float = "viscoelastic"
    drives: tuple[str, ...] = DRIVES
    surface_average: str = "rms"
    buoyancy: str = "neutral"
    glider: GliderGeometry | HullGlider | None = None

    def __post_init__(self) -> None:
        damping = self.damping
        if isinstance(damping, str):
            if damping not in DAMPING_CHOICES:
                raise ValueError(f"damping={damping!r} is not allowed: must be one of "
                                 f"{list(DAMPING_CHOICES)} or a loss factor >= 0")
        elif isinstance(damping, bool) or not isinstance(damping, int | float) or \
                not np.isfinite(damping) or damping < 0:
            raise ValueError(f"damping={damping!r} is not allowed: must be one of "
                             f"{list(DAMPING_CHOICES)} or a loss factor >= 0")
        object.__setattr__(self, "drives", check_drives(self.drives))
        from geometry.hull_glider import HullGlider

        if self.glider is not None and not isinstance(self.glider,
                                                      (GliderGeometry, HullGlider)):
            raise ValueError(f"glider of type {type(self.glider).__name__} is not allowed: "
                             "must be a geometry.GliderGeometry or a geometry.HullGlider")

    @property
    def is_hull_variant(self) -> bool:
        """Whether the glider is a user's hull (:class:`~geometry.hull_glider.HullGlider`)."""
        return self.glider is not None and not isinstance(self.glider, GliderGeometry)

    @property
    def rubber(self) -> SolidMaterial:
        """The rings' rubber."""
        if self.damping == "viscoelastic":
            return DAMPED_RUBBER
        if self.damping == "none":
            return RUBBER
        return RUBBER.with_loss_factor(float(self.damping))

    @property
    def structure(self) -> SolidMaterial:
        """The structure's (aluminium's) material."""
        return ALUMINIUM if self.damping == "none" else DAMPED_ALUMINIUM

    def sweep_options(self) -> dict[str, Any]:
        """Keyword arguments of :class:`~vibroacoustic.models.glider.GliderSweep`."""
        options = {"rubber": self.rubber, "structure_material": self.structure,
                   "drives": self.drives, "surface_average": self.surface_average,
                   "buoyancy": self.buoyancy}
        return options if self.glider is None else {**options, "glider": self.glider}

    def describe(self) -> str:
        """One line for captions: damping, surface average, buoyancy."""
        if self.damping == "viscoelastic":
            damping = ("damped rubber (fractional-derivative modulus), structure loss factor "
                       f"{DAMPED_ALUMINIUM.loss_factor:g}")
        elif self.damping == "none":
            damping = "undamped rubber and structure"
        else:
            damping = (f"rubber loss factor {float(self.damping):g}, structure loss factor "
                       f"{DAMPED_ALUMINIUM.loss_factor:g}")
        average = ("RMS acceleration over the wing front" if self.surface_average == "rms"
                   else "mean |a| over the wing front")
        buoyancy = ("neutrally buoyant" if self.buoyancy == "neutral"
                    else "all-aluminium (paper) densities")
        hull = ""
        if self.is_hull_variant:
            hull = f"; hull {Path(self.glider.hull).name}"  # type: ignore[union-attr]
        return f"{damping}; {average}; {buoyancy}{hull}"

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: The studies' model: damped, neutrally buoyant, three drives, RMS wing response.
DEFAULT_MODEL = GliderModel()
#: The paper's model (Sec. 4.2-4.4): undamped, all aluminium, axial drive, mean |a|.
PAPER_MODEL = GliderModel(damping="none", drives=("x",), surface_average="mean_abs",
                          buoyancy="paper")

#: ``panels(dataset, lumped)`` of a study (:func:`glider_study`).
PanelBuilder: TypeAlias = "Callable[[GliderData, LumpedGlider | None], Sequence[Panel]]"


def glider_study(name: str, media: Sequence[str], panels: PanelBuilder, *,
                 lumped: bool = False) -> Callable[..., StudyResult]:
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
        ``medium``, ``configuration``, ``drive``, ``freq_hz``, ``band_hz``; its attrs
        ``mesh_preset`` and ``model`` say what it holds) and the lumped model (``None``
        unless ``lumped``).
    lumped : bool, optional
        Build the lumped 3-DOF model of the same parts
        (:func:`vibroacoustic.lumped.glider.lumped_glider`) for the panels and the metadata.
    """
    media = tuple(media)

    def run(mesh: str = DEFAULT_MESH, freq_hz: Sequence[float] | None = None,
            fields_dir: str | Path | None = None,
            snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
            sweep_options: Mapping[str, Any] | None = None,
            model: GliderModel | None = None, paper: bool = False) -> StudyResult:
        chosen = (PAPER_MODEL if paper else DEFAULT_MODEL) if model is None else model
        grid = (PAPER_FREQ_HZ if paper else FREQ_HZ) if freq_hz is None else freq_hz
        results = run_media(media, mesh, grid, fields_dir=fields_dir,
                            snapshots_hz=snapshots_hz, sweep_options=sweep_options,
                            model=chosen)
        lumped_model = _lumped(chosen) if lumped else None
        # The panels (CSV, PNG) are read from the same dataset that results.nc holds.
        dataset = glider_dataset(results)
        dataset.attrs["mesh_preset"] = mesh if isinstance(mesh, str) else "custom"
        dataset.attrs["model"] = chosen.describe()
        return StudyResult(name, tuple(panels(dataset, lumped_model)),
                           metadata(results, mesh, lumped_model, fields_dir, chosen),
                           dataset=dataset)

    run.__doc__ = f"""Sweep the glider in {' and '.join(media)} and return the panels of {name}.

    Parameters
    ----------
    mesh : str
        Mesh preset (``default``, ``coarse``, ``reference``, ``fine``).
    freq_hz : sequence of float, optional
        Frequencies, Hz (default :data:`FREQ_HZ`, or :data:`PAPER_FREQ_HZ` with ``paper``).
    fields_dir : path-like, optional
        Folder for VTU field snapshots (none written if ``None``).
    snapshots_hz : sequence of float
        Snapshot frequencies, Hz (the nearest sweep frequency is used).
    sweep_options : mapping, optional
        Passed to :meth:`vibroacoustic.models.glider.GliderSweep.run` (``checkpoint_dir``,
        ``scheduler``, ``n_workers``, ``method``, ``tol``).
    model : GliderModel, optional
        Damping, drives, surface average, buoyancy (default :data:`DEFAULT_MODEL`, or
        :data:`PAPER_MODEL` with ``paper``).
    paper : bool, optional
        The paper's configuration: :data:`PAPER_MODEL` unless ``model`` is given, and
        :data:`PAPER_FREQ_HZ` unless ``freq_hz`` is given.
    """
    return run


def _lumped(model: GliderModel) -> LumpedGlider:
    """The lumped model of the same rubber and densities as the finite-element sweep."""
    return lumped_glider(model.glider, rubber=model.rubber, buoyancy=model.buoyancy,
                         structure=model.structure)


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


def run_media(media: Sequence[str], mesh: str, freq_hz: Sequence[float] | np.ndarray, *,
              fields_dir: str | Path | None = None,
              snapshots_hz: Sequence[float] = SNAPSHOTS_HZ,
              sweep_options: Mapping[str, Any] | None = None,
              model: GliderModel = DEFAULT_MODEL) -> dict[str, GliderSweepResult]:
    """One sweep per medium, all three configurations and every drive of ``model`` each.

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
    model : GliderModel, optional
        Damping, drives, surface average and buoyancy of the sweeps.
    """
    freq = np.asarray(freq_hz, dtype=float)
    options = dict(sweep_options or {})
    reserved = sorted(set(options) & {"frequencies_hz", "configurations", "snapshots_hz",
                                      "snapshot_dir", "progress"})
    if reserved:
        raise ValueError(f"sweep_options {reserved} are not allowed: the study sets them")
    out = {}
    for medium in media:
        logger.info("glider sweep: %s, %s mesh, %d frequencies, drives %s", medium, mesh,
                    freq.size, list(model.drives))
        if medium in SPLIT_MEDIA:
            out[medium] = _run_split(medium, mesh, freq, fields_dir, snapshots_hz, options,
                                     model)
            continue
        sweep = GliderSweep(CONFIGURATIONS, medium=medium, sizing=medium_sizing(medium, mesh),
                            **model.sweep_options())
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


def _run_split(medium: str, mesh: str, freq: np.ndarray, fields_dir: str | Path | None,
               snapshots_hz: Sequence[float], options: Mapping[str, Any],
               model: GliderModel) -> GliderSweepResult:
    """A light fluid's sweep in three bands (:mod:`vibroacoustic.models.band_split`): the
    sphere of :func:`medium_sizing` below, the box with its fluid sized for the medium
    above, and the finer box with a thinner layer where that one stops resolving (built
    only if the grid reaches there)."""
    return sweep_in_bands(split_bands(medium, mesh, model), freq,
                          snapshots_hz=None if fields_dir is None else snapshots_hz,
                          snapshot_dir=fields_dir, **options)


def split_bands(medium: str, mesh: str, model: GliderModel = DEFAULT_MODEL
                ) -> list[dict[str, Any]]:
    """The :class:`GliderSweep` options of a light fluid's three bands, lowest first: the
    sphere of :func:`medium_sizing`, the box with its fluid sized for the medium, and the
    finer box with a thinner layer."""
    material = medium_material(medium)
    common = dict(configuration_names=CONFIGURATIONS, medium=medium, **model.sweep_options())
    low = {**common, "sizing": medium_sizing(medium, mesh)}
    high = {**common, "sizing": box_sizing(mesh, material),
            "fluid_domain": box_domain(material), "power_method": "wet_surface"}
    top = {**common, "sizing": box_sizing(mesh, material, TOP_FLUID_SIZE),
           "fluid_domain": box_domain(material, pml_thickness=TOP_PML_THICKNESS),
           "power_method": "wet_surface"}
    return [low, high, top]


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
    return dataclasses.replace(
        result, freq_hz=freq, accel={c: spread(v) for c, v in result.accel.items()},
        accel_vector={c: spread(v) for c, v in result.accel_vector.items()},
        power={c: spread(v) for c, v in result.power.items()}, metadata=metadata)


#: An ``xarray.Dataset`` of :func:`vibroacoustic.models.glider_result.glider_dataset`.
GliderData: TypeAlias = "xr.Dataset"


def _dataset(results: GliderData | Mapping[str, GliderSweepResult]) -> GliderData:
    """The glider dataset itself, or the dataset of a dict of results per medium (an
    ``xarray.Dataset`` is a mapping too: tell them apart by the results' type)."""
    if isinstance(results, Mapping) and all(isinstance(r, GliderSweepResult)
                                            for r in results.values()):
        return glider_dataset(cast("Mapping[str, GliderSweepResult]", results))
    return cast("xr.Dataset", results)


def _drives(ds: GliderData) -> list[str]:
    return [str(d) for d in ds["drive"].values.tolist()]


def _resolved_limit(ds: GliderData) -> float | None:
    """The lowest frequency the mesh of any medium of ``ds`` resolves everything to (the
    structure's waves and the fluid's), Hz (``None``: all of the grid)."""
    names = [v for v in ("valid_up_to_hz", "resolved_frequency_hz") if v in ds]
    limits = np.concatenate([np.asarray(ds[v].values, dtype=float) for v in names])
    limits = limits[np.isfinite(limits)]
    if not limits.size or limits.min() >= float(ds["freq_hz"].values.max()):
        return None
    return float(limits.min())


def _caption(ds: GliderData, drive: str) -> str:
    """What a panel's numbers hold for: the model, the drive, the mesh and up to which
    frequency it resolves each medium's model."""
    valid = ds["valid_up_to_hz"] if "valid_up_to_hz" in ds else ds["resolved_frequency_hz"]
    limits = [f"{m} to {float(f):.0f} Hz" for m, f in
              zip(ds["medium"].values.tolist(), valid.values) if np.isfinite(f)]
    mesh = f"mesh '{ds.attrs.get('mesh_preset', '?')}'"
    if limits:
        mesh += " (resolves " + ", ".join(limits) + ")"
    drive_text = _drive_text(ds, drive)
    return "; ".join(p for p in (ds.attrs.get("model", ""), drive_text, mesh,
                                 ds.attrs.get("fluid_models", "")) if p)


def _drive_text(ds: GliderData, drive: str) -> str:
    spec = DRIVE_LOADS.get(drive)
    return f"drive {drive}" + ("" if spec is None else f": {spec.describe()} on the power module")


def _curves(ds: GliderData, variable: str, configurations: Sequence[str], drive: str,
            frequency: str = "freq_hz") -> dict[str, np.ndarray]:
    """``<configuration>_<medium>`` columns of one variable of the dataset for one drive,
    ``nan`` above the frequency each medium's mesh resolves (for bands: a band whose upper
    edge lies above it)."""
    if frequency == "freq_hz":
        top = ds["freq_hz"].values
    else:
        top = ds["band_upper_hz"].values
    curves = {}
    for medium in ds["medium"].values.tolist():
        limit = float(ds["resolved_frequency_hz"].sel(medium=medium))
        keep = np.ones(top.size, bool) if np.isnan(limit) else top <= limit
        for c in configurations:
            values = ds[variable].sel(medium=medium, configuration=c, drive=drive).values
            curves[f"{c}_{medium}"] = np.where(keep, values, np.nan)
    return curves


def _cut_note(ds: GliderData) -> str:
    freq = ds["freq_hz"].values
    cut = [f"{m} > {float(limit):.0f} Hz" for m, limit in
           zip(ds["medium"].values.tolist(), ds["resolved_frequency_hz"].values)
           if np.isfinite(limit) and limit < freq.max()]
    return f" (not resolved, blank: {', '.join(cut)})" if cut else ""


#: ``extra(drive)`` -> more curves of a narrowband panel (e.g. the lumped model's), or
#: ``None``.
ExtraCurves: TypeAlias = "Callable[[str], Mapping[str, np.ndarray]] | None"


def _panels(name: str, title: str, ds: GliderData, variable: str, band_variable: str,
            configurations: Sequence[str], ylabel: str, extra: ExtraCurves) -> list[Panel]:
    """Per drive: the narrowband panel ``<name>_<drive>`` (log frequency axis) and the
    1/3-octave panel ``<name>_<drive>_bands``."""
    out = []
    limit = _resolved_limit(ds)
    for drive in _drives(ds):
        caption = _caption(ds, drive)
        curves = _curves(ds, variable, configurations, drive)
        if extra is not None:
            curves.update(extra(drive))
        out.append(Panel(f"{name}_{drive}", f"{title}, drive {drive}{_cut_note(ds)}",
                         ds["freq_hz"].values, curves, ylabel, xscale="log", caption=caption,
                         valid_up_to_hz=limit))
        if "band_hz" in ds.coords and band_variable in ds:
            out.append(Panel(f"{name}_{drive}_bands",
                             f"{title}, drive {drive}, 1/3-octave bands",
                             ds["band_hz"].values,
                             _curves(ds, band_variable, configurations, drive, "band"),
                             ylabel, xscale="log", caption=caption, valid_up_to_hz=limit,
                             xlabel="1/3-octave band centre frequency (Hz)"))
    return out


def acceleration_panels(name: str, title: str,
                        results: GliderData | Mapping[str, GliderSweepResult],
                        configurations: Sequence[str] = CONFIGURATIONS,
                        extra: ExtraCurves = None) -> list[Panel]:
    """Wing acceleration level (dB re 1e-6 m/s^2) per configuration and medium of the
    glider dataset (or of results per medium), one narrowband and one 1/3-octave panel per
    drive, plus ``extra(drive)`` curves (e.g. the lumped model's) on the narrowband one."""
    ds = _dataset(results)
    return _panels(name, title, ds, "wing_accel_level_db", "band_wing_accel_level_db",
                   configurations, "Wing acceleration level (dB re 1e-6 m/s²)", extra)


def power_panels(name: str, title: str, results: GliderData | Mapping[str, GliderSweepResult],
                 configurations: Sequence[str] = CONFIGURATIONS) -> list[Panel]:
    """Radiated sound power level (dB re 1e-12 W), per drive; ``nan`` where the computed
    power is not positive (the near-field error of a coarse mesh at low ka) or the mesh
    does not resolve the medium."""
    ds = _dataset(results)
    return _panels(name, title, ds, "sound_power_level_db", "band_sound_power_level_db",
                   configurations, "Sound power level (dB re 1e-12 W)", None)


def insertion_loss_panels(name: str, title: str,
                          results: GliderData | Mapping[str, GliderSweepResult],
                          extra: ExtraCurves = None) -> list[Panel]:
    """Insertion loss of the wing acceleration against no isolation, Eq. (24), dB, per
    drive, plus ``extra(drive)`` curves; the 1/3-octave panel is the difference of band
    levels."""
    ds = _dataset(results)
    return _panels(name, title, ds, "insertion_loss_db", "band_insertion_loss_db", ISOLATED,
                   "Insertion loss (dB)", extra)


def lumped_acceleration_curves(lumped: LumpedGlider | None, freq_hz: Sequence[float]
                               ) -> ExtraCurves:
    """``extra(drive)`` of the lumped wing-mass acceleration level under 1 N, dB re
    1e-6 m/s^2, columns ``<configuration>_lumped`` (none for a drive the lumped chain does
    not model, or without a lumped model)."""
    if lumped is None:
        return None

    def curves(drive: str) -> dict[str, np.ndarray]:
        if drive not in LUMPED_DRIVES:
            return {}
        return {f"{c}_lumped": acceleration_level_db(
            lumped.wing_acceleration(c, freq_hz, drive=drive)) for c in CONFIGURATIONS}
    return curves


def lumped_insertion_loss_curves(lumped: LumpedGlider | None, freq_hz: Sequence[float]
                                 ) -> ExtraCurves:
    """``extra(drive)`` of the lumped model's insertion loss (Eq. 24), dB, columns
    ``<configuration>_lumped``."""
    if lumped is None:
        return None

    def curves(drive: str) -> dict[str, np.ndarray]:
        if drive not in LUMPED_DRIVES:
            return {}
        ref = lumped.wing_acceleration(REFERENCE_CONFIGURATION, freq_hz, drive=drive)
        return {f"{c}_lumped": insertion_loss_db(
            lumped.wing_acceleration(c, freq_hz, drive=drive), ref) for c in ISOLATED}
    return curves


def metadata(results: dict[str, GliderSweepResult], mesh: str, lumped=None,
             fields_dir: str | Path | None = None,
             model: GliderModel = DEFAULT_MODEL) -> dict:
    """Per-medium sweep metadata (mesh, DOFs, solver, timings, resolved frequency), the
    model, the lumped model's parameters and where the field snapshots went."""
    out = {"mesh": mesh, "model": model.as_dict(), "model_description": model.describe(),
           "sweeps": {m: r.metadata for m, r in results.items()},
           "resolved_frequency_hz": {m: r.metadata.get("resolved_frequency_hz")
                                     for m, r in results.items()},
           "valid_up_to_hz": {m: r.metadata.get("valid_up_to_hz")
                              for m, r in results.items()},
           "resolution_rule": "a fluid's curves are nan above its resolved_frequency_hz; "
                              "above valid_up_to_hz (shaded on the plots) some element has "
                              "fewer than 3 quadratic elements per wavelength of a wave "
                              "travelling in it (sweeps.<medium>.mesh_resolution)",
           "fields_dir": None if fields_dir is None else str(fields_dir)}
    if lumped is not None:
        out["lumped"] = lumped.metadata
    return out
