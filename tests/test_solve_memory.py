"""The memory probe (vibroacoustic.solve.memory): each source in its order of preference,
the fallbacks when psutil is missing, and that the solver choice sizes against it.

psutil, /proc/meminfo and sysconf are replaced by fakes with fixed numbers where the value
is compared, since the real available memory changes from one call to the next.
"""

import os
import sys
import types

import pytest
import scipy.sparse as sp

from vibroacoustic.solve import memory
from vibroacoustic.solve.iterative import available_memory_bytes as iterative_probe
from vibroacoustic.solve.iterative import choose_solver


def _fake_psutil(available):
    return types.SimpleNamespace(
        virtual_memory=lambda: types.SimpleNamespace(available=available))


@pytest.fixture
def no_psutil(monkeypatch):
    """``import psutil`` raises ImportError (a None entry in sys.modules does that)."""
    monkeypatch.setitem(sys.modules, "psutil", None)


def test_returns_positive_int():
    value = memory.available_memory_bytes()
    assert isinstance(value, int) and value > 0


def test_one_probe_for_the_iterative_path():
    assert iterative_probe is memory.available_memory_bytes
    assert memory.__all__ == ["available_memory_bytes", "out_of_core_folder",
                              "out_of_core_free_bytes", "release_freed_memory"]


def test_out_of_core_folder_follows_mumps(monkeypatch, tmp_path):
    """MUMPS writes its out-of-core factors to $MUMPS_OOC_TMPDIR, else /tmp; the free
    space reported is that folder's."""
    import shutil

    monkeypatch.delenv("MUMPS_OOC_TMPDIR", raising=False)
    assert memory.out_of_core_folder() == "/tmp"
    monkeypatch.setenv("MUMPS_OOC_TMPDIR", str(tmp_path))
    assert memory.out_of_core_folder() == str(tmp_path)
    free = memory.out_of_core_free_bytes()
    assert abs(free - shutil.disk_usage(tmp_path).free) < 2 ** 30  # other writers
    monkeypatch.setenv("MUMPS_OOC_TMPDIR", str(tmp_path / "missing"))
    assert memory.out_of_core_free_bytes() == 0


def test_psutil_first(monkeypatch):
    monkeypatch.setitem(sys.modules, "psutil", _fake_psutil(12_345_678))
    assert memory.available_memory_bytes() == 12_345_678


def test_meminfo_without_psutil(no_psutil, monkeypatch, tmp_path):
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       16000000 kB\nMemFree:         1000000 kB\n"
                       "MemAvailable:    8000000 kB\nBuffers:          100 kB\n")
    monkeypatch.setattr(memory, "_MEMINFO_PATH", str(meminfo))
    assert memory.available_memory_bytes() == 8_000_000 * 1024


@pytest.mark.skipif(not os.path.exists("/proc/meminfo"), reason="Linux /proc/meminfo only")
def test_real_meminfo_without_psutil(no_psutil):
    value = memory.available_memory_bytes()
    assert isinstance(value, int) and value > 0


def test_sysconf_without_psutil_and_meminfo(no_psutil, monkeypatch, tmp_path):
    monkeypatch.setattr(memory, "_MEMINFO_PATH", str(tmp_path / "absent"))
    pages = {"SC_AVPHYS_PAGES": 1000, "SC_PAGE_SIZE": 4096}
    monkeypatch.setattr(memory.os, "sysconf", pages.__getitem__)
    assert memory.available_memory_bytes() == 4_096_000


def test_meminfo_without_the_line_falls_back(no_psutil, monkeypatch, tmp_path):
    """A kernel older than 3.14 has no MemAvailable: the free pages are used."""
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       16000000 kB\nMemFree:         1000000 kB\n")
    monkeypatch.setattr(memory, "_MEMINFO_PATH", str(meminfo))
    monkeypatch.setattr(memory.os, "sysconf", {"SC_AVPHYS_PAGES": 3,
                                               "SC_PAGE_SIZE": 4096}.__getitem__)
    assert memory.available_memory_bytes() == 3 * 4096


def test_no_source_raises(no_psutil, monkeypatch, tmp_path):
    monkeypatch.setattr(memory, "_MEMINFO_PATH", str(tmp_path / "absent"))

    def no_sysconf(name):
        raise ValueError(f"unrecognized configuration name {name!r}")

    monkeypatch.setattr(memory.os, "sysconf", no_sysconf)
    with pytest.raises(RuntimeError, match="could not be determined.*install psutil"):
        memory.available_memory_bytes()


def test_choose_solver_sizes_against_the_probe(monkeypatch):
    monkeypatch.setitem(sys.modules, "psutil", _fake_psutil(10**12))
    choice = choose_solver(sp.identity(10, format="csr"))
    assert choice.memory_bytes == 10**12 and choice.kind == "direct"


def _resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not sys.platform.startswith("linux") or os.uname().machine != "x86_64",
                    reason="glibc's malloc_trim and /proc/self/statm: Linux only")
def test_release_freed_memory_returns_the_heap_to_the_system():
    """The heap pages freed by many medium-sized arrays go back to the system.

    64 KiB arrays lie below glibc's mmap threshold (128 KiB), so they come from the heap.
    The test frees every other one of 4,000 arrays (250 MiB), so the heap top cannot shrink
    by itself. The freed half's pages (125 MiB) are resident until ``malloc_trim``; the test
    asks for 60 MiB back, half of what the trim should return, since the interpreter may
    reuse some freed chunks before the call.
    """
    import numpy as np

    chunks = [np.ones(8192) for _ in range(4000)]  # 8192 float64 = 64 KiB each
    del chunks[::2]
    before = _resident_bytes()
    assert memory.release_freed_memory()
    assert before - _resident_bytes() > 60 * 2**20
    assert len(chunks) == 2000  # still alive: only the freed half went back


def test_release_freed_memory_without_malloc_trim(monkeypatch):
    """A C library without malloc_trim (macOS, musl) is not an error: it returns False."""
    monkeypatch.setattr(memory.ctypes, "CDLL", lambda name: types.SimpleNamespace())
    assert memory.release_freed_memory() is False
