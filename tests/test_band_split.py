"""Two fluid models joined over the band (:mod:`vibroacoustic.models.band_split`).

The joining is checked on synthetic results (values that name their band and frequency,
so a misplaced sample is seen); where the box band starts follows from its layer
(``0.12 c / L``: 274.4 Hz for air and 0.15 m, exact arithmetic). The sweep itself on the
glider is the slow test at the end.
"""

from __future__ import annotations

import numpy as np
import pytest

from geometry.fluid import FluidDomain
from geometry.sizing import fluid_element_size
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.models.band_split import (
    BOX_FLUID_SIZE,
    TOP_PML_THICKNESS,
    _joined,
    band_start_hz,
    box_band_start_hz,
    box_domain,
    box_sizing,
    medium_material,
    sweep_in_bands,
)
from vibroacoustic.models.glider_result import GliderSweepResult
from studies._glider import medium_sizing


def test_box_band_starts_where_its_layer_absorbs():
    assert box_band_start_hz(box_domain(AIR)) == pytest.approx(0.12 * 343.0 / 0.15, rel=1e-12)
    assert box_band_start_hz(box_domain(WATER, pml_thickness=0.3)) == pytest.approx(600.0)


def test_a_finer_box_takes_over_where_the_coarser_stops_resolving():
    """A box band after a box band starts where the one below stops resolving the fluid,
    or where its own layer absorbs (0.12 c / L = 686 Hz for air and 0.06 m) if higher,
    never below the band before; after the sphere, where its layer absorbs."""
    top = {"fluid_domain": box_domain(AIR, pml_thickness=TOP_PML_THICKNESS)}
    high = {"fluid_domain": box_domain(AIR)}
    assert band_start_hz({}, 0, 0.0, None, False) == 0.0
    assert band_start_hz(high, 1, 0.0, 488.0, False) == pytest.approx(274.4)
    assert band_start_hz(top, 2, 274.4, 1324.0, True) == 1324.0
    assert band_start_hz(top, 2, 274.4, 500.0, True) == pytest.approx(686.0)
    assert band_start_hz(top, 2, 900.0, None, True) == 900.0
    assert band_start_hz(top, 2, 274.4, 1324.0, False) == pytest.approx(686.0)


def test_box_sizing_sizes_the_fluid_only():
    sizing = box_sizing("coarse", AIR)
    assert fluid_element_size(AIR, sizing) == pytest.approx(BOX_FLUID_SIZE, rel=1e-12)
    assert sizing.f_max == box_sizing("coarse", WATER).f_max  # the structure's, unchanged


def _result(freq, band):
    """Values ``band * 1e4 + f`` (accel), ``-(band * 1e4 + f)`` (power)."""
    base = band * 1e4 + np.asarray(freq)[:, None]
    return GliderSweepResult(
        "air", np.asarray(freq, float), {"none": base.copy()},
        {"none": np.repeat(base[:, :, None], 3, axis=2) + 0j}, {"none": -base},
        {"frequencies_hz": list(freq), "resolved_frequency_hz": 1000.0 * band,
         "snapshots": [{"band": band}],
         "wall_time_s": {"setup": 1.0 * band, "run": 10.0 * band, "per_frequency": 0.0}},
        drives=("x",))


def test_joined_puts_each_band_on_its_frequencies():
    freq = np.array([10.0, 100.0, 300.0, 500.0, 1500.0])
    low = np.array([True, True, False, False, False])
    high = np.array([False, False, True, True, False])
    out = _joined([(_result(freq[low], 1), low), (_result(freq[high], 2), high)], freq,
                  [{"band": 1}, {"band": 2}], [[250.0, 274.4]])
    expected = np.array([1e4 + 10, 1e4 + 100, 2e4 + 300, 2e4 + 500, np.nan])
    np.testing.assert_array_equal(out.acceleration("none"), expected)
    np.testing.assert_array_equal(out.sound_power_w("none"), -expected)
    np.testing.assert_array_equal(out.accel_vector["none"][:, 0, 2], expected + 0j)
    assert out.metadata["frequencies_hz"] == freq.tolist()
    assert out.metadata["frequencies_swept_hz"] == [10.0, 100.0, 300.0, 500.0]
    assert out.metadata["resolved_frequency_hz"] == 2000.0  # the highest band's
    assert out.metadata["unresolved_gap_hz"] == [[250.0, 274.4]]
    assert out.metadata["snapshots"] == [{"band": 1}, {"band": 2}]
    assert out.metadata["wall_time_s"] == {"setup": 3.0, "run": 30.0, "per_frequency": 7.5}


class _Sweep:
    """Stands in for GliderSweep: band ``band`` resolves to ``resolved`` Hz and returns
    :func:`_result` values; records which bands were built."""

    built: list[int] = []

    def __init__(self, band, resolved, fluid_domain=None):
        self.band, self.resolved_frequency_hz, self.fluid_domain = band, resolved, fluid_domain
        self.power_method, self.coupling, self.n_unknowns = "wet_surface", "two_way", band
        _Sweep.built.append(band)

    def run(self, freq, **_):
        return _result(freq, self.band)


def test_three_bands_each_where_it_holds(monkeypatch):
    """Sphere (resolves 488 Hz) to the box layer's 274.4 Hz, the box (resolves 1324 Hz) to
    there, the finer box (resolves 2010 Hz) above; nothing above 2010 Hz, and a band
    that no frequency of the grid reaches is not built."""
    import vibroacoustic.models.band_split as band_split

    monkeypatch.setattr(band_split, "GliderSweep", _Sweep)
    bands = [{"band": 1, "resolved": 488.0},
             {"band": 2, "resolved": 1324.0, "fluid_domain": box_domain(AIR)},
             {"band": 3, "resolved": 2010.0,
              "fluid_domain": box_domain(AIR, pml_thickness=TOP_PML_THICKNESS)}]
    freq = np.array([100.0, 300.0, 1000.0, 1500.0, 2000.0, 2500.0])
    _Sweep.built = []
    out = sweep_in_bands(bands, freq)
    expected = np.array([1e4 + 100, 2e4 + 300, 2e4 + 1000, 3e4 + 1500, 3e4 + 2000, np.nan])
    np.testing.assert_array_equal(out.acceleration("none"), expected)
    assert [(b["from_hz"], b["to_hz"]) for b in out.metadata["bands"]] == [
        (0.0, pytest.approx(274.4)), (pytest.approx(274.4), 1324.0), (1324.0, None)]
    assert out.metadata["unresolved_gap_hz"] == []
    _Sweep.built = []
    sweep_in_bands(bands, [100.0, 300.0])
    assert _Sweep.built == [1, 2]


def test_bands_that_cannot_be_joined_are_refused():
    with pytest.raises(ValueError, match="bands=\\[\\] is not allowed"):
        sweep_in_bands([], [100.0])
    with pytest.raises(ValueError, match="bands\\[1\\] is not allowed: every band after the "
                                         "first needs a box"):
        sweep_in_bands([{"medium": "air"}, {"medium": "air",
                                            "fluid_domain": FluidDomain(AIR)}], [100.0])
    with pytest.raises(ValueError, match="bands\\[2\\] is not allowed: every band after the "
                                         "first needs a box"):
        sweep_in_bands([{}, {"fluid_domain": box_domain(AIR)}, {}], [100.0])
    with pytest.raises(ValueError, match="medium='vacuum' is not allowed"):
        medium_material("vacuum")
    with pytest.raises(ValueError, match="frequencies_hz"):
        sweep_in_bands([{}], [-1.0])


@pytest.mark.slow
def test_glider_in_air_over_the_band():
    """The coarse glider in air, drive x, unisolated: the sphere below 274.4 Hz, the box
    (138.5 k unknowns) above, every sample finite and the power positive up to the box
    mesh's resolved frequency (1324 Hz), nothing above it. Measured: at 270 / 300 Hz (the
    two models either side of the split) the wing acceleration 91.94 / 92.09 dB and the
    power 27.36 / 26.99 dB re 1 pW."""
    common = dict(configuration_names=["none"], medium="air", drives=("x",))
    freq = [100.0, 270.0, 300.0, 600.0, 1400.0]
    result = sweep_in_bands(
        [{**common, "sizing": medium_sizing("air", "coarse")},
         {**common, "sizing": box_sizing("coarse", AIR), "fluid_domain": box_domain(AIR),
          "power_method": "wet_surface"}], freq, method="direct", progress=False)
    shapes = [b["fluid_domain"]["shape"] for b in result.metadata["bands"]]
    assert shapes == ["sphere", "box"]
    limit = result.metadata["resolved_frequency_hz"]
    assert 1000.0 < limit < 1400.0
    level = result.acceleration_level_db("none")
    power = result.sound_power_w("none")
    assert np.all(np.isfinite(level[:4])) and np.all(power[:4] > 0)
    assert np.isnan(level[4]) and np.isnan(power[4])
    assert abs(level[2] - level[1]) < 1.0  # 30 Hz apart, no resonance between
