"""Study results: curves against frequency, and their CSV and JSON writers.

A :class:`Panel` is one figure panel: a frequency axis and named curves. A
:class:`StudyResult` is a study's panels with its metadata and, optionally, its own
labelled :class:`xarray.Dataset`. :func:`vibroacoustic.study_output.write_study` writes
them to ``DIR/<study>/`` (CSV, PNG, ``results.nc``, ``metadata.json``).

This module holds the data objects and the plain writers: :func:`write_panel_csv`
(first column ``freq_hz``, then one column per curve, headed by the curve's name, e.g.
``two_stage_elastic_k1=5e6``) and :func:`write_json`. It imports neither plotting nor
xarray, so :mod:`vibroacoustic.plotting` and :mod:`vibroacoustic.dataset` can import it.

Every file is written to a temporary name in the same folder and then renamed, so a
crash never leaves a half-written file under the final name; and a folder of results is
written all or nothing (:func:`result_folder`): its ``metadata.json`` comes last and marks
it complete.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import sys
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from geometry._files import atomic_write

if TYPE_CHECKING:
    import xarray

__all__ = [
    "Panel",
    "StudyResult",
    "atomic_write",
    "format_value",
    "json_text",
    "package_versions",
    "read_panel_csv",
    "result_folder",
    "write_json",
    "write_panel_csv",
]

logger = logging.getLogger(__name__)


def format_value(value: float) -> str:
    """Short, exact-looking text for a parameter value in a curve name.

    ``5e6 -> "5e6"``, ``2.5e7 -> "2.5e7"``, ``60 -> "60"``, ``0.005 -> "0.005"``.
    """
    v = float(value)
    if v != 0 and (abs(v) >= 1e4 or abs(v) < 1e-3):
        mantissa, exponent = f"{v:.6e}".split("e")
        mantissa = mantissa.rstrip("0").rstrip(".")
        return f"{mantissa}e{int(exponent)}"
    return f"{v:.6g}"


@dataclass(frozen=True)
class Panel:
    """One figure panel: curves sampled at common frequencies.

    Parameters
    ----------
    name : str
        File stem, e.g. ``"fig06a"``.
    title : str
        Plot title.
    freq_hz : array
        Frequencies, Hz.
    curves : mapping of str to array
        Curve name (the CSV header) to values at ``freq_hz``.
    ylabel : str
        Quantity and unit of the curves, e.g. ``"Force transmission ratio (dB)"``.
    xscale : {"linear", "log"}
        Frequency axis of the plot.
    caption : str, optional
        What the numbers hold for (damping, drive, mesh, surface average), printed under
        the plot and recorded in ``metadata.json``.
    valid_up_to_hz : float, optional
        Highest frequency the mesh resolves for these curves, Hz; the plot marks it and
        shades the band above it.
    xlabel : str, optional
        Label of the frequency axis (e.g. "1/3-octave band centre frequency (Hz)").
    """

    name: str
    title: str
    freq_hz: np.ndarray
    curves: Mapping[str, np.ndarray]
    ylabel: str
    xscale: str = "linear"
    caption: str = ""
    valid_up_to_hz: float | None = None
    xlabel: str = "Frequency (Hz)"

    def __post_init__(self) -> None:
        freq = np.asarray(self.freq_hz, dtype=float)
        if freq.ndim != 1 or freq.size == 0:
            raise ValueError(f"freq_hz.shape={freq.shape} is not allowed: must be 1-D, non-empty")
        curves = {}
        for key, values in self.curves.items():
            if not isinstance(key, str) or not key or any(c in key for c in ',"\n'):
                raise ValueError(
                    f"curve name {key!r} is not allowed: must be non-empty without , \" or newline"
                )
            arr = np.asarray(values)
            if arr.shape != freq.shape:
                raise ValueError(
                    f"curve {key!r} has shape {arr.shape}, freq_hz has shape {freq.shape}"
                )
            curves[key] = arr
        if self.xscale not in ("linear", "log"):
            raise ValueError(f"xscale={self.xscale!r} is not allowed: must be 'linear' or 'log'")
        if self.valid_up_to_hz is not None:
            limit = float(self.valid_up_to_hz)
            if not (np.isfinite(limit) and limit > 0):
                raise ValueError(f"valid_up_to_hz={self.valid_up_to_hz!r} is not allowed: must "
                                 "be a finite frequency > 0 Hz, or None")
            object.__setattr__(self, "valid_up_to_hz", limit)
        object.__setattr__(self, "freq_hz", freq)
        object.__setattr__(self, "curves", curves)


@dataclass(frozen=True)
class StudyResult:
    """The panels of one study, its metadata and, optionally, its own labelled dataset.

    Parameters
    ----------
    study : str
        Study name, the folder name of its output.
    panels : tuple of Panel
        The figure panels (one CSV and PNG each).
    metadata : dict
        JSON-serialisable parameters, solver and timings.
    dataset : xarray.Dataset or None
        The study's data with the dimensions a user slices by (e.g. ``medium``,
        ``configuration``, ``freq_hz``), written as ``results.nc``; ``None`` writes the
        panels as a dataset instead (:func:`vibroacoustic.dataset.panels_dataset`).
    """

    study: str
    panels: tuple[Panel, ...]
    metadata: dict[str, Any] = field(default_factory=dict)
    dataset: xarray.Dataset | None = field(default=None, compare=False)

    def panel(self, name: str) -> Panel:
        """The panel called ``name``."""
        for p in self.panels:
            if p.name == name:
                return p
        names = [p.name for p in self.panels]
        raise KeyError(f"panel {name!r} not in study {self.study!r}: has {names}")


def write_panel_csv(panel: Panel, path: str | os.PathLike[str]) -> Path:
    """Write ``freq_hz`` and the panel's curves as CSV; complex curves get ``_re``/``_im``."""
    columns = [panel.freq_hz]
    header = ["freq_hz"]
    for key, values in panel.curves.items():
        if np.iscomplexobj(values):
            header += [f"{key}_re", f"{key}_im"]
            columns += [values.real, values.imag]
        else:
            header.append(key)
            columns.append(np.asarray(values, dtype=float))
    with atomic_write(path) as handle:
        np.savetxt(handle, np.column_stack(columns), delimiter=",", header=",".join(header),
                   comments="", fmt="%.10g")
    return Path(path)


def read_panel_csv(path: str | os.PathLike[str]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read a CSV written by :func:`write_panel_csv`: ``(freq_hz, {name: values})``."""
    with open(path) as handle:
        header = handle.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if header[0] != "freq_hz":
        raise ValueError(f"{path}: first column is {header[0]!r}, expected 'freq_hz'")
    return data[:, 0], {name: data[:, i] for i, name in enumerate(header[1:], start=1)}


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"metadata value of type {type(obj).__name__} is not JSON-serialisable")


def json_text(data: Mapping[str, Any]) -> str:
    """``data`` as one-line JSON text, with the same conversions as :func:`write_json`
    (arrays to lists, numpy scalars to numbers, complex to ``{"re", "im"}``, paths to
    strings)."""
    return json.dumps(data, default=_json_default)


@contextmanager
def result_folder(folder: str | os.PathLike[str], marker: str = "metadata.json"
                  ) -> Iterator[list[Path]]:
    """Write a folder of results all or nothing.

    The folder's ``marker`` (the file the block writes last) is removed first, so a
    reader sees the folder as unfinished until the block has written it again. The block
    appends each path it writes to the yielded list; if the block raises, those files are
    removed (a folder without its marker never holds a mix of two runs' files), and the
    error goes on.

    Parameters
    ----------
    folder : path-like
        Created if missing.
    marker : str, optional
        Name of the completion marker in ``folder`` (default ``metadata.json``).

    Yields
    ------
    list of pathlib.Path
        Where the block records what it wrote.
    """
    where = Path(folder)
    where.mkdir(parents=True, exist_ok=True)
    (where / marker).unlink(missing_ok=True)
    written: list[Path] = []
    try:
        yield written
    except BaseException:
        for path in written:
            Path(path).unlink(missing_ok=True)
        raise


def write_json(data: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_write(path) as handle:
        json.dump(data, handle, indent=2, default=_json_default)
        handle.write("\n")
    return Path(path)


def package_versions(names: tuple[str, ...] = ("vibroacoustic", "numpy", "scipy",
                                               "scikit-fem", "gmsh", "matplotlib",
                                               "xarray", "h5netcdf", "h5py")) -> dict:
    """Installed versions of ``names`` (``None`` where absent), Python and the platform."""
    out: dict[str, Any] = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out

