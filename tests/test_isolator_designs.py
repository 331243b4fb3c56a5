"""Ring designs from one reduced model per configuration (:mod:`vibroacoustic.models.designs`).

The exact answer of a design is the glider's operator assembled with that design's rubber
(:meth:`StructuralModel.operator <vibroacoustic.system.structure.StructuralModel.operator>`
with the ring's Young's modulus ``E(H)`` of Eq. 17 and its loss factor) and solved directly:
the design sweep, which only rescales the rings' terms of one projection, must give the
same wing acceleration (to 0.01 dB, the reduced sweep's usual accuracy at ``tol = 1e-3``)
at designs and frequencies it never expanded at.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vibroacoustic.materials import shore_a_youngs_modulus
from vibroacoustic.models.glider import GliderSweep
from vibroacoustic.models.designs import (RingDesign, design_grid, frequency_bands,
                                          modulus_factor, sweep_designs)
from vibroacoustic.solve.direct import factorize

#: One worker runs this module's tests: its module fixtures are built once, not once
#: per worker.
pytestmark = pytest.mark.xdist_group("isolator_designs")

FREQ_HZ = np.linspace(20.0, 700.0, 24)
DESIGNS = [RingDesign((40.0, 40.0)), RingDesign((60.0, 85.0), (0.1, 0.0)),
           RingDesign((90.0, 50.0)), RingDesign((90.0, 60.0))]


@pytest.fixture(scope="module")
def vacuum():
    return GliderSweep(("none", "two_stage"), medium="vacuum", drives=("x",))


#: Two bands with a basis each (``bands``): below and above 300 Hz.
BAND_EDGE_HZ = 300.0


@pytest.fixture(scope="module")
def study(vacuum):
    return sweep_designs(vacuum, DESIGNS, FREQ_HZ, progress=False, n_moments=12,
                         bands=[BAND_EDGE_HZ])


def _direct_accel(sweep, configuration, design, frequency_hz):
    materials = dict(sweep.materials[configuration])
    for i, ring in enumerate(("ring1", "ring2")):
        if materials[ring] is sweep.materials["none"][ring]:
            continue  # aluminium in this configuration: not designed
        materials[ring] = dataclasses.replace(
            materials[ring], youngs_modulus=shore_a_youngs_modulus(design.hardness[i]),
            loss_factor=design.loss_factor[i])
    operator = sweep.structure.operator(materials).submatrix(sweep.active, sweep.active)
    problem = sweep.problem(configuration)
    omega = 2 * np.pi * frequency_hz
    x = factorize(operator(omega)).solve(problem.constant_load)
    return np.asarray(problem.evaluate(x, omega)["accel"])


@pytest.mark.parametrize("design, index", [(0, 5), (1, 14), (2, 21)])
def test_designs_equal_direct_solves_of_their_material(vacuum, study, design, index):
    """Below the band edge (20-296 Hz, index 5: 168 Hz) and above it, each band on its own
    basis."""
    got = study.accel["two_stage"][design, index]
    exact = _direct_accel(vacuum, "two_stage", DESIGNS[design], FREQ_HZ[index])
    assert np.max(np.abs(20 * np.log10(got / exact))) < 0.01, (got, exact)


@pytest.mark.slow
def test_single_stage_designs_differ_only_in_ring_one():
    """Ring 2 is aluminium in single_stage: the designs (90, 50) and (90, 60) are one design
    there (solved once), and two designs in two_stage; a single-stage design equals the
    direct solve of its material."""
    sweep = GliderSweep(medium="vacuum", drives=("x",))
    both = sweep_designs(sweep, DESIGNS, FREQ_HZ, progress=False, n_moments=12)
    assert both.metadata["design_sweeps"]["single_stage"]["distinct_designs"] == 3
    assert both.metadata["design_sweeps"]["two_stage"]["distinct_designs"] == 4
    np.testing.assert_array_equal(both.accel["single_stage"][2], both.accel["single_stage"][3])
    assert not np.allclose(both.accel["two_stage"][2], both.accel["two_stage"][3])
    exact = _direct_accel(sweep, "single_stage", DESIGNS[3], FREQ_HZ[17])
    assert np.max(np.abs(20 * np.log10(both.accel["single_stage"][3, 17] / exact))) < 0.01


@pytest.mark.slow
def test_a_basis_per_drive_equals_direct_solves():
    """Drives x and z, two-stage, a basis per drive (``separate_drives``): each drive's
    wing acceleration within 0.01 dB of the direct solve of the design's material."""
    sweep = GliderSweep(("none", "two_stage"), medium="vacuum", drives=("x", "z"))
    study = sweep_designs(sweep, DESIGNS, FREQ_HZ, progress=False, n_moments=12,
                          separate_drives=True)
    run = study.metadata["design_sweeps"]["two_stage"]["bands"][0]
    assert run["separate_rhs"] and len(run["basis_sizes"]) == 2
    for design, index in ((1, 14), (2, 21), (3, 5)):
        exact = _direct_accel(sweep, "two_stage", DESIGNS[design], FREQ_HZ[index])
        got = study.accel["two_stage"][design, index]
        assert np.max(np.abs(20 * np.log10(got / exact.reshape(got.shape)))) < 0.01, (
            design, index, got, exact)


def test_insertion_losses_and_the_best_designs(study):
    """The band insertion loss is the energy ratio over the sweep, and the best designs are
    ordered by it; the softest rings isolate best at these frequencies (above the
    isolators' resonances)."""
    il = study.band_insertion_loss_db("two_stage")
    assert il.shape == (len(DESIGNS), 1)
    by_hand = 10 * np.log10(np.sum(study.accel["two_stage"][0] ** 2, axis=0)
                            / np.sum(study.reference_accel ** 2, axis=0))
    np.testing.assert_allclose(il[0], by_hand, rtol=1e-12)
    ranked = study.best("two_stage", drive="x", count=4)
    assert [loss for _, loss in ranked] == sorted(loss for _, loss in ranked)
    assert study.insertion_loss_db("two_stage").shape == (len(DESIGNS), FREQ_HZ.size, 1)
    assert study.metadata["design_sweeps"]["two_stage"]["max_indicator_all_frequencies"] < 1e-2


def test_each_band_has_its_own_basis(study):
    """Two bands, each expanded at its own frequencies; the configuration's counts are their
    sums, and each design's largest indicator is found at a frequency of the study."""
    run = study.metadata["design_sweeps"]["two_stage"]
    assert [b["band_hz"] for b in run["bands"]] == [
        [FREQ_HZ[0], FREQ_HZ[FREQ_HZ < BAND_EDGE_HZ][-1]],
        [FREQ_HZ[FREQ_HZ >= BAND_EDGE_HZ][0], FREQ_HZ[-1]]]
    for band in run["bands"]:
        assert all(band["band_hz"][0] <= e["hz"] <= band["band_hz"][1]
                   for e in band["expansion"]), band["expansion"]
    assert run["factorizations"] == sum(b["factorizations"] for b in run["bands"])
    assert run["basis_size"] == max(b["basis_size"] for b in run["bands"])
    assert set(study.indicator_hz["two_stage"]) <= set(FREQ_HZ)
    assert study.indicator["two_stage"].max() == run["max_indicator_all_frequencies"]


def test_frequency_bands():
    freqs = np.array([10.0, 20.0, 30.0, 40.0, 50.0])
    assert [list(b) for b in frequency_bands(2, freqs)] == [[0, 1], [2, 3, 4]]
    assert [list(b) for b in frequency_bands([20.0, 25.0], freqs)] == [[0], [1], [2, 3, 4]]
    assert [list(b) for b in frequency_bands(1, freqs[::-1])] == [[0, 1, 2, 3, 4]]
    # an empty band is left out
    assert [list(b) for b in frequency_bands([11.0, 12.0], freqs)] == [[0], [1, 2, 3, 4]]


@pytest.mark.parametrize("bands, match", [
    (0, r"bands=0 is not allowed: a count must be >= 1"),
    ([800.0], r"bands=\[800.0\] is not allowed: band edges must be increasing and "
              r"between the lowest and the highest frequency \(20, 700 Hz\)"),
    ([300.0, 200.0], r"band edges must be increasing"),
    ("two", r"bands='two' is not allowed: must be a count or a sequence"),
])
def test_bad_bands_are_refused_before_any_solve(vacuum, monkeypatch, bands, match):
    monkeypatch.setattr(type(vacuum), "run", lambda *a, **k: pytest.fail("solved"))
    with pytest.raises(ValueError, match=match):
        sweep_designs(vacuum, DESIGNS, FREQ_HZ, bands=bands)


@pytest.mark.parametrize("options, match", [
    (dict(n_workers=0), r"n_workers=0 is not allowed: must be an integer >= 1"),
    (dict(scheduler="bogus"), r"scheduler='bogus' is not allowed"),
])
def test_bad_schedulers_are_refused_before_any_solve(vacuum, monkeypatch, options, match):
    monkeypatch.setattr(type(vacuum), "run", lambda *a, **k: pytest.fail("solved"))
    with pytest.raises(ValueError, match=match):
        sweep_designs(vacuum, DESIGNS, FREQ_HZ, **options)


def test_modulus_factor_and_grid():
    from vibroacoustic.materials import DAMPED_RUBBER
    s = modulus_factor(60.0, 0.1, DAMPED_RUBBER)
    assert s == pytest.approx(shore_a_youngs_modulus(60.0) / DAMPED_RUBBER.youngs_modulus
                              * (1 + 0.1j))
    grid = design_grid([40, 60], [50, 70, 90], loss_factors=(0.0, 0.2))
    assert len(grid) == 12 and grid[0].hardness == (40.0, 50.0)
    assert grid[-1].loss_factor == (0.2, 0.2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(hardness=(20.0, 60.0)), r"hardness\[0\]=20.0 is not allowed"),
    (dict(hardness=(60.0,)), r"hardness=\(60.0,\) is not allowed"),
    (dict(hardness=(60.0, 60.0), loss_factor=(0.0, -0.1)), r"loss_factor\[1\]=-0.1"),
])
def test_bad_designs_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RingDesign(**kwargs)


def test_bad_study_requests_are_refused(vacuum):
    with pytest.raises(ValueError, match="configurations=\\['none'\\] is not allowed"):
        sweep_designs(vacuum, DESIGNS, FREQ_HZ, configurations=["none"])
    with pytest.raises(ValueError, match="non-empty sequence of RingDesign"):
        sweep_designs(vacuum, [], FREQ_HZ)


def _same_study(got, expected):
    """Equal to rounding: the greedy chose the same frequencies, the outputs agree to 1e-6
    (1e-5 dB) and the indicators to a tenth of the tolerance 1e-3. One BLAS thread against
    several changes the basis's last digits, and the reduced systems of 12 moments per point
    amplify that: 3.3e-8 measured, against the 1e-3 (0.01 dB) that tells one design or band
    from another."""
    for configuration in ("two_stage",):
        np.testing.assert_allclose(got.accel[configuration], expected.accel[configuration],
                                   rtol=1e-6)
        # the indicator is a residual norm of a converged basis, computed with cancellation:
        # 10 % apart measured (2.3e-5 against 2.5e-5); it must agree to a tenth of tol
        np.testing.assert_allclose(got.indicator[configuration],
                                   expected.indicator[configuration], rtol=0, atol=1e-4)
        bands = [[e["hz"] for e in b["expansion"]]
                 for b in got.metadata["design_sweeps"][configuration]["bands"]]
        assert bands == [[e["hz"] for e in b["expansion"]] for b in
                         expected.metadata["design_sweeps"][configuration]["bands"]]


@pytest.mark.slow
def test_band_tasks_on_a_scheduler_give_the_in_process_study(vacuum, study):
    """``scheduler="serial"`` runs each (configuration, band) as a task of
    :func:`~vibroacoustic.parallel.run_tasks`, each on its own copy of the design operator:
    the same study as the default in-process run, and the report says how it ran.
    (slow: 39 s on one BLAS thread, measured on 2 cores under the default suite)"""
    serial = sweep_designs(vacuum, DESIGNS, FREQ_HZ, progress=False, n_moments=12,
                           bands=[BAND_EDGE_HZ], scheduler="serial")
    _same_study(serial, study)
    assert study.metadata["parallel"] is None
    report = serial.metadata["parallel"]
    assert report["n_tasks"] == 2 and report["n_run"] == 2   # two_stage, two bands


@pytest.mark.slow
def test_band_tasks_on_local_workers_give_the_in_process_study(vacuum, study):
    """Two local Dask worker processes, each receiving pickled tasks: the same study."""
    pytest.importorskip("distributed")
    local = sweep_designs(vacuum, DESIGNS, FREQ_HZ, progress=False, n_moments=12,
                          bands=[BAND_EDGE_HZ], n_workers=2)
    _same_study(local, study)
    assert local.metadata["parallel"]["n_workers"] == 2
