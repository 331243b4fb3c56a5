"""One glider sweep over the whole band from several fluid models: a sphere below, boxes above.

A light fluid is the hard case of the exterior problem: air's wavelength at 2 kHz (0.17 m)
needs small elements, and the glider's enclosing sphere (about 5 m^3 of fluid and PML)
meshed that fine is far beyond one machine. A box of fluid with a Cartesian PML that hugs
the glider (:mod:`vibroacoustic.physics.box_pml`) holds 5 to 7 times less, but its layer
absorbs only where it is a fair fraction of a wavelength thick (``L >= 0.12 lambda``,
``docs/pml.md``). The sweep is therefore split:

* **low band**, ``f < 0.12 c / L``: the spherical layer with its Bayliss-Turkel termination
  and the outgoing-wave power (exact down to 10 Hz), on the medium's usual mesh;
* **high band**, ``0.12 c / L <= f``: the box layer, on a mesh whose fluid is sized for
  air (:data:`BOX_FLUID_SIZE`), with the wet-surface power;
* optionally a **top band** and more: a finer box (:data:`TOP_FLUID_SIZE`) with a thinner
  layer (:data:`TOP_PML_THICKNESS`, which still absorbs there), from where the band below
  stops resolving the fluid up to 2 kHz. A finer mesh is dearer, so each box band after
  another box band starts where the one below stops resolving (or where its own layer
  absorbs, if that is higher).

Each band is swept by its own :class:`~vibroacoustic.models.glider.GliderSweep` (assembled
once, then released before the next is built) up to the frequency its mesh resolves; the
results are joined on one grid, ``nan`` where neither model holds. ``metadata["bands"]``
records each band's range, fluid domain, power method, unknowns, resolved frequency and own
metadata; ``wall_time_s`` is the sum over the bands; the joined ``resolved_frequency_hz``
and ``valid_up_to_hz`` are those of the highest band that was swept. Frequencies between
one band's resolved limit and the next band's start are ``nan`` and listed in
``metadata["unresolved_gap_hz"]``.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from geometry.fluid import FluidDomain
from geometry.sizing import MeshSizing, sizing_preset

from .. import _validate as check
from ..materials import MEDIA, FluidMaterial
from ..physics.box_pml import MIN_LAYER_WAVELENGTHS
from ..solve.memory import release_freed_memory
from .glider import GliderSweep
from .glider_result import GliderSweepResult

__all__ = ["BOX_CLEARANCE", "BOX_PML_THICKNESS", "BOX_FLUID_SIZE", "TOP_PML_THICKNESS",
           "TOP_FLUID_SIZE", "box_domain", "box_sizing", "box_band_start_hz", "band_start_hz",
           "medium_material", "sweep_in_bands"]

logger = logging.getLogger(__name__)

#: Gap between the glider's bounding box and the box fluid/PML interface, m.
BOX_CLEARANCE = 0.05
#: The box layer's thickness, m: it absorbs from ``0.12 c / L`` (274 Hz in air).
BOX_PML_THICKNESS = 0.15
#: Fluid (and PML) element size of the box mesh, m: in air the longest-edge rule then
#: resolves about 1.3 kHz (measured: 1324 Hz on ``coarse``, ``default`` and ``reference``);
#: 0.03 m gave 1.75 kHz at twice the fluid unknowns (``docs/pml.md``).
BOX_FLUID_SIZE = 0.04
#: The top band's layer thickness, m: absorbs from 0.12 c / L = 686 Hz in air, below
#: where the band under it stops resolving air (1324 Hz), 2.3 of its elements thick.
TOP_PML_THICKNESS = 0.06
#: The top band's fluid element size, m: the longest-edge rule resolves air to about
#: 2 kHz (``c / (3 h_max)`` with the measured ``h_max`` a little above the target).
TOP_FLUID_SIZE = 0.026


def box_domain(material: FluidMaterial, clearance: float = BOX_CLEARANCE,
               pml_thickness: float = BOX_PML_THICKNESS) -> FluidDomain:
    """The high band's box of fluid and Cartesian PML around the glider."""
    return FluidDomain(material, clearance=clearance, pml_thickness=pml_thickness,
                       shape="box")


def box_sizing(sizing: str | MeshSizing, material: FluidMaterial,
               size: float = BOX_FLUID_SIZE) -> MeshSizing:
    """``sizing`` with its fluid elements of ``size`` (m) in ``material``: the structure is
    the preset's, the fluid's ``n_f`` chosen so that ``c / (f_max n_f) = size``."""
    base = sizing_preset(sizing)
    h = check.positive("size", size)
    return base.with_(fluid_elements_per_wavelength=material.sound_speed / (base.f_max * h),
                      fluid_max_size=max(h, base.min_size))


def box_band_start_hz(domain: FluidDomain) -> float:
    """Lowest frequency the box layer of ``domain`` absorbs at, ``0.12 c / L``, Hz."""
    return MIN_LAYER_WAVELENGTHS * domain.material.sound_speed / domain.pml_thickness


def band_start_hz(options: Mapping[str, Any], index: int, previous_start: float,
                  previous_resolved: float | None, previous_is_box: bool) -> float:
    """Where band ``index`` (its :class:`GliderSweep` options) starts, Hz.

    The first band starts at 0. A later band must have a box ``fluid_domain``; it starts
    where its layer absorbs (:func:`box_band_start_hz`), not below where the band before
    it starts and, after another box band, not below where that band's mesh stops
    resolving the fluid (``previous_resolved``): the finer, dearer mesh is used only
    where the coarser one no longer holds.
    """
    if index == 0:
        return 0.0
    domain = options.get("fluid_domain")
    if not isinstance(domain, FluidDomain) or domain.shape != "box":
        raise ValueError(f"bands[{index}] is not allowed: every band after the first needs a "
                         "box fluid_domain (where it starts is where its layer absorbs)")
    start = max(box_band_start_hz(domain), previous_start)
    if previous_is_box and previous_resolved is not None:
        start = max(start, previous_resolved)
    return start


def sweep_in_bands(bands: Sequence[Mapping[str, Any]], frequencies_hz: Sequence[float]
                   | np.ndarray, *, snapshots_hz: Sequence[float] | None = None,
                   snapshot_dir: Any = None, **run_options: Any) -> GliderSweepResult:
    """Sweep ``frequencies_hz`` band by band and join the results.

    Parameters
    ----------
    bands : sequence of mappings
        :class:`~vibroacoustic.models.glider.GliderSweep` keyword arguments, lowest band
        first, all of the same medium, configurations and drives. Each band after the
        first has a box ``fluid_domain`` and starts at :func:`band_start_hz`; each band
        ends where the next starts, or at the frequency its mesh resolves, whichever is
        lower. A band is built only if some frequency of the grid lies at or above its
        start.
    frequencies_hz : sequence of float
        The grid, Hz.
    snapshots_hz, snapshot_dir, **run_options
        Passed to :meth:`GliderSweep.run` (snapshots to the band that holds them).

    Returns
    -------
    GliderSweepResult
        On the whole grid, ``nan`` where no band's model holds.
    """
    freq = check.positive_array("frequencies_hz", frequencies_hz)
    if not bands:
        raise ValueError("bands=[] is not allowed: give at least one GliderSweep's options")
    for index, options in enumerate(bands):  # refused before anything is built
        band_start_hz(options, index, 0.0, None, False)
    parts: list[tuple[GliderSweepResult, np.ndarray]] = []
    reports: list[dict[str, Any]] = []
    gaps: list[list[float]] = []
    start = 0.0
    for index, options in enumerate(bands):
        if not (freq >= start).any():
            break  # no band from here on holds a frequency of the grid
        sweep = GliderSweep(**options)
        limit = sweep.resolved_frequency_hz
        is_box = sweep.fluid_domain is not None and sweep.fluid_domain.shape == "box"
        end = np.inf if index + 1 == len(bands) else \
            band_start_hz(bands[index + 1], index + 1, start, limit, is_box)
        top = end if limit is None else min(end, limit)
        in_band = (freq >= start) & (freq < end)
        keep = in_band & (freq <= top)
        if top < end and np.isfinite(end) and (in_band & ~keep).any():
            gaps.append([float(top), float(end)])
        report = {"from_hz": start, "to_hz": None if not np.isfinite(end) else end,
                  "resolved_frequency_hz": limit, "frequencies": int(keep.sum()),
                  "fluid_domain": (None if sweep.fluid_domain is None
                                   else dataclasses.asdict(sweep.fluid_domain)),
                  "power_method": sweep.power_method, "coupling": sweep.coupling,
                  "unknowns": sweep.n_unknowns}
        logger.info("band %.0f-%s Hz (%s): %d frequencies, %d unknowns, resolved to %s Hz",
                    start, report["to_hz"], None if sweep.fluid_domain is None
                    else sweep.fluid_domain.shape, int(keep.sum()), sweep.n_unknowns, limit)
        if keep.any():
            snaps = None if snapshots_hz is None else [
                f for f in snapshots_hz if start <= f < min(end, top + 1e-9)] or None
            result = sweep.run(freq[keep], snapshots_hz=snaps,
                               snapshot_dir=None if snaps is None else snapshot_dir,
                               **run_options)
            report["metadata"] = result.metadata
            parts.append((result, keep))
        reports.append(report)
        start = float(end)
        del sweep  # its matrices, before the next band's are assembled
        release_freed_memory()
    if not parts:
        raise ValueError(f"no band's mesh resolves any of frequencies_hz "
                         f"({freq.min():g}-{freq.max():g} Hz): {reports}")
    return _joined(parts, freq, reports, gaps)


def _joined(parts: list[tuple[GliderSweepResult, np.ndarray]], freq: np.ndarray,
            reports: list[dict[str, Any]], gaps: list[list[float]]) -> GliderSweepResult:
    """The parts on the whole grid (``nan`` outside them); metadata of the highest."""
    last = parts[-1][0]

    def spread(get) -> dict[str, np.ndarray]:
        out = {}
        for name in get(last):
            sample = get(last)[name]
            full = np.full((freq.size,) + np.shape(sample)[1:], np.nan,
                           dtype=np.result_type(sample, float))
            for result, keep in parts:
                full[keep] = get(result)[name]
            out[name] = full
        return out

    for result, _ in parts:
        if (result.medium, result.drives, set(result.accel)) != \
                (last.medium, last.drives, set(last.accel)):
            raise ValueError("the bands differ in medium, drives or configurations: "
                             f"{result.medium}/{result.drives}/{sorted(result.accel)} against "
                             f"{last.medium}/{last.drives}/{sorted(last.accel)}")
    metadata = {k: v for k, v in last.metadata.items() if k != "frequencies_hz"}
    metadata["frequencies_hz"] = freq.tolist()
    metadata["frequencies_swept_hz"] = sorted(float(f) for r, _ in parts
                                              for f in r.freq_hz)
    metadata["bands"] = reports
    metadata["unresolved_gap_hz"] = gaps
    times: list[Mapping[str, float]] = [r.metadata.get("wall_time_s") or {} for r, _ in parts]
    if all({"setup", "run"} <= set(t) for t in times):
        swept = len(metadata["frequencies_swept_hz"])
        run = sum(float(t["run"]) for t in times)
        metadata["wall_time_s"] = {"setup": sum(float(t["setup"]) for t in times),
                                   "run": run, "per_frequency": run / max(swept, 1)}
    metadata["snapshots"] = [s for r, _ in parts for s in r.metadata.get("snapshots", [])]
    return dataclasses.replace(
        last, freq_hz=freq, accel=spread(lambda r: r.accel),
        accel_vector=spread(lambda r: r.accel_vector), power=spread(lambda r: r.power),
        metadata=metadata)


def medium_material(medium: str) -> FluidMaterial:
    """The fluid of ``medium`` (refusing vacuum)."""
    material = MEDIA.get(medium)
    if not isinstance(material, FluidMaterial):
        raise ValueError(f"medium={medium!r} is not allowed: a band split needs a fluid "
                         f"({[m for m, f in MEDIA.items() if f is not None]})")
    return material
