"""``vibroacoustic design``: the design explorer from the command line, on the coarse glider
in vacuo with two designs and a few frequencies (the numbers are checked against direct
solves in tests/test_isolator_designs.py and tests/test_design_constraints.py; here: the
folder, its files and what they say)."""

from __future__ import annotations

import csv
import json

import pytest

from vibroacoustic.cli import main
from vibroacoustic.dataset import open_results

ARGS = ["design", "--medium", "vacuum", "--hs1", "50", "80", "--hs2", "60", "--drives", "x",
        "--freq-min", "20", "--freq-max", "600", "--freq-count", "12", "--configurations",
        "two_stage", "--max-sag-mm", "0.4"]


@pytest.mark.slow
def test_design_command_writes_the_table_the_dataset_and_the_heat_map(tmp_path):
    """(slow: 40 s of reduced sweeps on 2 cores)"""
    out = tmp_path / "designs"
    assert main(["-q", *ARGS, "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "designs.csv")))
    assert [(r["hardness_ring1"], r["hardness_ring2"]) for r in rows] == [("50", "60"),
                                                                           ("80", "60")]
    # the softer ring 1 sags more: its row names the broken limit, in mm
    assert "power_module sags" in rows[0]["violations"] and "> 0.4 mm" in rows[0]["violations"]
    assert float(rows[0]["sag_power_module_vertical_mm"]) > float(
        rows[1]["sag_power_module_vertical_mm"])
    assert float(rows[0]["first_resonance_hz"]) < float(rows[1]["first_resonance_hz"])
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["band_of_losses_hz"] == [20.0, 600.0] and meta["valid_up_to_hz"] > 600
    best = meta["best_designs_meeting_the_limits"]["two_stage"]["acceleration_x"]
    assert [b["design"] for b in best] == ["HS 80/60, eta 0/0"]  # the other breaks the limit
    ds = open_results(out / "designs.nc")
    assert ds["accel_ms2"].shape == (1, 2, 12, 1)
    assert float(ds["band_insertion_loss_acceleration_db"][0, 1, 0]) == pytest.approx(
        float(rows[1]["band_il_acceleration_x_db"]), abs=1e-4)
    assert (out / "heatmap_two_stage_acceleration_x.png").stat().st_size > 10_000


@pytest.mark.parametrize("extra, message", [
    (["--hs1", "20"], "hardness[0]=20.0 is not allowed"),
    (["--max-sag-mm", "-1"], "max_sag_m=-0.001 is not allowed"),
    (["--drives", "q"], "drive='q' is not allowed"),
    (["--freq-count", "0"], "freq_count=0 is not allowed"),
    (["--bands", "0"], "bands=0 is not allowed"),
    (["--workers", "0"], "workers=0 is not allowed"),
    (["--workers", "2", "--scheduler", "serial"], "--workers is not allowed with --scheduler"),
])
def test_bad_design_options_are_refused_before_anything_is_written(tmp_path, capsys, extra,
                                                                   message):
    out = tmp_path / "never"
    assert main([*ARGS, *extra, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
