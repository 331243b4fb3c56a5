"""The isolator design explorer's outputs: one folder per run.

:func:`explore_designs` is what ``vibroacoustic design`` runs: the glider of a medium and
mesh, every design's response (:func:`~vibroacoustic.models.designs.sweep_designs`), its
static sag and first isolator resonance
(:func:`~vibroacoustic.models.design_constraints.isolator_constraints`), written by
:func:`write_design_study` as

* ``designs.csv``: one row per configuration and design: the rings' hardness and loss
  factors, the band insertion loss of the wing acceleration (and, in a fluid, of the radiated
  power) per drive, the sags (mm), the first isolator resonance (Hz), the largest reduced-model
  indicator and the limits the design breaks;
* ``designs.nc``: the whole result (``accel``, ``power`` per configuration, design,
  frequency and drive; the unisolated reference; the band losses and the constraints), with
  :func:`~vibroacoustic.dataset.open_results`;
* ``heatmap_<configuration>_<quantity>_<drive>.png``: the band insertion loss over (ring 1,
  ring 2) hardness, designs that break a limit crossed out (one map per loss factor);
* ``metadata.json`` (written last): what the numbers hold for (medium, mesh, frequencies,
  the band of the losses and up to which frequency the mesh resolves the response, damping,
  drives), the best designs per configuration and drive, the reduced models' counts and
  timings.

The band insertion loss is ``10 lg(sum |x|^2 / sum |x_ref|^2)`` over the sweep's
frequencies up to the mesh's validity (:attr:`GliderSweep.valid_up_to_hz`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .dataset import dataset_attrs, write_netcdf
from .models.design_constraints import (
    SAG_DIRECTIONS,
    SAG_PARTS,
    ConstraintLimits,
    IsolatorConstraints,
    isolator_constraints,
)
from .models.designs import DesignStudy, RingDesign, sweep_designs
from .results import atomic_write, result_folder, write_json

__all__ = ["design_dataset", "explore_designs", "write_design_study"]

logger = logging.getLogger(__name__)

_RING1 = "ring1"


def _band(study: DesignStudy) -> tuple[float, float]:
    valid = study.metadata["sweep"].get("valid_up_to_hz")
    high = float(study.freq_hz.max()) if valid is None else min(float(valid),
                                                                float(study.freq_hz.max()))
    return float(study.freq_hz.min()), high


def _quantities(study: DesignStudy) -> tuple[str, ...]:
    return ("acceleration",) if study.reference_power is None else ("acceleration", "power")


def design_dataset(study: DesignStudy,
                   constraints: dict[str, IsolatorConstraints] | None = None):
    """The study as an ``xarray.Dataset`` (dims ``configuration, design, frequency_hz,
    drive``)."""
    import xarray as xr

    configurations = sorted(study.accel)
    lo, hi = _band(study)
    coords = {"configuration": configurations, "design": np.arange(len(study.designs)),
              "frequency_hz": study.freq_hz, "drive": list(study.drives)}
    data: dict[str, Any] = {
        "hardness": (("design", "ring"), np.array([d.hardness for d in study.designs])),
        "loss_factor": (("design", "ring"), np.array([d.loss_factor for d in study.designs])),
        "accel_ms2": (("configuration", "design", "frequency_hz", "drive"),
                      np.stack([study.accel[c] for c in configurations])),
        "reference_accel_ms2": (("frequency_hz", "drive"), study.reference_accel),
    }
    for quantity in _quantities(study):
        data[f"band_insertion_loss_{quantity}_db"] = (
            ("configuration", "design", "drive"),
            np.stack([study.band_insertion_loss_db(c, quantity, lo, hi)
                      for c in configurations]))
    if study.reference_power is not None:
        data["power_w"] = (("configuration", "design", "frequency_hz", "drive"),
                           np.stack([study.power[c] for c in configurations]))
        data["reference_power_w"] = (("frequency_hz", "drive"), study.reference_power)
    if constraints:
        for part in SAG_PARTS:
            for direction in SAG_DIRECTIONS:
                data[f"sag_{part}_{direction}_m"] = (("configuration", "design"), np.stack(
                    [constraints[c].sag_m[(part, direction)] for c in configurations]))
        data["first_resonance_hz"] = (("configuration", "design"), np.stack(
            [constraints[c].first_resonance_hz for c in configurations]))
    coords["ring"] = ["ring1", "ring2"]
    return xr.Dataset(data, coords=coords,
                      attrs=dataset_attrs({"band_hz": [lo, hi],
                                           "designs": [d.label for d in study.designs]},
                                          title="vibroacoustic isolator designs"))


def _rows(study: DesignStudy, constraints: dict[str, IsolatorConstraints] | None,
          limits: ConstraintLimits | None) -> tuple[list[str], list[list[str]]]:
    lo, hi = _band(study)
    header = ["configuration", "hardness_ring1", "hardness_ring2", "loss_factor_ring1",
              "loss_factor_ring2"]
    for quantity in _quantities(study):
        header += [f"band_il_{quantity}_{d}_db" for d in study.drives]
    if constraints:
        header += [f"sag_{p}_{d}_mm" for p in SAG_PARTS for d in SAG_DIRECTIONS]
        header += ["first_resonance_hz"]
    header += ["max_indicator", "violations"]
    rows = []
    for c in sorted(study.accel):
        losses = [study.band_insertion_loss_db(c, q, lo, hi) for q in _quantities(study)]
        broken = (constraints[c].violations(limits) if constraints and limits
                  else [[] for _ in study.designs])
        for i, d in enumerate(study.designs):
            row = [c, f"{d.hardness[0]:g}", f"{d.hardness[1]:g}", f"{d.loss_factor[0]:g}",
                   f"{d.loss_factor[1]:g}"]
            for loss in losses:
                row += [f"{v:.4f}" for v in loss[i]]
            if constraints:
                row += [f"{1e3 * constraints[c].sag_m[(p, dd)][i]:.6g}"
                        for p in SAG_PARTS for dd in SAG_DIRECTIONS]
                row += [f"{constraints[c].first_resonance_hz[i]:.6g}"]
            row += [f"{study.indicator[c][i]:.3g}", "; ".join(broken[i])]
            rows.append(row)
    return header, rows


def _write_csv(path: Path, header: list[str], rows: list[list[str]]) -> Path:
    import csv

    with atomic_write(path) as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)
    return path


def _heatmaps(study: DesignStudy, constraints: dict[str, IsolatorConstraints] | None,
              limits: ConstraintLimits | None, folder: Path, caption: str) -> list[Path]:
    """Band insertion loss over the (ring 1, ring 2) hardness grid, per configuration,
    quantity, drive and loss factor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lo, hi = _band(study)
    hardness = np.array([d.hardness for d in study.designs])
    losses = np.array([d.loss_factor for d in study.designs])
    h1, h2 = np.unique(hardness[:, 0]), np.unique(hardness[:, 1])
    paths = []
    for c in sorted(study.accel):
        broken = (constraints[c].violations(limits) if constraints and limits
                  else [[] for _ in study.designs])
        for quantity in _quantities(study):
            loss = study.band_insertion_loss_db(c, quantity, lo, hi)
            for k, drive in enumerate(study.drives):
                for eta in np.unique(losses, axis=0):
                    grid = np.full((h2.size, h1.size), np.nan)
                    crossed = []
                    for i, d in enumerate(study.designs):
                        if not np.array_equal(losses[i], eta):
                            continue
                        a, b = np.searchsorted(h1, d.hardness[0]), np.searchsorted(h2,
                                                                                   d.hardness[1])
                        grid[b, a] = loss[i, k]
                        if broken[i]:
                            crossed.append((d.hardness[0], d.hardness[1]))
                    fig, ax = plt.subplots(figsize=(6.4, 5.0))
                    mesh = ax.pcolormesh(h1, h2, grid, shading="nearest", cmap="viridis_r")
                    fig.colorbar(mesh, ax=ax, label=f"band insertion loss, {quantity} (dB)")
                    if crossed:
                        x, y = np.array(crossed).T
                        ax.plot(x, y, "x", color="red", markersize=10,
                                label="breaks a limit")
                        ax.legend(fontsize="small", loc="upper right")
                    ax.set_xlabel("ring 1 hardness (Shore A)")
                    ax.set_ylabel("ring 2 hardness (Shore A)")
                    fig.suptitle(f"{c}, {quantity}, drive {drive}, loss factors "
                                 f"{eta[0]:g}/{eta[1]:g}", fontsize="medium")
                    ax.set_title(f"{lo:g}-{hi:g} Hz; {caption}", fontsize="x-small",
                                 loc="left", wrap=True)
                    suffix = "" if np.unique(losses, axis=0).shape[0] == 1 else \
                        f"_eta{eta[0]:g}-{eta[1]:g}"
                    path = folder / f"heatmap_{c}_{quantity}_{drive}{suffix}.png"
                    with atomic_write(path, "wb") as handle:
                        fig.savefig(handle, format="png", dpi=110)
                    plt.close(fig)
                    paths.append(path)
    return paths


def write_design_study(study: DesignStudy,
                       constraints: dict[str, IsolatorConstraints] | None,
                       limits: ConstraintLimits | None, folder: str | Path, *,
                       plots: bool = True, best: int = 5) -> list[Path]:
    """Write the folder described in the module docstring; returns the files written."""
    where = Path(folder)
    lo, hi = _band(study)
    sweep = study.metadata["sweep"]
    valid = sweep.get("valid_up_to_hz")
    rings = sweep["parameters"]["materials"][sorted(study.accel)[0]][_RING1]
    damping = ("viscoelastic" if rings.get("viscoelastic") else
               f"loss factor {rings.get('loss_factor', 0):g}")
    caption = (f"{study.medium}, mesh {study.metadata.get('mesh_preset', 'custom')}, rubber "
               f"{damping}, 1 N / 1 N m drives; the response resolved to "
               + (f"{valid:.0f} Hz" if valid is not None else "?"))
    ranking: dict[str, Any] = {}
    for c in sorted(study.accel):
        broken = (constraints[c].violations(limits) if constraints and limits
                  else [[] for _ in study.designs])
        ranking[c] = {}
        for quantity in _quantities(study):
            loss = study.band_insertion_loss_db(c, quantity, lo, hi)
            for k, drive in enumerate(study.drives):
                order, seen = [], set()
                for i in np.argsort(loss[:, k], kind="stable"):
                    # designs solved as one (single_stage: ring 2 not designed) listed once
                    key = study.accel[c][int(i)].tobytes()
                    if not broken[int(i)] and key not in seen:
                        seen.add(key)
                        order.append(int(i))
                order = order[:best]
                ranking[c][f"{quantity}_{drive}"] = [
                    {"design": study.designs[i].label, "band_insertion_loss_db":
                     round(float(loss[i, k]), 4)} for i in order]
    with result_folder(where) as written:
        header, rows = _rows(study, constraints, limits)
        written.append(_write_csv(where / "designs.csv", header, rows))
        written.append(write_netcdf(design_dataset(study, constraints), where / "designs.nc"))
        if plots:
            written += _heatmaps(study, constraints, limits, where, caption)
        metadata = {
            "what": "isolator design explorer: band insertion loss, static sag and first "
                    "isolator resonance per ring design",
            "medium": study.medium, "drives": list(study.drives),
            "mesh_preset": study.metadata.get("mesh_preset"),
            "frequencies_hz": {"min": float(study.freq_hz.min()),
                               "max": float(study.freq_hz.max()),
                               "count": int(study.freq_hz.size)},
            "band_of_losses_hz": [lo, hi], "valid_up_to_hz": sweep.get("valid_up_to_hz"),
            "limits": None if limits is None else {
                "max_sag_m": limits.max_sag_m, "min_resonance_hz": limits.min_resonance_hz,
                "max_resonance_hz": limits.max_resonance_hz},
            "best_designs_meeting_the_limits": ranking,
            "design_sweeps": study.metadata["design_sweeps"],
            "reference_sweep": study.metadata.get("reference_sweep"),
            "constraints": None if not constraints else
            {c: v.metadata for c, v in constraints.items()},
            "glider": sweep.get("parameters"), "wall_time_s": study.metadata["wall_time_s"],
        }
        written.append(write_json(metadata, where / "metadata.json"))
    return list(written)


def explore_designs(designs: Sequence[RingDesign], frequencies_hz: Sequence[float], *,
                    medium: str = "water", mesh: str = "coarse",
                    drives: Sequence[str] = ("x", "y", "z"),
                    configurations: Sequence[str] = ("single_stage", "two_stage"),
                    limits: ConstraintLimits | None = None, out: str | Path | None = None,
                    checkpoint_dir: str | Path | None = None, tol: float = 1e-3,
                    bands: int | Sequence[float] = 1, separate_drives: bool = False,
                    plots: bool = True, progress: bool = True, scheduler: Any = None,
                    n_workers: int | None = None
                    ) -> tuple[DesignStudy, dict[str, IsolatorConstraints]]:
    """Run the design explorer and (with ``out``) write its folder.

    Parameters
    ----------
    designs : sequence of RingDesign
    frequencies_hz : sequence of float
    medium, mesh, drives :
        Of :class:`~vibroacoustic.models.glider.GliderSweep`.
    configurations : sequence of str, optional
        The isolated configurations to design (default both).
    limits : ConstraintLimits, optional
        Flag the designs that break them (in ``designs.csv``, the heat maps and the ranking).
    out : path-like, optional
        Output folder (:func:`write_design_study`).
    checkpoint_dir : path-like, optional
        Checkpoints of the reduced models (a killed run continues).
    tol, bands, separate_drives :
        The reduced models' tolerance, frequency bands and whether each drive has a basis
        of its own (:func:`sweep_designs <vibroacoustic.models.designs.sweep_designs>`).
    plots, progress :
        Heat maps; log lines.
    scheduler, n_workers : optional
        Where the (configuration, band) design sweeps run (:func:`sweep_designs
        <vibroacoustic.models.designs.sweep_designs>`; default: here, one after another).

    Returns
    -------
    (DesignStudy, dict)
        The responses and, per configuration, the constraints.
    """
    from .models.glider import GliderSweep

    start = time.perf_counter()
    sweep = GliderSweep(("none", *configurations), medium=medium, sizing=mesh, drives=drives,
                        keep_fluid_terms=True)  # the design operators are built from them
    study = sweep_designs(sweep, designs, frequencies_hz, tol=tol, bands=bands,
                          separate_drives=separate_drives, checkpoint_dir=checkpoint_dir,
                          progress=progress, scheduler=scheduler, n_workers=n_workers)
    constraints = {c: isolator_constraints(sweep, c, designs) for c in configurations}
    study.metadata["mesh_preset"] = mesh
    study.metadata["wall_time_s"] = round(time.perf_counter() - start, 3)
    if out is not None:
        write_design_study(study, constraints, limits, out, plots=plots)
    return study, constraints
