"""The paper's claims for the glider (Sec. 4.3-4.4, Figs. 15-17), over 10-2000 Hz, coarse mesh,
on the paper's model (:data:`PAPER`: undamped, all aluminium, axial drive, mean |a|).

One fixture (once per session, also under xdist) runs the coarse glider in vacuo and in
water, all three isolation configurations, at the frequencies below (direct solves), and
the lumped 3-DOF model of :mod:`vibroacoustic.lumped.glider` (two ring solves): 27 solves in
vacuo (26 547 unknowns), 21 in water (44 414; up to 1250 Hz, below the 1452 Hz its
fluid mesh resolves). Measured (2026-12-12, MUMPS, meshes cached,
single-threaded with ``OMP_NUM_THREADS=1``) on a grid of the same size: 152 s of CPU,
i.e. 2.5 minutes of one core (204 s wall on the shared 2-core machine at a load average
of 6.5).

The model is undamped, as the paper's, so its resonance peaks are sharp, and whether a
grid point lands on one is a sampling accident that changes from mesh to mesh (three
builds of the same coarse preset moved the two-stage IL at 400 Hz between +3.0 and
-21.1 dB, docs/glider_findings.md). The grids therefore avoid the bands where the
41-frequency study (docs/glider_study.md) shows such spikes in the two-stage response,
400-500 and 750-850 Hz; what happens there is stated in the docstrings, with the measured
values, and not asserted point by point. The frequencies: 10 Hz (rigid body), 150 and
200 Hz (around the isolator resonances, 118-171 Hz), 250 or 300 Hz (past the crossing),
then points spread to 2000 Hz; in water 500, 700, 1000 and 1250 Hz cover the band of the
sound-power claim. All numbers quoted are this coarse mesh's (gmsh with one thread,
cache format 2). Tests assert signs and orderings with margins and name the exceptions.
"""

from __future__ import annotations

import numpy as np
import pytest

from regression.once import once_per_session
from vibroacoustic.lumped.glider import lumped_glider
from vibroacoustic.materials import ALUMINIUM, RUBBER
from vibroacoustic.models.glider import CONFIGURATIONS, PAPER_OPTIONS, GliderSweep

#: One worker runs the tests that share the paper glider's sweeps (computed once per
#: session, tests/regression/once.py): the other worker is not left waiting for them.
pytestmark = pytest.mark.xdist_group("paper_glider_sweeps")

VACUUM_HZ = (10.0, 150.0, 200.0, 250.0, 300.0, 700.0, 1000.0, 1500.0, 2000.0)
#: In water no point above 1452 Hz, where the coarse fluid mesh stops resolving the wave
#: (fewer than 3 P2 elements per wavelength on its longest edge; 2.18 at 2 kHz).
WATER_HZ = (150.0, 200.0, 300.0, 500.0, 700.0, 1000.0, 1250.0)
ISOLATED = ("single_stage", "two_stage")


#: The paper's model, whose claims these are: undamped Table-1 rubber, all-aluminium
#: parts, the axial drive, the mean of |a| over the wing front (the package's default is
#: damped, neutrally buoyant, driven in x, y and z, and reports the RMS).
PAPER = PAPER_OPTIONS


def _compute():
    vacuum = GliderSweep(CONFIGURATIONS, medium="vacuum", **PAPER).run(
        VACUUM_HZ, progress=False, method="direct")
    water = GliderSweep(CONFIGURATIONS, medium="water", **PAPER).run(
        WATER_HZ, progress=False, method="direct")
    lumped = lumped_glider(rubber=RUBBER, buoyancy="paper", structure=ALUMINIUM)
    freq = np.asarray(VACUUM_HZ)
    lumped_accel = {c: lumped.wing_acceleration(c, freq) for c in CONFIGURATIONS}
    return {"vacuum": vacuum, "water": water, "lumped": lumped_accel,
            "lumped_metadata": lumped.metadata}


def runs_of_the_paper_model(request):
    """The sweeps of :func:`_compute`, once per test session (also under xdist): the
    regression test reads the paper's values at 300 and 1000 Hz from them."""
    return once_per_session(request, "glider_claims", _compute)


@pytest.fixture(scope="module")
def runs(request):
    return runs_of_the_paper_model(request)


def _at(result, f):
    return int(np.flatnonzero(result.freq_hz == f)[0])


def _crossing_hz(freq, il):
    """First upward-to-downward zero of the insertion loss, by linear interpolation, Hz."""
    for i in range(len(freq) - 1):
        if il[i] > 0 >= il[i + 1]:
            return freq[i] + (freq[i + 1] - freq[i]) * il[i] / (il[i] - il[i + 1])
    return None


# --- "isolation acts above roughly 400 Hz" ---------------------------------------------

@pytest.mark.parametrize("medium", ["vacuum", "water"])
def test_isolation_acts_above_the_crossing(runs, medium):
    """Above its crossing frequency each isolator lowers the wing acceleration (IL < 0,
    Eq. 24); below it, near the isolator resonances, it raises it.

    Measured crossings (linear interpolation on the 41-frequency study's 50 Hz grid): in
    vacuo single stage 196 Hz, two stage 213 Hz; in water 194 and 203 Hz (this test's
    grids give the same within a few Hz). For one isolator on a rigid mass the crossing
    is ``sqrt(2)`` times the isolator resonance: the lumped model's 134.7 Hz (single
    stage) gives 190 Hz, its crossing is 194 Hz. The paper sees isolation "above 400 Hz":
    our glider's isolator resonances are lower (ring axial stiffness 8.3 and 9.2 MN/m on
    parts of 15-30 kg; the paper gives no ring dimensions or part masses for its FE model),
    so the crossing is lower. Asserted: the crossing lies in 150-250 Hz; IL > +5 dB at
    150 Hz (measured +12.5 to +17.8 dB); IL < 0 at every grid frequency from 250 Hz up
    (smallest margin 7.5 dB: single stage at 250 Hz in vacuo); |IL| < 0.5 dB at 10 Hz,
    below the isolator resonances (rigid body; measured +0.09 and +0.20 dB). The one
    exception in the 41-frequency study, not on this grid: the two stage in vacuo at
    800 Hz, +4.9 dB (test_two_stage_beats_single_stage_in_vacuo).
    """
    result = runs[medium]
    freq = result.freq_hz
    for c in ISOLATED:
        il = result.insertion_loss_db(c)
        crossing = _crossing_hz(freq, il)
        assert crossing is not None and 150.0 < crossing < 250.0, (c, crossing)
        assert il[_at(result, 150.0)] > 5.0
        above = freq >= 250.0
        assert np.all(il[above] < 0.0), (c, freq[above][il[above] >= 0])
    if medium == "vacuum":
        i10 = _at(result, 10.0)
        for c in ISOLATED:
            assert abs(result.insertion_loss_db(c)[i10]) < 0.5


# --- "two stage beats single stage, in air and in water" -------------------------------

def test_two_stage_beats_single_stage_in_vacuo(runs):
    """In vacuo (the paper's "in air") the two stage gives the lower wing acceleration from
    250 Hz up, clearly so above 550 Hz, except at sharp resonances of the two-stage
    structure.

    Measured (41-frequency study, IL in dB, single / two stage): 250 Hz -7.5 / -11.0,
    300 Hz -11.7 / -19.5, 700 Hz -27.7 / -57.1, 1000 Hz -33.7 / -68.1, 1500 Hz
    -42.7 / -75.8, 2000 Hz -32.3 / -114.5 (the 2 kHz values are not converged: the
    unisolated glider is on a hull mode, docs/glider_findings.md). Where it does not hold,
    or only just:

    * below 250 Hz: the two stage has two isolator resonances (118 and 171 Hz, lumped
      and FE agree) against the single stage's one (135 Hz), so it amplifies more there
      (200 Hz: -1.2 / +3.8 dB);
    * 800 Hz: two stage +4.9 dB against -30.3 dB. The undamped two-stage structure has
      modes at 783, 789 and 800 Hz, the power module's lateral motion and rocking on
      ring 1 against the battery rocking (a shift-invert eigen-analysis of the coarse
      model: 43 / 32 / 12 / 10 % of the kinetic energy in power module, battery, frame,
      wing for the 783 Hz mode; docs/glider_findings.md, section 1); 800 Hz falls within
      a fraction of a hertz of one of them. More such spikes (1150, 1400, 1550 Hz) stay
      below the single stage; with any damping they would be finite peaks;
    * 400-500 Hz: the two stage is only 2.6, 8.0 and 0.5 dB below the single stage at
      400, 450 and 500 Hz: modes of the two-stage structure at 403-498 Hz (the battery
      moving laterally on the C-ring against the hull, hybridised with wing bending)
      lift it. These are not mesh-converged either: the reference mesh (177 k unknowns)
      gives -50.5 dB for the two stage at 500 Hz.

    Asserted on this grid (which avoids 400-500 and 750-850 Hz): two < single at every
    frequency from 250 Hz up, by more than 2 dB (smallest measured margin 3.5 dB, at
    250 Hz) and by more than 10 dB from 700 Hz up (smallest 29 dB); two > single at
    200 Hz (two isolator resonances).
    """
    result = runs["vacuum"]
    freq = result.freq_hz
    single = result.insertion_loss_db("single_stage")
    two = result.insertion_loss_db("two_stage")
    band = freq >= 250.0
    assert np.all(two[band] < single[band] - 2.0), freq[band][two[band] >= single[band] - 2]
    high = freq >= 700.0
    assert np.all(two[high] < single[high] - 10.0), freq[high][two[high] >= single[high] - 10]
    assert two[_at(result, 200.0)] > single[_at(result, 200.0)]


def test_two_stage_beats_single_stage_in_water(runs):
    """In water the two stage gives the lower wing acceleration at every frequency from
    250 Hz up, with no exception in the 41-frequency study.

    Measured (IL in dB, single / two stage): 250 Hz -7.7 / -8.8, 300 Hz -12.0 / -21.0,
    500 Hz -21.6 / -49.0, 700 Hz -28.6 / -52.7, 1000 Hz -35.0 / -52.8, 1250 Hz
    -40.4 / -80.5, 2000 Hz -46.6 / -70.2. The water's added mass and radiation damping
    detune and flatten the two-stage resonances that spike in vacuo (800 Hz: -24.2 /
    -42.8 dB in water). The margin is smallest at 250 Hz (1.0 dB; the earlier mesh build
    gave 9.4 dB there, so the point is near a resonance and is left off the grid); from
    300 Hz up it is 9.0 dB or more. Below 250 Hz the two stage amplifies more (200 Hz:
    -1.6 / +0.6 dB), as in vacuo. Asserted: two < single from 300 Hz up, by more than
    5 dB (smallest margin on this grid 9.0 dB, at 300 Hz), up to 1250 Hz: the 2 kHz
    values above are the study's on a fluid mesh that no longer resolves the wave.
    """
    result = runs["water"]
    freq = result.freq_hz
    single = result.insertion_loss_db("single_stage")
    two = result.insertion_loss_db("two_stage")
    band = freq >= 300.0
    assert np.all(two[band] < single[band] - 5.0), freq[band][two[band] >= single[band] - 5]


# --- "the sound-power peaks in 500-1250 Hz are reduced by isolation" --------------------

def test_sound_power_peaks_are_reduced_by_isolation(runs):
    """In water both isolators cut the radiated power over 500-1250 Hz.

    Measured sound power level (41-frequency study, dB re 1e-12 W, none / single / two
    stage): 500 Hz 40.2 / 31.3 / -2.4, 700 Hz 44.2 / 15.7 / -10.7, 1000 Hz
    48.9 / 13.8 / -15.7, 1250 Hz 56.2 / 15.8 / -23.6. The unisolated power rises through
    the band (with a step at 600 Hz); its clear peaks lie just above it, at 1350 and
    1650 Hz (63.2 and 64.9 dB), and are cut too (single stage by 42.5 and 42.9 dB, two
    stage by 85 and 91 dB). In the band the single stage cuts the power by 24-40 dB
    except at 500 Hz (8.9 dB), where the single-stage glider has a resonance of its own
    and its power a peak (31.3 dB against 19.0 dB at 450 Hz): there the paper's "the
    peaks disappear" holds only partly; the two stage cuts 43-80 dB. Asserted: at every
    band frequency of the grid each isolated level is below none by more than 5 dB
    (smallest margin 8.9 dB, single stage, 500 Hz), and the band's highest level falls by
    more than 15 dB (56.2 dB for none at 1250 Hz against 31.3 dB single stage at 500 Hz).
    Below 150 Hz the coarse mesh gives a negative power (a PML artefact at ``ka < 0.05``,
    docs/glider_findings.md section 3), so the levels are nan there; this test uses none
    of it, and at 500 Hz that error is a few per cent of the unisolated power.
    """
    result = runs["water"]
    freq = result.freq_hz
    band = (freq >= 500.0) & (freq <= 1250.0)
    assert band.sum() == 4
    none = result.sound_power_level_db("none")
    for c in ISOLATED:
        level = result.sound_power_level_db(c)
        assert np.all(np.isfinite(level[band])) and np.all(np.isfinite(none[band]))
        assert np.all(level[band] < none[band] - 5.0), (c, freq[band], level[band] - none[band])
        assert level[band].max() < none[band].max() - 15.0


# --- "the FE trends agree with the lumped model of Sec. 3" -----------------------------

def test_lumped_model_matches_the_single_stage_insertion_loss(runs):
    """The paper: "The result trends of the finite element models are in agreement with
    those of the dynamic model in Section 3." The lumped model here
    (:mod:`vibroacoustic.lumped.glider`: free chain, masses from the CAD parts, ring axial
    stiffness from the ring study) has no structural modes, the FE model has them; off
    those modes the single-stage insertion loss in vacuo agrees.

    Measured (IL dB, FE / lumped): 250 Hz -7.5 / -7.7, 300 Hz -11.7 / -11.9, 700 Hz
    -27.7 / -28.3, 1000 Hz -33.7 / -34.7, 1500 Hz -42.7 / -41.9; within 1.3 dB at 28 of
    the 41 study frequencies, the others on FE resonances (350, 600, 950, 1250, 1400 Hz
    and above 1600 Hz). Tolerance 1.5 dB: the masses differ by 3 % between CAD and the
    straight-sided coarse mesh (0.25 dB), the ring stiffness is the ring's coarse-mesh
    static value (about 1 % stiffer axially than the reference mesh); the rest is the
    structure's flexibility. The two stage agrees at 250 and 1000 Hz (-11.0 / -12.5,
    -68.1 / -67.8 dB: 2 dB allowed) but not where the FE two-stage structure has modes
    the 3-DOF chain cannot have (see test_two_stage_beats_single_stage_in_vacuo): 500 Hz
    -22.6 / -42.4 dB.
    """
    result = runs["vacuum"]
    lumped = runs["lumped"]
    lumped_il = 20 * np.log10(lumped["single_stage"] / lumped["none"])
    fe_il = result.insertion_loss_db("single_stage")
    for f in (250.0, 300.0, 700.0, 1000.0, 1500.0):
        i = _at(result, f)
        assert fe_il[i] == pytest.approx(lumped_il[i], abs=1.5), f
    two_lumped = 20 * np.log10(lumped["two_stage"] / lumped["none"])
    two_fe = result.insertion_loss_db("two_stage")
    for f in (250.0, 1000.0):
        i = _at(result, f)
        assert two_fe[i] == pytest.approx(two_lumped[i], abs=2.0), f
    i = _at(result, 10.0)  # rigid body: the lumped mass is the CAD mass, the FE one the mesh's
    assert result.acceleration("none")[i] == pytest.approx(lumped["none"][i], rel=0.05)


def test_free_chain_closed_forms():
    """The lumped model's free chain (vibroacoustic/lumped/glider.py) against closed forms:
    at low frequency the whole chain moves rigidly, ``a = F / (m_A + m_B + m_C)``
    (quasi-static error ``(f/f_1)^2 = 1e-4`` at 1 Hz: 1e-3 allowed); with ``k_2`` far
    stiffer than ``k_1`` the first elastic frequency is that of two masses on one spring,
    ``sqrt(k_1 (1/m_A + 1/(m_B + m_C))) / 2 pi`` (perturbation ``~ k_1/k_2 = 1e-4``)."""
    import math

    from vibroacoustic.lumped.glider import FreeGliderChain

    m = (15.0, 30.0, 17.0)
    chain = FreeGliderChain("single_stage", m, 8e6, 8e10)
    assert chain.wing_acceleration([1.0])[0] == pytest.approx(1.0 / sum(m), rel=1e-3)
    f1 = math.sqrt(8e6 * (1 / m[0] + 1 / (m[1] + m[2]))) / (2 * math.pi)
    assert chain.natural_frequencies()[0] == pytest.approx(f1, rel=1e-3)
    with pytest.raises(ValueError, match="k1=-1.0"):
        FreeGliderChain("x", m, -1.0, 1.0)
