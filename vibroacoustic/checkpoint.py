"""Checkpoints for long runs: each finished task's result on disk, written atomically.

A :class:`CheckpointStore` is a folder::

    FOLDER/manifest.json        format, version and the run's fingerprint
    FOLDER/results/<key>.npz    one finished task: its arrays and its JSON metadata

Every file is written to a temporary name beside its final one and renamed onto it
(:func:`vibroacoustic.results.atomic_write`), so a run killed at any moment leaves either
the whole result of a task or none of it. A result file damaged afterwards (a disk fault,
a copy cut short) is moved aside when it is read (:meth:`CheckpointStore.get`) and its
task runs again.

The *fingerprint* is a SHA-256 of everything that decides the results (operator data,
right-hand side, frequencies, parameters; :func:`fingerprint`, defined in
:mod:`vibroacoustic.fingerprints` and importable from here). It is written in the
manifest when the store is created. A store opened again with another fingerprint refuses
to hand out the old results (:class:`CheckpointMismatchError`, naming both) unless it is
opened with ``overwrite=True``, which discards them.

Results are mappings of names to values. NumPy arrays and NumPy scalars are stored with
``numpy.save`` and come back bit for bit, with their dtype and shape; every other value
must be JSON-serialisable and comes back as JSON gives it (tuples as lists).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import logging
import os
import re
import shutil
import zipfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .fingerprints import FINGERPRINT_OMEGAS, FINGERPRINT_VERSION, fingerprint
from .results import atomic_write

__all__ = [
    "CHECKPOINT_FORMAT",
    "FINGERPRINT_OMEGAS",
    "FINGERPRINT_VERSION",
    "CheckpointMismatchError",
    "CheckpointStore",
    "fingerprint",
]

logger = logging.getLogger(__name__)

#: Format name and version written in every manifest.
CHECKPOINT_FORMAT = ("vibroacoustic-checkpoint", 1)

_KEY_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.=+-]{0,199}")
_META_MEMBER = "__meta__"


class CheckpointMismatchError(ValueError):
    """A checkpoint folder holds results of a run with other inputs (another fingerprint)."""


def _utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


class CheckpointStore:
    """Finished task results of one run, in a folder, keyed by name.

    Parameters
    ----------
    folder : path
        Created if missing.
    fingerprint : str
        The run's inputs (see :func:`fingerprint`); non-empty.
    overwrite : bool, optional
        When the folder holds results of a run with another fingerprint, discard them
        instead of raising :class:`CheckpointMismatchError`.
    info : mapping, optional
        JSON-serialisable description of the run, written in a new manifest (e.g. the
        number of frequencies); never compared.

    Raises
    ------
    CheckpointMismatchError
        The folder belongs to a run with another fingerprint (and ``overwrite`` is false),
        or it holds results without a manifest.

    Examples
    --------
    >>> store = CheckpointStore(tmp_path, fingerprint(operator, rhs=b))  # doctest: +SKIP
    >>> if not store.done("chunk-0003"):                                 # doctest: +SKIP
    ...     store.save("chunk-0003", {"x": x, "factor_time_s": 1.2})
    """

    def __init__(self, folder: str | os.PathLike[str], fingerprint: str, *,
                 overwrite: bool = False, info: Mapping[str, Any] | None = None) -> None:
        if not isinstance(fingerprint, str) or not fingerprint.strip():
            raise ValueError(f"fingerprint={fingerprint!r} is not allowed: must be a non-empty "
                             "string (see vibroacoustic.checkpoint.fingerprint)")
        self.folder = Path(folder)
        self.fingerprint = fingerprint
        self._results = self.folder / "results"
        self._manifest_path = self.folder / "manifest.json"
        self.folder.mkdir(parents=True, exist_ok=True)
        manifest = self._read_manifest()
        stale = manifest is None and any(True for _ in self._result_files())
        if (manifest is not None and manifest.get("fingerprint") != fingerprint) or stale:
            old = None if manifest is None else manifest.get("fingerprint")
            if not overwrite:
                what = (f"fingerprint {old!r}" if manifest is not None
                        else "no manifest (unknown fingerprint)")
                raise CheckpointMismatchError(
                    f"checkpoint folder {str(self.folder)!r} holds results of a run with {what}; "
                    f"this run has fingerprint {fingerprint!r}: its inputs differ, so those "
                    "results cannot be reused. Use another folder, delete this one, or open "
                    "the store with overwrite=True to discard them"
                )
            logger.warning("discarding checkpoint results in %s (fingerprint %s, now %s)",
                           self.folder, old, fingerprint)
            # results first, manifest last: a crash in between leaves the old, consistent state
            with contextlib.suppress(FileNotFoundError):
                shutil.rmtree(self._results)
            manifest = None
        self._results.mkdir(exist_ok=True)
        if manifest is None:
            self.manifest = {
                "format": CHECKPOINT_FORMAT[0],
                "format_version": CHECKPOINT_FORMAT[1],
                "fingerprint": fingerprint,
                "created_utc": _utc_now(),
                "info": dict(info or {}),
            }
            with atomic_write(self._manifest_path) as handle:
                json.dump(self.manifest, handle, indent=2)
                handle.write("\n")
        else:
            self.manifest = manifest

    # ---------------------------------------------------------------- manifest, files

    def _read_manifest(self) -> dict[str, Any] | None:
        if not self._manifest_path.exists():
            return None
        try:
            manifest = json.loads(self._manifest_path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise CheckpointMismatchError(
                f"checkpoint manifest {str(self._manifest_path)!r} cannot be read ({err}): "
                "delete the folder or open the store with overwrite=True"
            ) from err
        if (not isinstance(manifest, dict)
                or manifest.get("format") != CHECKPOINT_FORMAT[0]
                or manifest.get("format_version") != CHECKPOINT_FORMAT[1]):
            raise CheckpointMismatchError(
                f"{str(self._manifest_path)!r} is not a {CHECKPOINT_FORMAT[0]} manifest of "
                f"version {CHECKPOINT_FORMAT[1]}: delete the folder or open the store with "
                "overwrite=True"
            )
        return manifest

    def _result_files(self) -> Iterator[Path]:
        if not self._results.is_dir():
            return iter(())
        return (p for p in self._results.glob("*.npz") if not p.name.startswith("."))

    @staticmethod
    def _check_key(key: object) -> str:
        if not isinstance(key, str) or not _KEY_PATTERN.fullmatch(key):
            raise ValueError(
                f"key={key!r} is not allowed: must be a string of 1 to 200 letters, digits "
                "and _ . = + -, not starting with . = + or -"
            )
        return key

    def _path(self, key: str) -> Path:
        return self._results / f"{self._check_key(key)}.npz"

    # ---------------------------------------------------------------- public API

    def done(self, key: str) -> bool:
        """Whether a result is stored under ``key``."""
        return self._path(key).exists()

    def __contains__(self, key: object) -> bool:
        return isinstance(key, str) and bool(_KEY_PATTERN.fullmatch(key)) and self.done(key)

    def keys(self) -> list[str]:
        """Keys of the stored results, sorted."""
        return sorted(p.stem for p in self._result_files())

    def __len__(self) -> int:
        return len(self.keys())

    def save(self, key: str, result: Mapping[str, Any]) -> None:
        """Store ``result`` under ``key`` atomically (replacing any earlier one).

        Parameters
        ----------
        key : str
            Letters, digits and ``_ . = + -``; at most 200 characters.
        result : mapping of str to value
            NumPy arrays and scalars (not of object dtype) and JSON-serialisable values.
        """
        path = self._path(key)
        if not isinstance(result, Mapping):
            raise ValueError(f"result for key {key!r} of type {type(result).__name__} is not "
                             "allowed: must be a mapping of names to arrays or JSON values")
        arrays: dict[str, np.ndarray] = {}
        array_names: dict[str, str] = {}
        scalar_names: list[str] = []
        values: dict[str, Any] = {}
        for name, value in result.items():
            if not isinstance(name, str):
                raise ValueError(f"result name {name!r} for key {key!r} is not allowed: "
                                 "must be a string")
            if isinstance(value, np.ndarray | np.generic):
                arr = np.asarray(value)
                if arr.dtype.hasobject:
                    raise ValueError(f"result {name!r} for key {key!r} has dtype object: not "
                                     "allowed, must be numeric, boolean or fixed-width text")
                member = f"a{len(arrays)}"
                arrays[member] = arr
                array_names[member] = name
                if isinstance(value, np.generic):
                    scalar_names.append(name)
            else:
                values[name] = value
        meta = {"fingerprint": self.fingerprint, "key": key, "saved_utc": _utc_now(),
                "arrays": array_names, "scalars": scalar_names, "values": values}
        try:
            meta_bytes = json.dumps(meta, allow_nan=True).encode()
        except TypeError as err:
            raise ValueError(f"result for key {key!r} is not allowed: its non-array values "
                             f"must be JSON-serialisable ({err})") from err
        arrays[_META_MEMBER] = np.frombuffer(meta_bytes, dtype=np.uint8)
        with atomic_write(path, "wb") as handle:
            # the members are a0, a1, ... and the meta member: none is savez's allow_pickle
            np.savez(handle, **arrays)  # type: ignore[arg-type]

    def load(self, key: str) -> dict[str, Any]:
        """The result stored under ``key`` (arrays bit-identical to those saved).

        Raises
        ------
        KeyError
            Nothing is stored under ``key``.
        CheckpointMismatchError
            The file was written by a run with another fingerprint.
        """
        path = self._path(key)
        if not path.exists():
            raise KeyError(f"no result under key {key!r} in checkpoint {str(self.folder)!r}")
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(data[_META_MEMBER].tobytes().decode())
            if meta.get("fingerprint") != self.fingerprint:
                raise CheckpointMismatchError(
                    f"checkpoint file {str(path)!r} has fingerprint {meta.get('fingerprint')!r}, "
                    f"the store has {self.fingerprint!r}"
                )
            scalars = set(meta["scalars"])
            out: dict[str, Any] = {}
            for member, name in meta["arrays"].items():
                arr = data[member]
                out[name] = arr[()] if name in scalars else arr
        out.update(meta["values"])
        return out

    def get(self, key: str) -> dict[str, Any] | None:
        """The result stored under ``key``, or ``None`` if there is none or its file
        cannot be read.

        A file that cannot be read (truncated, garbled, not an ``.npz`` of this store) is
        moved aside to ``results/.<key>.npz.corrupt`` (replacing an earlier one), with a
        warning that names it and why, so that the task runs again and the run goes on. A
        file of another fingerprint still raises :class:`CheckpointMismatchError`.
        """
        path = self._path(key)
        if not path.exists():
            return None
        try:
            return self.load(key)
        except CheckpointMismatchError:
            raise
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
            aside = path.with_name(f".{path.name}.corrupt")
            os.replace(path, aside)
            logger.warning("checkpoint file %s cannot be read (%s: %s): moved to %s, its "
                           "task runs again", path, type(err).__name__, err, aside.name)
            return None

    def load_many(self, keys: Iterable[str]) -> list[dict[str, Any]]:
        """:meth:`load` for each of ``keys``, in order."""
        return [self.load(k) for k in keys]

    def __repr__(self) -> str:
        return (f"CheckpointStore({str(self.folder)!r}, fingerprint={self.fingerprint[:12]}..., "
                f"results={len(self)})")
