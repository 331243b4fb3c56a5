"""Regression of the coarse glider against stored values (tests/regression/glider_coarse.json).

The stored file is written by ``python3 tests/regression/regenerate_glider.py`` (its
docstring says when to regenerate it: any change of the coarse mesh preset, the glider
geometry, the materials or gmsh). One fixture runs the same sweeps as the script: the
coarse glider in vacuo and in water, all three configurations, at 300 and 1000 Hz, for the
paper's model (undamped, all aluminium, axial drive, mean |a|; taken from the sweeps of
tests/test_glider_claims.py, which solve the same coarse glider at 300 and 1000 Hz among
others) and the package's default (damped, neutrally buoyant, drives x, y, z as three
right-hand sides, RMS acceleration): 12 factorisations of 26.5 k and 44.4 k unknowns of
its own.
The paper's values were measured before the damping, the drives and the buoyancy were
added, and the paper's options still reproduce them: the new options change nothing when
they are set to the paper's. The water values were regenerated for the PML's coordinate
map (docs/pml.md) and the outgoing-wave power (docs/low_frequency_power.md): wing levels in
water moved by at most 0.031 dB, sound power levels by up to 1.2 dB; in vacuo nothing moved.

Tolerances, and why:

* DOF counts: exact. The mesh is deterministic for a given preset, geometry and gmsh
  version (gmsh meshes with one thread, cache format 2); any change of the preset
  (element sizes, curvature, PML layers) or of the mesh builder changes them.
* Mesh preset: the stored ``sizing`` must equal today's ``coarse`` preset field by field,
  so a preset change fails here first, with a message that says to regenerate.
* Levels: 1e-3 dB (1.2e-4 relative in amplitude, 2.3e-4 in power). The round-off of a
  backward-stable LU solve (MUMPS or SuperLU, any BLAS) is about the condition number
  times 1e-16; the frequencies are off resonance, and the dipole-like power at 300 Hz in
  water (``ka = 0.14``) amplifies relative errors by about ``2/(ka)^3 ~ 700``, which
  still leaves 1e-3 dB orders of magnitude above round-off. A mesh change moves the
  levels far more: the last change of the coarse preset (fluid elements capped at
  0.14 m, 35.1 k -> 44.3 k unknowns in water) moved the single-stage insertion loss at
  500 Hz in water by 1.0 dB (-22.1 -> -21.1 dB), and merely rebuilding the same preset
  with single-threaded gmsh (cache format 2: 26 463 -> 26 547 unknowns in vacuo) moved
  the single-stage wing level at 1000 Hz in vacuo by 0.66 dB (50.09 -> 50.75 dB).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from geometry.sizing import sizing_preset
from regression.once import once_per_session
from regression.regenerate_glider import (FREQUENCIES_HZ, MEDIA, MODELS, REGRESSION_FILE,
                                         SIZING, levels, measure)
from test_glider_claims import runs_of_the_paper_model

#: One worker runs the tests that share the paper glider's sweeps (computed once per
#: session, tests/regression/once.py): the other worker is not left waiting for them.
pytestmark = pytest.mark.xdist_group("paper_glider_sweeps")

LEVEL_TOLERANCE_DB = 1e-3


@pytest.fixture(scope="module")
def stored():
    return json.loads(REGRESSION_FILE.read_text())


@pytest.fixture(scope="module")
def fresh(request):
    """The default model measured here; the paper's read from the claim tests' sweeps of
    the same coarse glider (direct solves at frequencies that include 300 and 1000 Hz:
    the same solves as the script's), so that they are not solved twice."""
    # once for the session, also when xdist sends these tests to both workers
    out = once_per_session(request, "glider_regression", lambda: measure(
        FREQUENCIES_HZ, MEDIA, SIZING, models={"default": MODELS["default"]}))
    paper = runs_of_the_paper_model(request)
    out["models"]["paper"] = {"media": {m: levels(paper[m]) for m in MEDIA}}
    return out


def test_stored_file_matches_the_script_and_preset(stored):
    """The stored values are for this script's frequencies and today's coarse preset;
    otherwise regenerate them (``python3 tests/regression/regenerate_glider.py``)."""
    assert stored["frequencies_hz"] == list(FREQUENCIES_HZ)
    for entry in stored["models"].values():
        assert sorted(entry["media"]) == sorted(MEDIA)
    current = dataclasses.asdict(sizing_preset(SIZING))
    assert stored["sizing"] == current, (
        "the coarse mesh preset changed since glider_coarse.json was written: regenerate "
        "it with python3 tests/regression/regenerate_glider.py")
    for key in ("written_utc", "versions", "solver"):
        assert stored[key]


def test_stored_file_has_the_script_models(stored):
    assert {m: e["options"] for m, e in stored["models"].items()} == {
        m: {k: list(v) if isinstance(v, tuple) else v for k, v in o.items()}
        for m, o in MODELS.items()}


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("medium", MEDIA)
def test_dof_counts(stored, fresh, model, medium):
    assert (fresh["models"][model]["media"][medium]["dofs"]
            == stored["models"][model]["media"][medium]["dofs"])


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("medium", MEDIA)
@pytest.mark.parametrize("quantity", ["acceleration_level_db", "sound_power_level_db"])
def test_levels(stored, fresh, model, medium, quantity):
    got_medium = fresh["models"][model]["media"][medium]
    if medium == "vacuum" and quantity == "sound_power_level_db":
        assert quantity not in got_medium  # nothing radiates in vacuo
        return
    want = stored["models"][model]["media"][medium][quantity]
    got = got_medium[quantity]
    assert sorted(got) == sorted(want)
    for drive in want:
        assert sorted(got[drive]) == sorted(want[drive])
        for configuration in want[drive]:
            np.testing.assert_allclose(got[drive][configuration], want[drive][configuration],
                                       rtol=0, atol=LEVEL_TOLERANCE_DB,
                                       err_msg=f"{model}, {quantity}, {medium}, drive "
                                               f"{drive}, {configuration}")
