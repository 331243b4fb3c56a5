"""The glider sweep core (:mod:`vibroacoustic.glider_sweep`) on the coarse mesh.

One :class:`GliderSweep` per medium is built once (module fixtures) and run at a few
frequencies: in vacuo at 10, 500 and 1000 Hz (9 solves of 26.6 k unknowns), in water at
50 Hz (``none`` only) and 500 Hz (4 solves of 35.1 k unknowns). Measured on the 2-core
machine (2026-12-12, MUMPS): about 1.4 s per solve in vacuo, 2.6 s in water, 5 s and 9 s
to set the sweeps up.

What is checked, and against what:

* a free body pushed by ``F`` below its first elastic resonance moves rigidly, so the
  wing accelerates at ``F / m`` with ``m = t^T M t`` (``t`` the rigid translation along
  ``x``, ``M`` the configuration's assembled mass): closed form;
* insertion loss of a configuration against itself is 0;
* water adds mass at low frequency (``0 < m_added <`` the displaced water mass);
* the radiated power is positive and finite where the coarse mesh resolves the field;
* the paper's "isolation acts above roughly 400 Hz" and "two stage beats single stage",
  as this model gives them (see the docstrings of those tests for the numbers).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import skfem

from vibroacoustic.glider_sweep import CONFIGURATIONS, GliderSweep
from vibroacoustic.materials import WATER

VACUUM_HZ = (10.0, 500.0, 1000.0)


def _forbid_assembly(*args, **kwargs):
    raise AssertionError("finite-element assembly inside the frequency loop")


@pytest.fixture(scope="module")
def vacuum():
    sweep = GliderSweep(medium="vacuum")
    # The frequency loop must only evaluate, factorise and solve: any form assembly fails.
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(skfem.BilinearForm, "assemble", _forbid_assembly)
        mp.setattr(skfem.LinearForm, "assemble", _forbid_assembly)
        result = sweep.run(VACUUM_HZ, progress=False)
    return sweep, result


@pytest.fixture(scope="module")
def water():
    sweep = GliderSweep(medium="water")
    low = sweep.run([50.0], progress=False, configurations=("none",))
    return sweep, low, sweep.run([500.0], progress=False)


def _index(result, f):
    return int(np.flatnonzero(result.freq_hz == f)[0])


def _rigid_mass(sweep, configuration):
    t = sweep.structure.rigid_body_modes()[:, 0]
    return float(t @ (sweep.structure.mass(sweep.materials[configuration]) @ t))


# --- in vacuo --------------------------------------------------------------------------

@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_free_body_moves_rigidly_at_low_frequency(vacuum, configuration):
    """At 10 Hz the wing accelerates at F / m along x (free rigid body, closed form).

    ``m`` is the configuration's assembled mass (61.31 kg with aluminium rings, 61.04 and
    60.57 kg with one and two rubber rings). Tolerance: the quasi-static correction of the
    lowest elastic mode that the force excites, ``~(f / f_1)^2``: with both rings aluminium
    ``f_1`` is far above 10 Hz (measured error 2e-4: 0.5 % allowed); with rubber rings the
    power module (and battery) bounce on the rings near 100 Hz (the IL is +6.7 / +14 dB
    at 100 Hz), so ``~(10/100)^2 = 1 %`` (measured 0.56 % single, 1.1 % two stage): 3 %
    allowed. Transverse mean measured 6e-4 of ``F/m``.
    """
    sweep, result = vacuum
    i = _index(result, 10.0)
    expected = 1.0 / _rigid_mass(sweep, configuration)  # F = 1 N
    tol = 0.005 if configuration == "none" else 0.03
    a = result.accel_vector[configuration][i]
    assert a[0].real == pytest.approx(expected, rel=tol)
    assert abs(a[0].imag) < 1e-9 * expected  # undamped, in vacuo: real response
    # the transverse mean vanishes by symmetry of the wing pair (mesh asymmetry: 1 %)
    assert np.hypot(abs(a[1]), abs(a[2])) < 0.01 * expected
    assert result.accel[configuration][i] == pytest.approx(expected, rel=tol)


def test_insertion_loss_against_itself_is_zero(vacuum):
    _, result = vacuum
    for c in CONFIGURATIONS:
        np.testing.assert_array_equal(result.insertion_loss_db(c, reference=c), 0.0)


def test_isolation_acts_at_high_frequency_in_vacuo(vacuum):
    """What the model gives for "isolation acts above roughly 400 Hz" (Sec. 4.2).

    Measured on the coarse mesh (IL of the wing acceleration against ``none``):

    ========  =============  ==========
    f (Hz)    single stage   two stage
    ========  =============  ==========
    50        +1.3 dB        +2.6 dB
    500       -22.2 dB       -26.6 dB
    1000      -34.1 dB       -68.1 dB
    ========  =============  ==========

    Below the isolator resonances (near 100 Hz here) the rubber rings amplify, above
    them they isolate, and the two stage beats the single stage. The crossover (IL = 0)
    of this model lies between 50 and 500 Hz; where exactly is measured by the slow
    test below (50 Hz is not run here, to keep the file fast). Asserted: the signs and
    the ordering, with margins of several dB that
    mesh refinement does not close on a response this far from a resonance.
    """
    _, result = vacuum
    i500, i1000 = (_index(result, f) for f in (500.0, 1000.0))
    single = result.insertion_loss_db("single_stage")
    two = result.insertion_loss_db("two_stage")
    assert single[i500] < -10 and two[i500] < -10
    assert two[i1000] < single[i1000] - 10 < -20
    assert two[i500] < single[i500]
    assert result.acceleration_level_db("none")[i500] == pytest.approx(
        20 * math.log10(result.accel["none"][i500] / 1e-6))


def test_metadata_names_the_run(vacuum):
    sweep, result = vacuum
    meta = result.metadata
    assert meta["dofs"]["structure"] == meta["dofs"]["unknowns"] == sweep.n_unknowns
    assert meta["dofs"]["fluid"] == 0
    assert meta["mesh"]["file"] == str(sweep.mesh_file)
    assert meta["solver"]["backend"] in ("mumps", "superlu")
    assert len(meta["solver"]["factor_time_s"]["two_stage"]) == len(VACUUM_HZ)
    assert meta["parameters"]["force_n"] == [1.0, 0.0, 0.0]
    assert meta["wall_time_s"]["run"] > 0
    assert not result.power
    with pytest.raises(ValueError, match="no sound power"):
        result.sound_power_level_db("none")


# --- in water --------------------------------------------------------------------------

def test_water_adds_mass_at_low_frequency(vacuum, water):
    """At 50 Hz the unisolated glider in water accelerates less than in vacuo: the water
    it drags adds ``m_a = F/a_water - F/a_vacuum`` (in vacuo the 10 Hz value, which is the
    rigid ``F/m``; at 50 Hz in vacuo it differs by 0.5 %). Bound: ``0 < m_a < rho V``, ``V`` the
    volume the hull displaces (axial added mass of a slender body is a small fraction of
    it: 0.5 for a sphere, less for a body 5 times longer than wide). Measured 4.4 kg
    against ``rho V = 38`` kg."""
    _, vac = vacuum
    sweep, wat, _ = water
    a_vac = vac.accel_vector["none"][_index(vac, 10.0)][0]  # rigid: F/m to 2e-4
    a_wat = wat.accel_vector["none"][0, 0]
    added = 1.0 / abs(a_wat) - 1.0 / abs(a_vac)
    g = sweep.glider
    x0, x1 = g.hull_extent
    displaced = WATER.density * math.pi * g.hull_radius ** 2 * (x1 - x0)
    assert 0.0 < added < 0.5 * displaced


def test_radiated_power_positive_where_resolved(water):
    """At 500 Hz the power through the wet surface is positive and finite for every
    configuration, and the isolation cuts it (measured: single stage -10.1 dB, two stage
    -42.6 dB in power against none; -22.1 and -49.2 dB in wing acceleration)."""
    _, _, result = water
    i = _index(result, 500.0)
    for c in CONFIGURATIONS:
        w = result.power[c][i]
        assert math.isfinite(w) and w > 0
        assert math.isfinite(result.sound_power_level_db(c)[i])
    assert result.power_insertion_loss_db("two_stage")[i] < \
        result.power_insertion_loss_db("single_stage")[i] < 0
    assert result.insertion_loss_db("two_stage")[i] < \
        result.insertion_loss_db("single_stage")[i] < -10
    assert result.metadata["dofs"]["fluid"] > 0
    assert result.metadata["parameters"]["pml"]["sublayers"] == 1


@pytest.mark.xfail(strict=True, reason="coarse mesh: at 50 Hz (ka ~ 0.1) the dipole-like "
                   "field's power is swamped by near-field phase error (DESIGN.md pitfalls: "
                   "~2/(ka)^3); measured -1.1e-9 W for none. Needs the reference mesh.")
def test_radiated_power_positive_at_low_frequency(water):
    _, low, _ = water
    assert low.power["none"][0] > 0


def test_water_changes_the_isolated_response(vacuum, water):
    """The fluid loading changes the isolated glider's response at 500 Hz by more than
    3 dB (measured two stage: -26.6 dB IL in vacuo, -49.2 dB in water): what the fluid
    does cannot be left out, as the paper says."""
    _, vac = vacuum
    _, _, wat = water
    il_vac = vac.insertion_loss_db("two_stage")[_index(vac, 500.0)]
    il_wat = wat.insertion_loss_db("two_stage")[_index(wat, 500.0)]
    assert abs(il_wat - il_vac) > 3.0


# --- the crossover, slow ---------------------------------------------------------------

@pytest.mark.slow
def test_isolation_crossover_frequency():
    """Where the insertion loss in vacuo turns negative (the paper: "above roughly 400 Hz").

    Measured on the coarse mesh (IL of the wing acceleration against ``none``, dB):

    ========  =====  =====  =====  =====  =====
    f (Hz)    100    150    200    300    400
    ========  =====  =====  =====  =====  =====
    single    +6.7   +13.6  -1.2   -11.7  -17.7
    two       +14.3  +17.8  +3.8   -19.5  +3.0
    ========  =====  =====  =====  =====  =====

    The single stage isolates above about 200 Hz; the two stage amplifies up to 200 Hz
    (two isolator resonances) and again near 400 Hz, where a resonance of this model
    makes it worse than the single stage: there our model disagrees with "two stage
    beats single stage" (on this mesh; unexplained yet, see the report of the session
    that wrote this). Asserted: the signs that hold with margins of several dB.
    """
    freqs = (100.0, 150.0, 200.0, 300.0, 400.0)
    result = GliderSweep(medium="vacuum").run(freqs, progress=False)
    single = result.insertion_loss_db("single_stage")
    two = result.insertion_loss_db("two_stage")
    assert np.all(single[:2] > 3) and np.all(two[:2] > 3)
    assert np.all(single[3:] < -5)
    assert two[3] < -10
    assert two[4] > single[4]  # the 400 Hz disagreement, measured


# --- bad input -------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    ({"configuration_names": ("none", "three_stage")}, "configuration='three_stage'"),
    ({"configuration_names": ()}, "configuration_names=()"),
    ({"configuration_names": ("none", "none")}, "repeated"),
    ({"medium": "oil"}, "medium='oil'"),
    ({"sizing": "tiny"}, "sizing='tiny'"),
    ({"force": (0.0, 0.0, 0.0)}, "force="),
    ({"force": (1.0, 0.0)}, "force="),
])
def test_bad_construction_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match.replace("(", r"\(").replace(")", r"\)")):
        GliderSweep(**kwargs)


@pytest.mark.parametrize("frequencies, match", [
    ([], "non-empty"),
    ([100.0, 0.0], r"frequencies_hz\[1\]=0.0"),
    ([-5.0], r"frequencies_hz\[0\]=-5.0"),
    ([float("nan")], r"frequencies_hz\[0\]=nan"),
])
def test_bad_frequencies_are_refused(vacuum, frequencies, match):
    sweep, _ = vacuum
    with pytest.raises(ValueError, match=match):
        sweep.run(frequencies, progress=False)


def test_unknown_configuration_in_result(vacuum):
    _, result = vacuum
    with pytest.raises(ValueError, match="configuration='three_stage'"):
        result.insertion_loss_db("three_stage")


def test_run_subset_of_configurations_is_checked():
    sweep = GliderSweep(("none", "two_stage"), medium="vacuum")
    with pytest.raises(ValueError, match=r"\['single_stage'\] are not in this sweep"):
        sweep.run([100.0], configurations=("single_stage",))
    with pytest.raises(ValueError, match="configuration='three_stage'"):
        sweep.run([100.0], configurations=("three_stage",))
