"""PNG rendering of a mesh's surfaces."""

from __future__ import annotations

import pytest

from geometry import names
from geometry.render import render_mesh_png
from geometry.rings import RingGeometry, build_ring_mesh


def test_renders_a_png(tmp_path):
    """The output is a non-trivial PNG (signature bytes, > 10 kB for two 3-D views)."""
    msh = build_ring_mesh(tmp_path / "c.msh", RingGeometry(0.05, 0.01, 0.02, 0.5), mesh_size=0.01)
    png = render_mesh_png(msh, tmp_path / "c.png")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_unknown_group(tmp_path):
    """Asking for a group the file lacks names it."""
    msh = build_ring_mesh(tmp_path / "o.msh", RingGeometry(0.05, 0.01, 0.02), mesh_size=0.01)
    with pytest.raises(ValueError, match=names.WET_SURFACE):
        render_mesh_png(msh, tmp_path / "o.png", groups=[names.WET_SURFACE])
