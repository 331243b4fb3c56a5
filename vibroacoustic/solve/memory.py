"""How much memory this process may still allocate: the one probe the solvers size against.

:func:`available_memory_bytes` is the budget :func:`vibroacoustic.solve.iterative.choose_solver`
compares the estimated factorisation memory with, and the budget a sweep sizes its
factorisations against.

What it counts
--------------
The memory the operating system can hand out now without swapping: free pages plus the
page cache and reclaimable kernel memory it can drop. It is read from, in this order,

1. ``psutil.virtual_memory().available`` where psutil is installed;
2. ``MemAvailable`` of ``/proc/meminfo`` (Linux; the kernel's own estimate, the number
   psutil reports on Linux);
3. ``os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")``: free pages only, a
   lower bound (the page cache is not counted).

It counts the whole machine: a memory limit of a container (cgroup) or of ``ulimit`` is not
taken into account.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import logging
import os

__all__ = ["available_memory_bytes", "out_of_core_folder", "out_of_core_free_bytes",
           "release_freed_memory"]

logger = logging.getLogger(__name__)

#: The Linux file with the kernel's estimate of the available memory (line ``MemAvailable``).
_MEMINFO_PATH = "/proc/meminfo"


def _from_psutil() -> int | None:
    try:
        import psutil
    except ImportError:
        return None
    return int(psutil.virtual_memory().available)


def _from_meminfo(path: str) -> int | None:
    """``MemAvailable`` of a ``/proc/meminfo`` file in bytes, or None if it has none."""
    try:
        with open(path, encoding="ascii") as f:
            for line in f:
                key, _, rest = line.partition(":")
                if key == "MemAvailable":
                    value, *unit = rest.split()
                    scale = 1024 if unit == ["kB"] else 1
                    return int(value) * scale
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return None


def _from_sysconf() -> int | None:
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # no sysconf (Windows) or no such name
        return None


def available_memory_bytes() -> int:
    """Memory available to this process now, bytes.

    psutil's ``virtual_memory().available`` where psutil is installed, else the kernel's
    ``MemAvailable`` (Linux), else the free pages from ``sysconf`` (a lower bound); see the
    module docstring for what each counts.

    Returns
    -------
    int
        Bytes, > 0.

    Raises
    ------
    RuntimeError
        If none of the three sources gives a positive number (e.g. Windows without
        psutil); the message says which were tried.
    """
    for source, probe in (("psutil", _from_psutil),
                          (_MEMINFO_PATH, lambda: _from_meminfo(_MEMINFO_PATH)),
                          ("sysconf", _from_sysconf)):
        value = probe()
        if value is not None and value > 0:
            logger.debug("available memory %d bytes (from %s)", value, source)
            return value
    raise RuntimeError("the available memory could not be determined: psutil is not "
                       f"installed, {_MEMINFO_PATH} has no MemAvailable line and "
                       "os.sysconf('SC_AVPHYS_PAGES') is not available; install psutil or "
                       "pass the memory budget explicitly (e.g. choose_solver(..., "
                       "memory_bytes=...))")


def out_of_core_folder() -> str:
    """Where MUMPS writes out-of-core factors: ``$MUMPS_OOC_TMPDIR``, else ``/tmp``
    (:class:`~vibroacoustic.solve.direct.MumpsFactorization`)."""
    return os.environ.get("MUMPS_OOC_TMPDIR") or "/tmp"


def out_of_core_free_bytes() -> int:
    """Free disk space of :func:`out_of_core_folder`, bytes (0 if it cannot be read)."""
    import shutil

    try:
        return int(shutil.disk_usage(out_of_core_folder()).free)
    except OSError:
        return 0


def release_freed_memory() -> bool:
    """Collect garbage and hand the C heap's freed pages back to the operating system.

    Assembly allocates and frees many medium-sized arrays (element matrices, triplets), which
    glibc takes from its heap and keeps there once freed. A factorisation's workspace is one
    large allocation that glibc maps afresh, so it cannot reuse those pages: without this
    call they count twice at the peak. Measured on the coarse glider's finest air band
    (239,655 unknowns, one configuration): 6.8 GiB resident after the set-up, 4.3 GiB after
    this call; the band's peak fell from 11.5 to 10.4 GiB, and what the two bands before it
    left resident from 5.5 to 0.2 GiB.

    Returns
    -------
    bool
        Whether memory was handed back: ``False`` where the C library has no
        ``malloc_trim`` (not glibc: macOS, Windows, musl) or had nothing to return.
    """
    gc.collect()
    try:
        trim = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return False
    trim.argtypes = [ctypes.c_size_t]
    return bool(trim(0))
