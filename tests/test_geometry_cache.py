"""The on-disk mesh cache: hits, misses, keys, atomic files."""

from __future__ import annotations

import json
import os

import gmsh
import pytest

from geometry.cache import cached_mesh, cached_ring_mesh, mesh_cache_key
from geometry.rings import RingGeometry

RING = RingGeometry(0.05, 0.01, 0.02)


def test_second_call_is_a_hit(tmp_path):
    """The same parameters return the same file without rebuilding (its mtime is kept)."""
    a = cached_ring_mesh(RING, mesh_size=0.01, element_order=1, cache_dir=tmp_path)
    mtime = a.stat().st_mtime_ns
    b = cached_ring_mesh(RING, mesh_size=0.01, element_order=1, cache_dir=tmp_path)
    assert a == b and b.stat().st_mtime_ns == mtime
    meta = json.loads(a.with_suffix(".json").read_text())
    assert meta["gmsh"] == gmsh.__version__


def test_changed_parameter_is_a_miss(tmp_path):
    """Any parameter change, however small, gives another entry."""
    a = cached_ring_mesh(RING, mesh_size=0.01, element_order=1, cache_dir=tmp_path)
    b = cached_ring_mesh(RingGeometry(0.05, 0.0100001, 0.02), mesh_size=0.01,
                         element_order=1, cache_dir=tmp_path)
    assert a != b and a.exists() and b.exists()


def test_key_depends_on_gmsh_version(monkeypatch):
    """The key changes with the gmsh version (a new gmsh may mesh differently)."""
    k1 = mesh_cache_key("ring", {"x": 1.0})
    monkeypatch.setattr(gmsh, "__version__", "0.0.0")
    assert mesh_cache_key("ring", {"x": 1.0}) != k1


def test_failed_build_leaves_no_entry(tmp_path):
    """A build that raises leaves neither a .msh nor a .json behind."""

    def broken(path):
        raise RuntimeError("boom")

    try:
        cached_mesh("broken", {"a": 1}, broken, tmp_path)
    except RuntimeError:
        pass
    assert list(tmp_path.iterdir()) == []


def test_structure_mesh_ignores_fluid_sizing(tmp_path):
    """Without a fluid, the fluid and PML sizing fields do not change the mesh: the same
    cache entry is returned (one build)."""
    from geometry.cache import cached_glider_mesh
    from geometry.glider import GliderGeometry
    from geometry.sizing import PRESETS

    coarse = PRESETS["coarse"]
    other = coarse.with_(fluid_max_size=0.3, pml_layers=2)
    g = GliderGeometry()
    first = cached_glider_mesh(g, fluid=None, sizing=coarse, cache_dir=tmp_path)
    assert cached_glider_mesh(g, fluid=None, sizing=other, cache_dir=tmp_path) == first
    assert len(list(tmp_path.glob("*.msh"))) == 1


def test_atomic_path_renames_on_success_with_the_usual_permissions(tmp_path):
    """The block writes a temporary file beside the target (named with the target's
    extension, for writers that pick the format from it); on success it replaces the
    target with mode 0o666 & ~umask, and nothing else is left in the folder."""
    from geometry._files import atomic_path

    target = tmp_path / "sub" / "mesh.msh"
    with atomic_path(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.endswith(".tmp.msh")
        tmp.write_text("new")
    assert target.read_text() == "new"
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
    assert os.listdir(target.parent) == ["mesh.msh"]


def test_atomic_write_failure_keeps_the_old_file(tmp_path):
    """A block that raises leaves the old content and no temporary file; the result
    writers' atomic_write is this one."""
    from geometry._files import atomic_write
    from vibroacoustic import results

    assert results.atomic_write is atomic_write
    target = tmp_path / "meta.json"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="crash"):
        with atomic_write(target) as handle:
            handle.write("half")
            raise RuntimeError("crash")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["meta.json"]
    with atomic_write(target, "wb") as handle:
        handle.write(b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
