"""Result files (CSV / JSON / PNG / netCDF, atomic), the study registry and the command
line."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import studies
from vibroacoustic.cli import main
from vibroacoustic.results import (
    Panel,
    StudyResult,
    atomic_write,
    format_value,
    read_panel_csv,
)
from vibroacoustic.study_output import write_study


@pytest.mark.parametrize("value, text", [(5e6, "5e6"), (1e7, "1e7"), (2.5e8, "2.5e8"),
                                         (60, "60"), (0.005, "0.005"), (1e-4, "1e-4")])
def test_format_value(value, text):
    assert format_value(value) == text


def test_panel_csv_round_trip(tmp_path):
    f = np.array([10.0, 20.0, 30.0])
    panel = Panel("p", "t", f, {"a=1": f * 2, "b": -f}, "y (dB)")
    result = StudyResult("demo", (panel,), {"note": np.float64(1.5)})
    paths = write_study(result, tmp_path)
    assert {p.name for p in paths} == {"p.csv", "p.png", "results.nc", "metadata.json"}
    freq, curves = read_panel_csv(tmp_path / "demo" / "p.csv")
    np.testing.assert_array_equal(freq, f)
    np.testing.assert_array_equal(curves["a=1"], f * 2)
    meta = json.loads((tmp_path / "demo" / "metadata.json").read_text())
    assert meta["note"] == 1.5 and meta["versions"]["numpy"] == np.__version__
    assert (tmp_path / "demo" / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "demo" / "p.csv").stat().st_mode & 0o777 == 0o666 & ~mask
    assert (tmp_path / "demo" / "results.nc").stat().st_mode & 0o777 == 0o666 & ~mask
    with xr.open_dataset(tmp_path / "demo" / "results.nc") as ds:
        np.testing.assert_array_equal(ds["p__a=1"].values, f * 2)
        assert json.loads(ds.attrs["metadata_json"]) == meta


def test_study_writes_its_own_dataset(tmp_path):
    """A study's own dataset is results.nc, complex values separated on disk; the study
    metadata join its attributes, its own attributes win."""
    from vibroacoustic.dataset import open_results

    f = np.array([10.0, 20.0])
    ds = xr.Dataset({"wing_accel": (("configuration", "freq_hz"),
                                    np.array([[1 + 2j, 3 - 1j], [0.5j, 2.0]]),
                                    {"units": "m/s^2", "long_name": "wing acceleration"})},
                    coords={"configuration": ["none", "two_stage"], "freq_hz": f},
                    attrs={"title": "glider sweep"})
    panel = Panel("p", "t", f, {"a": f}, "y (dB)")
    write_study(StudyResult("demo", (panel,), {"mesh": "coarse"}, dataset=ds), tmp_path,
                plots=False)
    path = tmp_path / "demo" / "results.nc"
    with xr.open_dataset(path) as plain:
        assert plain["wing_accel"].dims == ("configuration", "freq_hz", "complex")
        assert plain.attrs["title"] == "glider sweep"
        assert json.loads(plain.attrs["metadata_json"])["mesh"] == "coarse"
    back = open_results(path)
    np.testing.assert_array_equal(back["wing_accel"].values, ds["wing_accel"].values)
    assert list(back.data_vars) == ["wing_accel"]


def test_results_module_imports_neither_plotting_nor_xarray():
    """results is the bottom of the output modules: plotting and dataset import it, and
    only study_output imports all three (no import cycle)."""
    code = ("import sys, vibroacoustic.results; "
            "print(sorted(m for m in ('vibroacoustic.plotting', 'vibroacoustic.dataset', "
            "'vibroacoustic.study_output', 'xarray', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as handle:
            handle.write("half")
            raise RuntimeError("crash")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["out.csv"]


def test_a_study_folder_is_written_all_or_nothing(tmp_path, monkeypatch):
    """A complete study folder has its metadata.json; when writing fails (here the
    metadata itself), the files of that write are gone and so is the earlier run's
    metadata.json: the folder reads as unfinished, with nothing of the failed run."""
    import vibroacoustic.study_output as study_output

    f = np.array([1.0, 2.0])
    result = StudyResult("demo", (Panel("p", "t", f, {"a": f}, "y"),), {})
    write_study(result, tmp_path, plots=False)
    folder = tmp_path / "demo"
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.json", "p.csv", "results.nc"]

    def full_disk(data, path):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(study_output, "write_json", full_disk)
    with pytest.raises(OSError, match="No space left"):
        write_study(result, tmp_path, plots=False)
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("kwargs, match", [
    (dict(curves={"a,b": np.ones(2)}), r"curve name 'a,b' is not allowed"),
    (dict(curves={"a": np.ones(3)}), r"curve 'a' has shape \(3,\), freq_hz has shape \(2,\)"),
    (dict(xscale="semilog"), r"xscale='semilog' is not allowed"),
    (dict(valid_up_to_hz=float("nan")), r"valid_up_to_hz=nan is not allowed"),
    (dict(valid_up_to_hz=-5.0), r"valid_up_to_hz=-5.0 is not allowed"),
])
def test_bad_panel(kwargs, match):
    args = dict(name="p", title="t", freq_hz=np.ones(2), curves={"a": np.ones(2)}, ylabel="y")
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Panel(**args)


def test_every_registered_study_matches_the_registry():
    for name in studies.STUDIES:
        module = studies.load(name)
        assert module.NAME == name and module.DESCRIPTION == studies.STUDIES[name]


def test_lumped_studies_run_and_name_their_curves():
    """Each lumped study returns panels whose curve names carry their parameter values, as
    the CSV headers must."""
    for name in studies.GROUPS["lumped"]:
        result = studies.load(name).run()
        assert result.study == name and result.panels
        assert result.metadata["natural_frequencies_hz"]
    fig06 = studies.load("fig06").run()
    assert list(fig06.panel("fig06a").curves) == ["single_stage_rigid", "two_stage_rigid"]
    assert list(fig06.panel("fig06b").curves) == ["single_stage_elastic", "two_stage_elastic"]
    fig08 = studies.load("fig08").run()
    assert "two_stage_elastic_k1=5e6" in fig08.panel("fig08a").curves
    assert "two_stage_elastic_k2=2e7" in fig08.panel("fig08b").curves


@pytest.mark.parametrize("name, directions", [("fig12", ("radial", "axial")),
                                              ("fig13", ("radial", "radial_gap", "axial"))])
def test_ring_studies_name_panels_and_curves(name, directions, tmp_path, monkeypatch):
    """A ring study reduced to one value per panel and two frequencies on the coarse mesh:
    panels <fig><a|b|c>_<direction> (transfer stiffness) and
    <fig><a|b|c>_<direction>_driving_point, columns HS=.., h=.., b=.."""
    import dataclasses

    monkeypatch.setenv("VIBROACOUSTIC_MESH_CACHE", str(tmp_path))
    module = studies.load(name)
    case = dataclasses.replace(module.CASE, hardness_values=(60.0,),
                               thickness_values=(module.CASE.base.thickness,),
                               width_values=(module.CASE.base.width,))
    result = module.run(mesh="coarse", freq_hz=[10.0, 500.0], case=case)
    assert [p.name for p in result.panels] == [f"{name}{p}_{d}{s}" for p in "abc"
                                               for d in directions
                                               for s in ("", "_driving_point")]
    assert list(result.panel(f"{name}a_radial").curves) == ["HS=60"]
    assert list(result.panel(f"{name}b_axial").curves) == [
        f"h={module.CASE.base.thickness:g}"]
    # The base ring is computed once and serves all three panels.
    np.testing.assert_array_equal(result.panel(f"{name}a_radial").curves["HS=60"],
                                  result.panel(f"{name}c_radial").curves[
                                      f"b={module.CASE.base.width:g}"])


def test_cli_study_writes_csv_png_netcdf_metadata(tmp_path):
    assert main(["-q", "study", "fig06", "--out", str(tmp_path)]) == 0
    folder = tmp_path / "fig06"
    assert sorted(p.name for p in folder.iterdir()) == [
        "fig06a.csv", "fig06a.png", "fig06b.csv", "fig06b.png", "metadata.json", "results.nc"]
    header = (folder / "fig06b.csv").read_text().splitlines()[0]
    assert header == "freq_hz,single_stage_elastic,two_stage_elastic"
    meta = json.loads((folder / "metadata.json").read_text())
    assert meta["natural_frequencies_hz"]["fig06b"]["two_stage_elastic"] == pytest.approx(
        [31.45, 87.41, 463.99], abs=0.01)
    assert meta["wall_time_s"] >= 0
    _, csv = read_panel_csv(folder / "fig06b.csv")
    with xr.open_dataset(folder / "results.nc") as ds:
        assert ds["freq_hz"].attrs["units"] == "Hz" and ds.sizes["freq_hz"] > 100
        eta = ds["fig06b__two_stage_elastic"]
        assert eta.dims == ("freq_hz",)
        assert eta.attrs["units"] == "dB" and eta.attrs["reference"] == "ratio"
        # the CSV has 10 significant digits, the netCDF file the float64 values
        np.testing.assert_allclose(eta.values, csv["two_stage_elastic"], rtol=1e-9)
        assert json.loads(ds.attrs["metadata_json"]) == meta
        assert ds.attrs["title"] == "fig06"


def test_cli_list_and_errors(capsys):
    assert main(["study", "--list"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in ("fig06", "fig10", "lumped"))
    assert main(["study", "fig99"]) == 2
    assert "study='fig99' is not allowed" in capsys.readouterr().err
    assert main(["study"]) == 2


def test_cli_errors_are_one_line_with_an_exit_status(tmp_path, monkeypatch, capsys):
    """Bad input: exit 2 and one line naming it (an --out that is a file; the table of
    bad values is tests/test_bad_input.py); a run that fails: exit 1, the error's type and
    a pointer to --debug; with --debug the exception itself; Ctrl-C: 130."""
    afile = tmp_path / "afile"
    afile.write_text("")
    assert main(["-q", "study", "fig06", "--out", str(afile)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(afile) in err and "Not a directory" in err

    class FailingStudy:
        @staticmethod
        def run():
            raise RuntimeError("MUMPS failed with error -9")

    monkeypatch.setattr(studies, "load", lambda name: FailingStudy)
    assert main(["-q", "study", "fig06", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err == ("vibroacoustic study: RuntimeError: MUMPS failed with error -9 (--debug "
                   "shows where)\n")
    log = (tmp_path / "vibroacoustic.log").read_text()  # where the traceback went
    assert "run ended by RuntimeError: MUMPS failed with error -9" in log
    assert "Traceback (most recent call last)" in log and 'raise RuntimeError("MUMPS' in log
    with pytest.raises(RuntimeError, match="error -9"):
        main(["-q", "--debug", "study", "fig06", "--out", str(tmp_path)])

    class InterruptedStudy:
        @staticmethod
        def run():
            raise KeyboardInterrupt

    monkeypatch.setattr(studies, "load", lambda name: InterruptedStudy)
    assert main(["-q", "study", "fig06", "--out", str(tmp_path)]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_terminal_is_quiet_and_the_log_file_has_the_run(tmp_path):
    """As a user runs it (a subprocess, with a real terminal handler): by default the
    terminal gets nothing but warnings and errors, while ``DIR/vibroacoustic.log`` gets
    the command line and the package's INFO messages; ``-v`` shows them on the terminal
    too. A second run appends to the log."""
    command = [sys.executable, "-m", "vibroacoustic", "study", "fig06", "--no-plots",
               "--out", str(tmp_path)]
    quiet = subprocess.run(command, capture_output=True, text=True, check=True)
    assert quiet.stderr == "" and quiet.stdout == ""
    log = (tmp_path / "vibroacoustic.log").read_text()
    assert "INFO vibroacoustic: vibroacoustic " in log and "study fig06 --no-plots" in log
    assert "fig06: 4 files in" in log
    verbose = subprocess.run(command[:3] + ["-v"] + command[3:], capture_output=True,
                             text=True, check=True)
    assert "INFO vibroacoustic: fig06: 4 files in" in verbose.stderr
    assert (tmp_path / "vibroacoustic.log").read_text().count("fig06: 4 files in") == 2


def test_console_entry_point_help():
    """The installed command answers --help (run as a subprocess, as a user would)."""
    out = subprocess.run([sys.executable, "-m", "vibroacoustic", "--help"], capture_output=True,
                         text=True, check=True)
    assert "study" in out.stdout and "usage: vibroacoustic" in out.stdout


def test_cli_mesh_option_only_for_finite_element_studies(capsys):
    assert main(["study", "fig06", "--mesh", "coarse"]) == 2
    assert "fig06 takes no --mesh" in capsys.readouterr().err


def test_cli_mesh_command_writes_msh_and_png(tmp_path, monkeypatch):
    """`vibroacoustic mesh ring1` builds (through the cache) and renders the O-ring."""
    monkeypatch.setenv("VIBROACOUSTIC_MESH_CACHE", str(tmp_path / "cache"))
    assert main(["-q", "mesh", "ring1", "--out", str(tmp_path / "out")]) == 0
    png = tmp_path / "out" / "ring1_coarse.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "out" / "ring1_coarse.msh").stat().st_size > 1000


def test_glider_study_writes_named_columns(tmp_path):
    """fig17 at one frequency, coarse mesh, in vacuo and in water: panels
    fig17<a|b>_<drive> and their 1/3-octave twins, columns <configuration>_<medium> of the
    insertion loss, captions and the validity limits (the physics is tested in
    tests/test_glider_sweep.py). The session's mesh cache: the coarse glider meshes are
    those of the other glider tests."""
    assert main(["-q", "study", "fig17", "--mesh", "coarse", "--out", str(tmp_path),
                 "--freq-min", "800", "--freq-max", "900", "--freq-count", "1"]) == 0
    folder = tmp_path / "fig17"
    for panel in ("a", "b"):
        for drive in ("x", "y", "z"):
            for suffix in ("", "_bands"):
                assert (folder / f"fig17{panel}_{drive}{suffix}.csv").exists()
    header = (folder / "fig17b_y.csv").read_text().splitlines()[0]
    assert header == "freq_hz,single_stage_water,two_stage_water"
    header = (folder / "fig17a_z.csv").read_text().splitlines()[0]
    assert header == ("freq_hz,single_stage_vacuum,two_stage_vacuum,single_stage_lumped,"
                      "two_stage_lumped")
    assert (folder / "fig17a_x.png").stat().st_size > 1000
    # snapshots by default, at the sweep frequency nearest to 500, 1000 and 2000 Hz (800,
    # written once)
    fields = sorted(p.name for p in (folder / "fields").iterdir())
    assert fields == sorted(f"{m}_{c}_{d}_800Hz.vtu" for m in ("vacuum", "water")
                            for c in ("none", "single_stage", "two_stage")
                            for d in ("x", "y", "z"))
    meta = json.loads((folder / "metadata.json").read_text())
    caption = meta["panels"]["fig17b_y"]["caption"]
    assert "damped rubber" in caption and "drive y" in caption and "'coarse'" in caption
    # the coarse mesh resolves the frame's bending to 771 Hz only: marked on every panel
    # whose frequencies reach above it
    assert meta["panels"]["fig17b_y"]["valid_up_to_hz"] == pytest.approx(771, abs=1)
    assert meta["model"]["drives"] == ["x", "y", "z"]
    # results.nc: the dataset the CSVs were written from (CSV: 10 significant digits)
    with xr.open_dataset(folder / "results.nc", engine="h5netcdf") as ds:
        assert list(ds["medium"].values) == ["vacuum", "water"]
        assert list(ds["configuration"].values) == ["none", "single_stage", "two_stage"]
        assert list(ds["drive"].values) == ["x", "y", "z"]
        np.testing.assert_array_equal(ds["freq_hz"].values, [800.0])
        _, columns = read_panel_csv(folder / "fig17b_y.csv")
        np.testing.assert_allclose(
            ds["insertion_loss_db"].sel(medium="water", configuration="two_stage",
                                        drive="y").values,
            columns["two_stage_water"], rtol=1e-9)
        assert ds["insertion_loss_db"].attrs["units"] == "dB"
        assert ds["wing_accel_vector"].dims[-1] == "complex"
        assert "fractional" in ds.attrs["damping"]
        assert ds.attrs["mesh_preset"] == "coarse"
        assert "vacuum: " in ds.attrs["mesh"] and "water: " in ds.attrs["mesh"]


@pytest.mark.parametrize("flags, expected", [([], "fields"), (["--no-fields"], None)])
def test_cli_passes_the_snapshot_folder(tmp_path, monkeypatch, flags, expected):
    """Glider studies get ``fields_dir = DIR/<study>/fields`` unless --no-fields; studies
    without a ``fields_dir`` parameter get none (a stand-in study records the call)."""
    calls = {}

    class FakeStudy:
        @staticmethod
        def run(mesh="coarse", fields_dir=None):
            calls["fields_dir"] = fields_dir
            f = np.array([1.0, 2.0])
            return StudyResult("fig17", (Panel("p", "t", f, {"a": f}, "y"),), {})

    monkeypatch.setattr(studies, "load", lambda name: FakeStudy)
    assert main(["-q", "study", "fig17", "--out", str(tmp_path), "--no-plots", *flags]) == 0
    want = None if expected is None else tmp_path / "fig17" / expected
    assert calls["fields_dir"] == want


@pytest.mark.parametrize("flags, expected", [
    ([], {"checkpoint_dir": "checkpoints"}),
    (["--no-checkpoint"], {}),
    (["--checkpoint", "elsewhere", "--workers", "2"],
     {"checkpoint_dir": "elsewhere", "n_workers": 2}),
    (["--no-checkpoint", "--scheduler", "tcp://10.0.0.5:8786"],
     {"scheduler": "tcp://10.0.0.5:8786"}),
])
def test_cli_passes_the_sweep_options(tmp_path, monkeypatch, flags, expected):
    """--checkpoint (default DIR/checkpoints), --no-checkpoint, --workers and --scheduler
    reach the study as ``sweep_options`` (a stand-in study records them)."""
    calls = {}

    class FakeStudy:
        @staticmethod
        def run(mesh="coarse", sweep_options=None):
            calls["sweep_options"] = sweep_options
            f = np.array([1.0, 2.0])
            return StudyResult("fig17", (Panel("p", "t", f, {"a": f}, "y"),), {})

    monkeypatch.setattr(studies, "load", lambda name: FakeStudy)
    monkeypatch.chdir(tmp_path)
    assert main(["-q", "study", "fig17", "--out", "out", "--no-plots", *flags]) == 0
    if "checkpoint_dir" in expected:
        base = Path("out") if expected["checkpoint_dir"] == "checkpoints" else Path()
        expected = {**expected, "checkpoint_dir": base / expected["checkpoint_dir"]}
    assert calls["sweep_options"] == expected


@pytest.mark.parametrize("study, argv, message", [
    ("fig17", ["--workers", "0"], "workers=0 is not allowed: must be >= 1"),
    ("fig17", ["--workers", "2", "--scheduler", "tcp://h:8786"],
     "--workers is not allowed with --scheduler"),
    ("fig17", ["--checkpoint", "x", "--no-checkpoint"], "not allowed together"),
    ("fig06", ["--workers", "2"], "fig06 takes no --scheduler/--workers"),
])
def test_cli_sweep_options_are_checked(study, argv, message, capsys):
    assert main(["study", study, *argv]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("flags, expected", [
    ([], {}),
    (["--paper"], {"paper": True}),
    (["--damping", "none", "--drives", "x,rx", "--surface-average", "mean_abs"],
     {"model": {"damping": "none", "drives": ("x", "rx"), "surface_average": "mean_abs",
                "buoyancy": "neutral", "glider": None}}),
    (["--paper", "--damping", "0.1"],
     {"paper": True, "model": {"damping": 0.1, "drives": ("x",),
                               "surface_average": "mean_abs", "buoyancy": "paper",
                               "glider": None}}),
])
def test_cli_passes_the_glider_model(tmp_path, monkeypatch, flags, expected):
    """--paper, --damping, --drives, --surface-average and --buoyancy reach a glider study as
    ``paper`` and a ``model`` (the default model, or the paper's with --paper, changed by
    the flags given); a stand-in study records them."""
    calls = {}

    class FakeStudy:
        @staticmethod
        def run(mesh="default", model=None, paper=False):
            calls.update(model=model, paper=paper)
            f = np.array([1.0, 2.0])
            return StudyResult("fig17", (Panel("p", "t", f, {"a": f}, "y"),), {})

    monkeypatch.setattr(studies, "load", lambda name: FakeStudy)
    assert main(["-q", "study", "fig17", "--out", str(tmp_path), "--no-plots", *flags]) == 0
    assert calls["paper"] == expected.get("paper", False)
    model = calls["model"]
    assert (None if model is None else model.as_dict()) == expected.get("model")


def test_cli_passes_the_damping_to_ring_studies(tmp_path, monkeypatch):
    """A study with a ``damping`` parameter (the ring studies) gets --damping as given."""
    calls = {}

    class FakeStudy:
        @staticmethod
        def run(mesh="coarse", damping="viscoelastic"):
            calls["damping"] = damping
            f = np.array([1.0, 2.0])
            return StudyResult("fig12", (Panel("p", "t", f, {"a": f}, "y"),), {})

    monkeypatch.setattr(studies, "load", lambda name: FakeStudy)
    assert main(["-q", "study", "fig12", "--out", str(tmp_path), "--no-plots",
                 "--damping", "0.05"]) == 0
    assert calls["damping"] == 0.05


@pytest.mark.parametrize("study, argv, message", [
    ("fig17", ["--damping", "lots"], "damping='lots' is not allowed"),
    ("fig17", ["--damping", "-0.1"], "damping='-0.1' is not allowed"),
    ("fig17", ["--drives", "w"], "drive"),
    ("fig06", ["--damping", "none"], "fig06 takes no --damping"),
    ("fig12", ["--drives", "x"], "fig12 takes no --drives"),
])
def test_cli_model_options_are_checked(study, argv, message, capsys):
    assert main(["study", study, *argv]) == 2
    assert message in capsys.readouterr().err


def test_the_studies_paper_model_is_the_library_one():
    """``--paper`` runs the same model as ``GliderSweep(**PAPER_OPTIONS)`` (the claim tests
    and the paper's regression values use the latter)."""
    from studies._glider import PAPER_MODEL
    from vibroacoustic.models.glider import PAPER_OPTIONS

    assert PAPER_MODEL.sweep_options() == dict(PAPER_OPTIONS)


def test_a_panel_of_one_frequency_plots_a_marker(tmp_path):
    """One frequency (a study run at one point): the plot shows it as a marker in a band
    around it, with the shading above the resolved frequency, and matplotlib warns of no
    singular axis."""
    import warnings

    from matplotlib.image import imread

    from vibroacoustic.plotting import plot_panel

    panel = Panel("one", "one point", np.array([800.0]), {"a": np.array([3.0])}, "dB",
                  valid_up_to_hz=771.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path = plot_panel(panel, tmp_path / "one.png")
    assert imread(path).shape[0] > 100
