"""Fail before meshing: the fluid's lower bounds hold on real meshes, and a model that cannot
be factorised on this machine is refused before gmsh runs.

Exact reference: the counts of the mesh gmsh makes for the coarse glider in water (its
fluid and PML tetrahedra and the nodes of their quadratic elements). The estimate is a
lower bound by construction (module docstring of ``vibroacoustic.models.size_estimate``);
measured on this mesh it is 0.68 of the tetrahedra and 0.60 of the unknowns. The test
asks for at most 1 (a bound) and at least 0.3 (a bound that says something: an estimate
ten times too low would let a user wait for a mesher it should have refused).
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

import geometry.cache
from geometry import FluidDomain, GliderGeometry, cached_glider_mesh, names
from geometry.sizing import sizing_preset
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.mesh import load_mesh
from vibroacoustic.models.glider import GliderSweep
from vibroacoustic.models.size_estimate import check_fluid_size, fluid_size_estimate

GIB = 2 ** 30


def test_the_bound_holds_on_the_coarse_glider_in_water():
    glider, fluid, sizing = GliderGeometry(), FluidDomain(WATER), sizing_preset("coarse")
    estimate = fluid_size_estimate(glider, fluid, sizing)
    mesh = load_mesh(cached_glider_mesh(glider, fluid=fluid, sizing=sizing))
    elements = np.concatenate([mesh.subdomains[names.FLUID], mesh.subdomains[names.PML]])
    # quadratic pressure: one unknown per vertex and per edge of the fluid's elements
    nodes = np.unique(mesh.t[:, elements]).size + np.unique(mesh.t2e[:, elements]).size
    assert 0.3 * elements.size <= estimate.tetrahedra <= elements.size
    assert 0.3 * nodes <= estimate.unknowns <= nodes


def test_a_domain_too_large_for_this_machine_is_refused_before_meshing(monkeypatch):
    """Air at 2 kHz in a 5 m sphere: at least 9e7 unknowns, some 16 TiB to factorise."""
    def no_meshing(*args, **kwargs):
        raise AssertionError("gmsh was started")

    monkeypatch.setattr(geometry.cache, "cached_glider_mesh", no_meshing)
    with pytest.raises(ValueError) as caught:
        GliderSweep(("none",), medium="air", sizing="default",
                    fluid_domain=FluidDomain(AIR, radius=5.0))
    message = str(caught.value)
    assert message.startswith("fluid_domain=FluidDomain(") and "radius=5.0" in message
    assert "is not allowed with sizing=" in message and "GiB available" in message


def test_a_model_beyond_the_memory_warns_that_it_runs_out_of_core(caplog):
    glider, fluid, sizing = GliderGeometry(), FluidDomain(WATER), sizing_preset("coarse")
    need = fluid_size_estimate(glider, fluid, sizing).factorization_bytes
    with caplog.at_level(logging.WARNING, logger="vibroacoustic.models.size_estimate"):
        check_fluid_size(glider, fluid, sizing, memory_bytes=need // 2, disk_bytes=need)
    assert "will run out of core" in caplog.text
    with pytest.raises(ValueError, match="free for out-of-core factors"):
        check_fluid_size(glider, fluid, sizing, memory_bytes=need // 2, disk_bytes=need // 4)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="vibroacoustic.models.size_estimate"):
        check_fluid_size(glider, fluid, sizing, memory_bytes=4 * GIB, disk_bytes=0)
    assert caplog.text == ""  # 0.09 GiB: in core, nothing to say
