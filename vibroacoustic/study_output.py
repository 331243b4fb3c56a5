"""The output folder of a study: CSV and PNG per panel, ``results.nc`` and ``metadata.json``.

:func:`write_study` writes ``DIR/<study>/``:

``<panel>.csv``
    first column ``freq_hz``, then one column per curve, headed by the curve's name
    (e.g. ``two_stage_elastic_k1=5e6``);
``<panel>.png``
    the curves with labelled axes and units (unless ``plots=False``);
``results.nc``
    the study as one labelled netCDF dataset: the study's own
    :attr:`~vibroacoustic.results.StudyResult.dataset` if it has one, else its panels
    (:func:`vibroacoustic.dataset.panels_dataset`); complex values with a last dimension
    ``complex = ["re", "im"]``; the metadata as attributes (see ``docs/results_dataset.md``);
``metadata.json``
    parameters, versions, solver and timings.

This module sits above :mod:`vibroacoustic.results` (data objects, CSV/JSON writers),
:mod:`vibroacoustic.plotting` and :mod:`vibroacoustic.dataset`, each of which imports only
``results``: no import cycle.
"""

from __future__ import annotations

import datetime as _dt
import logging
import os
from pathlib import Path

from .dataset import dataset_attrs, panels_dataset, write_netcdf
from .results import (StudyResult, package_versions, result_folder, write_json,
                      write_panel_csv)

__all__ = ["write_study"]

logger = logging.getLogger(__name__)


def write_study(result: StudyResult, out_dir: str | os.PathLike[str], *,
                plots: bool = True) -> list[Path]:
    """Write every panel (CSV, PNG), ``results.nc`` and ``metadata.json`` under
    ``out_dir/<study>/``.

    Parameters
    ----------
    result : StudyResult
        The study's panels, metadata and optional dataset.
    out_dir : path-like
        Parent folder; ``out_dir/<study>/`` is created.
    plots : bool
        Write a PNG per panel (matplotlib is imported only then).

    Returns
    -------
    list of pathlib.Path
        The paths written, ``metadata.json`` last.

    Notes
    -----
    ``results.nc`` gets the flat attributes of :func:`vibroacoustic.dataset.dataset_attrs`
    with ``metadata_json`` the content of ``metadata.json``; attributes that
    ``result.dataset`` already has are kept as they are.
    """
    folder = Path(out_dir) / result.study
    with result_folder(folder) as written:
        for panel in result.panels:
            written.append(write_panel_csv(panel, folder / f"{panel.name}.csv"))
            if plots:
                from .plotting import plot_panel  # matplotlib only when plotting

                written.append(plot_panel(panel, folder / f"{panel.name}.png"))
        meta = {
            "study": result.study,
            "written_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "panels": {p.name: {"title": p.title, "ylabel": p.ylabel,
                                "curves": list(p.curves), "caption": p.caption,
                                "valid_up_to_hz": p.valid_up_to_hz}
                       for p in result.panels},
            **result.metadata,
            "versions": package_versions(),
        }
        ds = result.dataset if result.dataset is not None else panels_dataset(result)
        own = {} if result.dataset is None else dict(result.dataset.attrs)
        ds = ds.assign_attrs({**dataset_attrs(meta, title=result.study),
                              "written_utc": meta["written_utc"], **own})
        written.append(write_netcdf(ds, folder / "results.nc"))
        written.append(write_json(meta, folder / "metadata.json"))
    logger.info("wrote %d files to %s", len(written), folder)
    return written
