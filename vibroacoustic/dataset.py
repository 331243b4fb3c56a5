"""Study results as one labelled :class:`xarray.Dataset`, written as netCDF (``results.nc``).

Layout
    Every quantity is a variable on named dimensions (at least a frequency coordinate
    ``freq_hz`` in Hz), so a user slices by name: ``ds["lw_db"].sel(freq_hz=500)``. A study
    that builds its own dataset (e.g. the glider study's ``(medium, configuration,
    freq_hz)`` data) gives it as :attr:`vibroacoustic.results.StudyResult.dataset`; any
    other study's panels become a dataset through :func:`panels_dataset`, and a table of
    columns (the case-file results) through :func:`columns_dataset`.

Complex values
    netCDF has no complex type. On disk, a complex variable gets an extra **last**
    dimension ``complex`` with coordinate ``["re", "im"]``: ``x[..., 0]`` is the real part
    and ``x[..., 1]`` the imaginary part (the convention of Capytaine). Any netCDF reader
    reads such a file; :func:`open_results` merges the parts back into complex arrays.
    :func:`separate_complex` and :func:`merge_complex` convert in memory.

Attributes
    Each variable carries ``units`` and ``long_name``; a level in dB also carries
    ``reference`` (``"1e-12 W"`` for sound power, ``"1e-6 m/s^2"`` for acceleration, from
    :mod:`vibroacoustic.conventions`; ``"ratio"`` for a level of an amplitude ratio such as
    the force transmission ratio or the insertion loss). Dataset attributes are strings or
    real scalars only (what netCDF can hold): ``title``, ``conventions`` (this layout in
    words), ``time_convention`` (``exp(+i omega t)``), ``written_utc``,
    ``vibroacoustic_version``, and ``metadata_json``, the study's nested metadata as one
    JSON string (the same conversions as :func:`vibroacoustic.results.write_json`; read
    it with :func:`read_metadata`).

Files are written to a temporary name in the target's folder and renamed onto it, so a
failed write never leaves a file under the final name. See ``docs/results_dataset.md``.
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import os
import re
from collections.abc import Mapping
from numbers import Real
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike

from geometry._files import atomic_path

from . import __version__
from .conventions import ACCELERATION_REFERENCE, SOUND_POWER_REFERENCE, TIME_CONVENTION
from .results import StudyResult, format_value, json_text

__all__ = [
    "ACCELERATION_REFERENCE_TEXT",
    "COMPLEX_DIM",
    "COMPLEX_PARTS",
    "CONVENTIONS_TEXT",
    "FREQ_DIM",
    "SOUND_POWER_REFERENCE_TEXT",
    "columns_dataset",
    "dataset_attrs",
    "merge_complex",
    "open_results",
    "panels_dataset",
    "read_metadata",
    "separate_complex",
    "variable_name",
    "write_netcdf",
]

logger = logging.getLogger(__name__)

#: Name of the extra last dimension that holds the parts of a complex variable on disk.
COMPLEX_DIM = "complex"
#: Coordinate of :data:`COMPLEX_DIM`: real part first, imaginary part second.
COMPLEX_PARTS = ("re", "im")
#: Name of the frequency coordinate (Hz).
FREQ_DIM = "freq_hz"
#: ``reference`` attribute of an acceleration level (ISO 1683).
ACCELERATION_REFERENCE_TEXT = f"{format_value(ACCELERATION_REFERENCE)} m/s^2"
#: ``reference`` attribute of a sound power level (ISO 1683).
SOUND_POWER_REFERENCE_TEXT = f"{format_value(SOUND_POWER_REFERENCE)} W"
#: ``reference`` attribute of a level of an amplitude ratio (no absolute reference).
RATIO_REFERENCE_TEXT = "ratio"
#: The ``conventions`` attribute of every dataset written here.
CONVENTIONS_TEXT = (
    "vibroacoustic results: SI units, frequencies in Hz on coordinate 'freq_hz'; complex "
    f"amplitudes X of Re(X {TIME_CONVENTION}) are peak values (not rms), stored with "
    "a last dimension 'complex' = ['re', 'im']; levels in dB give their reference in the "
    "variable attribute 'reference'; nested metadata as JSON in 'metadata_json'"
)

_FREQ_ATTRS = {"units": "Hz", "long_name": "frequency"}
# netCDF-4 names: no '/', no control characters, no trailing space; we also replace
# whitespace so that names stay one word.
_NOT_IN_NAME = re.compile(r"[/\s\x00-\x1f\x7f]")
_FIRST_CHAR = re.compile(r"[A-Za-z0-9_]|[^\x00-\x7f]")
_UNIT_SUFFIXES = (("_ms2", "m/s^2"), ("_pa", "Pa"), ("_w", "W"), ("_db", "dB"))


def _now_utc() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def variable_name(*parts: str) -> str:
    """netCDF variable name made of ``parts`` joined by ``"__"``.

    Characters that netCDF-4 forbids or that split a name (``/``, whitespace, control
    characters) become ``_``; a name that would start with punctuation gets a leading
    ``_``. Other characters are kept (``"fig08a", "two_stage_elastic_k1=5e6"`` ->
    ``"fig08a__two_stage_elastic_k1=5e6"``).

    Raises
    ------
    ValueError
        If a part is not a non-empty string.
    """
    for part in parts:
        if not isinstance(part, str) or not part:
            raise ValueError(f"name part {part!r} is not allowed: must be a non-empty str")
    name = "__".join(_NOT_IN_NAME.sub("_", part) for part in parts)
    return name if _FIRST_CHAR.match(name) else f"_{name}"


def dataset_attrs(metadata: Mapping[str, Any] | None = None, *,
                  title: str = "vibroacoustic results") -> dict[str, str]:
    """The flat dataset attributes written with every result.

    Parameters
    ----------
    metadata : mapping, optional
        Nested, JSON-serialisable metadata; stored as the JSON string ``metadata_json``.
    title : str
        The ``title`` attribute.

    Returns
    -------
    dict
        ``title``, ``conventions``, ``time_convention``, ``written_utc``,
        ``vibroacoustic_version`` and ``metadata_json``, all strings.
    """
    return {
        "title": str(title),
        "conventions": CONVENTIONS_TEXT,
        "time_convention": TIME_CONVENTION,
        "written_utc": _now_utc(),
        "vibroacoustic_version": __version__,
        "metadata_json": json_text(dict(metadata or {})),
    }


def read_metadata(ds: xr.Dataset) -> dict[str, Any]:
    """The nested metadata of ``ds``: its ``metadata_json`` attribute decoded (``{}`` if
    absent)."""
    text = ds.attrs.get("metadata_json")
    return {} if text is None else json.loads(text)


def separate_complex(ds: xr.Dataset) -> xr.Dataset:
    """Store each complex variable as real numbers with an extra last dimension ``complex``.

    A complex variable on dims ``(..., d)`` becomes a real variable on
    ``(..., d, "complex")`` with ``[..., 0]`` the real and ``[..., 1]`` the imaginary
    part; the coordinate ``complex = ["re", "im"]`` is added. Attributes are kept; the
    dataset is returned unchanged if nothing is complex.

    Raises
    ------
    ValueError
        If an index coordinate is complex, or ``ds`` already has a ``complex`` dimension
        whose coordinate is not ``["re", "im"]`` or that a complex variable uses.
    """
    complex_names = [name for name, var in ds.variables.items() if var.dtype.kind == "c"]
    if not complex_names:
        return ds
    for name in complex_names:
        if name in ds.indexes:
            raise ValueError(f"coordinate {name!r} is complex: an index coordinate must be real")
        if COMPLEX_DIM in ds.variables[name].dims:
            raise ValueError(f"variable {name!r} is complex and already has a "
                             f"{COMPLEX_DIM!r} dimension")
    if COMPLEX_DIM in ds.dims:
        _check_parts(ds)

    def separate(var: xr.Variable) -> xr.Variable:
        values = np.asarray(var.values)
        return xr.Variable((*var.dims, COMPLEX_DIM), np.stack([values.real, values.imag], -1),
                           attrs=dict(var.attrs))

    data_vars = {name: separate(var.variable) if name in complex_names else var.variable
                 for name, var in ds.data_vars.items()}
    coords = {name: separate(var.variable) if name in complex_names else var.variable
              for name, var in ds.coords.items()}
    coords[COMPLEX_DIM] = xr.Variable(COMPLEX_DIM, list(COMPLEX_PARTS))
    return xr.Dataset(data_vars, coords, attrs=dict(ds.attrs))


def merge_complex(ds: xr.Dataset) -> xr.Dataset:
    """Inverse of :func:`separate_complex`: every variable with a ``complex`` dimension
    becomes complex, ``re + 1j * im``, and the ``complex`` coordinate is dropped.

    Raises
    ------
    ValueError
        If the ``complex`` coordinate is missing or is not ``["re", "im"]``.
    """
    if COMPLEX_DIM not in ds.dims:
        return ds
    _check_parts(ds)

    def merge(var: xr.Variable) -> xr.Variable:
        dims = tuple(d for d in var.dims if d != COMPLEX_DIM)
        axis = var.dims.index(COMPLEX_DIM)
        values = np.asarray(var.values)
        real, imag = np.take(values, 0, axis=axis), np.take(values, 1, axis=axis)
        return xr.Variable(dims, real + 1j * imag, attrs=dict(var.attrs))

    data_vars = {name: merge(var.variable) if COMPLEX_DIM in var.dims else var.variable
                 for name, var in ds.data_vars.items()}
    coords = {name: merge(var.variable) if COMPLEX_DIM in var.dims else var.variable
              for name, var in ds.coords.items() if name != COMPLEX_DIM}
    return xr.Dataset(data_vars, coords, attrs=dict(ds.attrs))


def _check_parts(ds: xr.Dataset) -> None:
    parts = ([str(p) for p in ds[COMPLEX_DIM].values] if COMPLEX_DIM in ds.coords else None)
    if parts != list(COMPLEX_PARTS):
        raise ValueError(f"dimension {COMPLEX_DIM!r} has coordinate {parts!r}: expected "
                         f"{list(COMPLEX_PARTS)!r}")


def _check_attrs(attrs: Mapping[str, Any], where: str) -> None:
    for key, value in attrs.items():
        if not isinstance(key, str):
            raise ValueError(f"attribute name {key!r} of {where} is not allowed: must be a str")
        if isinstance(value, str) or (isinstance(value, Real | np.integer | np.floating)
                                      and not isinstance(value, bool | np.bool_)):
            continue
        raise ValueError(f"attribute {key!r} of {where} has type {type(value).__name__}: "
                         "netCDF attributes here are strings or real scalars; put nested "
                         "metadata in the JSON string 'metadata_json'")


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` as netCDF-4 (``engine="h5netcdf"``), complex variables separated,
    atomically.

    Parameters
    ----------
    ds : xarray.Dataset
        Dataset; complex variables are allowed (see :func:`separate_complex`).
    path : path-like
        Target file; its folder is created if needed.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If an attribute of the dataset or of a variable is not a string or a real scalar.
    """
    _check_attrs(ds.attrs, "the dataset")
    for name, var in ds.variables.items():
        _check_attrs(var.attrs, f"variable {name!r}")
    stored = separate_complex(ds)
    with atomic_path(path, suffix=".nc") as tmp:
        stored.to_netcdf(tmp, engine="h5netcdf")
    logger.debug("wrote %s (%d variables)", path, len(stored.data_vars))
    return Path(path)


def open_results(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a file written by :func:`write_netcdf` into memory, complex variables merged.

    The file is closed on return. ``xarray.open_dataset(path)`` reads the same file with
    the parts separate (a ``complex`` dimension).
    """
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        loaded = ds.load()
    return merge_complex(loaded)


def _label_attrs(ylabel: str) -> dict[str, str]:
    """``long_name``, ``units`` and (levels) ``reference`` from a plot label such as
    ``"Sound power level (dB re 1e-12 W)"`` or ``"Dynamic stiffness |K_D| (N/m)"``."""
    match = re.fullmatch(r"\s*(.*?)\s*\(([^()]*)\)\s*", ylabel)
    if match is None:
        return {"long_name": ylabel}
    name, unit = match.group(1), match.group(2).strip().replace("²", "^2")
    if unit != "dB" and not unit.startswith("dB "):
        return {"long_name": name, "units": unit}
    attrs = {"long_name": name, "units": "dB", "reference": RATIO_REFERENCE_TEXT}
    rest = unit[2:].strip()
    if rest.startswith("re "):
        value, _, ref_unit = rest[3:].strip().partition(" ")
        try:
            attrs["reference"] = f"{format_value(float(value))} {ref_unit}".strip()
        except ValueError:
            attrs["reference"] = rest[3:].strip()
    return attrs


def panels_dataset(result: StudyResult) -> xr.Dataset:
    """A study's panels as one dataset.

    Each curve is a variable named :func:`variable_name` ``(panel, curve)``, i.e.
    ``<panel>__<curve>`` (e.g. ``fig06b__two_stage_elastic``), with attributes
    ``long_name``, ``units`` and, for levels, ``reference`` (from the panel's ``ylabel``),
    plus ``panel``, ``curve`` (the names as given) and ``panel_title``. Complex curves stay
    complex (:func:`write_netcdf` separates them).

    Frequencies: the first panel's frequencies are the coordinate ``freq_hz``, shared by
    every panel with exactly the same frequencies. Each further distinct set of
    frequencies is a coordinate ``freq_hz_<panel>`` named after the first panel that has
    it, shared likewise.

    Dataset attributes: :func:`dataset_attrs` with ``title`` the study name and, as
    ``metadata_json``, ``{"study", "panels": {name: {title, ylabel, curves}}}`` and the
    study's metadata.

    Raises
    ------
    ValueError
        If two curves map to the same variable name.
    """
    data_vars: dict[str, xr.Variable] = {}
    coords: dict[str, xr.Variable] = {}
    freq_sets: list[tuple[str, np.ndarray]] = []
    for panel in result.panels:
        dim = next((d for d, f in freq_sets if np.array_equal(f, panel.freq_hz)), None)
        if dim is None:
            dim = FREQ_DIM if not freq_sets else variable_name(f"{FREQ_DIM}_{panel.name}")
            if dim in coords:
                raise ValueError(f"panel {panel.name!r}: frequency coordinate {dim!r} "
                                 "already exists")
            freq_sets.append((dim, panel.freq_hz))
            coords[dim] = xr.Variable(dim, panel.freq_hz, attrs=dict(_FREQ_ATTRS))
        quantity = _label_attrs(panel.ylabel)
        for curve, values in panel.curves.items():
            name = variable_name(panel.name, curve)
            if name in data_vars or name in coords:
                raise ValueError(f"panel {panel.name!r}, curve {curve!r}: variable name "
                                 f"{name!r} is taken by another curve")
            data_vars[name] = xr.Variable(dim, np.asarray(values), attrs={
                **quantity, "panel": panel.name, "curve": curve,
                "panel_title": panel.title})
    metadata = {
        "study": result.study,
        "panels": {p.name: {"title": p.title, "ylabel": p.ylabel, "curves": list(p.curves)}
                   for p in result.panels},
        **result.metadata,
    }
    return xr.Dataset(data_vars, coords, attrs=dataset_attrs(metadata, title=result.study))


def _column_attrs(name: str, doc: str | None, pressure_reference_pa: float | None
                  ) -> dict[str, str]:
    attrs = {"long_name": doc or name.replace("_", " ")}
    unit = next((u for suffix, u in _UNIT_SUFFIXES if name.endswith(suffix)), None)
    if unit is not None:
        attrs["units"] = unit
    if unit == "dB":
        if name.endswith("_accel_db"):
            attrs["reference"] = ACCELERATION_REFERENCE_TEXT
        elif name == "lw_db" or name.endswith(("_lw_db", "_power_db")):
            attrs["reference"] = SOUND_POWER_REFERENCE_TEXT
        elif name.endswith("_spl_db") and pressure_reference_pa is not None:
            attrs["reference"] = f"{format_value(pressure_reference_pa)} Pa"
    return attrs


def columns_dataset(freq_hz: ArrayLike, columns: Mapping[str, ArrayLike], *,
                    column_doc: Mapping[str, str] | None = None,
                    metadata: Mapping[str, Any] | None = None,
                    title: str | None = None) -> xr.Dataset:
    """A table of columns against frequency as a dataset (the case-file results).

    Parameters
    ----------
    freq_hz : array_like
        Frequencies, Hz, 1-D: the coordinate ``freq_hz``.
    columns : mapping of str to array_like
        Column name to values at ``freq_hz`` (real or complex). Names become variable
        names through :func:`variable_name`; a changed name keeps the original in the
        attribute ``column``.
    column_doc : mapping of str to str, optional
        Column name to a description, the variable's ``long_name``; default
        ``metadata["columns"]`` if present (what :mod:`vibroacoustic.case` records), else
        the name with spaces.
    metadata : mapping, optional
        Nested metadata, stored as ``metadata_json``. Its
        ``metadata["conventions"]["pressure_reference_pa"]``, if present, is the
        ``reference`` of ``*_spl_db`` columns.
    title : str, optional
        The ``title`` attribute; default ``metadata["case"]["name"]`` if present.

    Notes
    -----
    ``units`` follow the name's suffix: ``_w`` W, ``_db`` dB, ``_ms2`` m/s^2, ``_pa`` Pa;
    a column with another suffix gets no ``units``. A ``_db`` column's ``reference`` is
    ``1e-6 m/s^2`` for ``*_accel_db``, ``1e-12 W`` for ``lw_db``, ``*_lw_db`` and
    ``*_power_db``, and the pressure reference for ``*_spl_db`` where the metadata give it.

    Raises
    ------
    ValueError
        If ``freq_hz`` is not 1-D and non-empty, a column name is not a non-empty string or
        two names map to one variable, or a column is not 1-D with the length of
        ``freq_hz`` (the message names the column and both lengths).
    """
    freq = np.asarray(freq_hz, dtype=float)
    if freq.ndim != 1 or freq.size == 0:
        raise ValueError(f"freq_hz.shape={freq.shape} is not allowed: must be 1-D, non-empty")
    meta = dict(metadata or {})
    if column_doc is None and isinstance(meta.get("columns"), Mapping):
        column_doc = meta["columns"]
    conventions = meta.get("conventions")
    p_ref = conventions.get("pressure_reference_pa") if isinstance(conventions, Mapping) \
        else None
    data_vars: dict[str, xr.Variable] = {}
    for column, values in columns.items():
        if not isinstance(column, str) or not column:
            raise ValueError(f"column name {column!r} is not allowed: must be a non-empty str")
        arr = np.asarray(values)
        if arr.ndim != 1:
            raise ValueError(f"column {column!r} has shape {arr.shape}, freq_hz has length "
                             f"{freq.shape[0]}: a column must be 1-D")
        if arr.shape[0] != freq.shape[0]:
            raise ValueError(f"column {column!r} has length {arr.shape[0]}, freq_hz has "
                             f"length {freq.shape[0]}")
        name = variable_name(column)
        if name in data_vars or name == FREQ_DIM:
            raise ValueError(f"column {column!r}: variable name {name!r} is taken")
        attrs = _column_attrs(column, (column_doc or {}).get(column), p_ref)
        if name != column:
            attrs["column"] = column
        data_vars[name] = xr.Variable(FREQ_DIM, arr, attrs=attrs)
    if title is None:
        case = meta.get("case")
        title = case.get("name") if isinstance(case, Mapping) and case.get("name") else \
            "vibroacoustic case results"
    coords = {FREQ_DIM: xr.Variable(FREQ_DIM, freq, attrs=dict(_FREQ_ATTRS))}
    return xr.Dataset(data_vars, coords, attrs=dataset_attrs(meta, title=str(title)))
