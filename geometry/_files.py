"""Atomic file writes: a temporary file beside the target, renamed onto it on success.

A reader (or a concurrent writer) then sees either the old file or the complete new one,
never a half-written one, and a crash leaves no temporary file behind. The rename is
atomic because the temporary file lies in the target's own folder (same file system).
Every writer of the project goes through here: mesh files (:mod:`geometry._gmsh`), the
mesh cache's sidecars (:mod:`geometry.cache`) and result files
(:func:`vibroacoustic.results.atomic_write` is :func:`atomic_write`).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_path", "atomic_write"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike[str], *, suffix: str | None = None
                ) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    The temporary file exists (empty) when the block starts; the block writes it under
    that name. When the block succeeds the file is flushed to disk, given the usual
    permissions ``0o666 & ~umask`` (a temporary file starts as ``0o600``) and renamed
    onto ``target``; when the block raises it is removed and ``target`` is untouched.

    Parameters
    ----------
    target : path-like
        The final file; its folder is created if missing.
    suffix : str, optional
        End of the temporary name ``.<target name>.<random><suffix>``. The default,
        ``.tmp`` and the target's own extension (``.tmp.msh`` for ``mesh.msh``), suits
        writers that pick the format from the name (gmsh, meshio, matplotlib).

    Yields
    ------
    pathlib.Path
        The temporary file.
    """
    final = Path(target)
    final.parent.mkdir(parents=True, exist_ok=True)
    if suffix is None:
        suffix = ".tmp" + final.suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=suffix, dir=final.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        _fsync(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; rename it onto ``path`` when the block
    succeeds (:func:`atomic_path`).

    Parameters
    ----------
    path : path-like
        The final file.
    mode : str, optional
        :func:`open` mode of the temporary file: ``"w"`` (text, default) or ``"wb"``.

    Yields
    ------
    file object
        The open temporary file; it is closed before the rename.
    """
    with atomic_path(path, suffix=".tmp") as tmp, open(tmp, mode) as handle:
        yield handle
