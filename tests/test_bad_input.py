"""Bad input, table-driven: the command line, case files and the Python API each refuse a
mistake before any work, in one message that names the input (option, key path or
parameter) and its value.

Every case here fails before a mesh is built or a matrix assembled, so the table runs in
seconds. More case-file mistakes, including those that need the mesh, are in
``tests/test_case_file.py`` (``test_bad_case_files_are_refused_naming_the_key`` and
``test_case_that_does_not_fit_its_mesh_is_refused_before_assembly``); GliderSweep's in
``tests/test_glider_sweep.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from geometry import FluidDomain, GliderGeometry
from geometry.rings import RingGeometry
from geometry.sizing import sizing_preset
from vibroacoustic.cli import main
from vibroacoustic.materials import AIR, WATER, FluidMaterial, SolidMaterial
from vibroacoustic.models.band_split import box_sizing, sweep_in_bands
from vibroacoustic.models.glider import GliderSweep
from vibroacoustic.parallel import run_tasks
from vibroacoustic.physics.box_pml import BoxPMLProfile
from vibroacoustic.solve import factorize
from vibroacoustic.solve.methods import Direct, Reduced

GLIDER = ["study", "fig17"]
FREQ = ["--freq-min", "10", "--freq-max", "100"]

# (argv, the words the one-line message must hold); each exits with status 2
CLI_CASES = [
    (["study"], "give a NAME"),
    (["study", "fig99"], "study='fig99' is not allowed"),
    (["study", "fig06", "--mesh", "coarse"], "fig06 takes no --mesh"),
    (["study", "fig06", "--paper"], "fig06 takes no --paper"),
    (["study", "fig06", "--drives", "x"], "fig06 takes no --drives"),
    (["study", "fig06", "--workers", "2"], "fig06 takes no --scheduler/--workers"),
    (["solve", "case.toml", "--workers", "0"], "workers=0 is not allowed: must be >= 1"),
    (["solve", "case.toml", "--scheduler", "localhost"],
     "scheduler='localhost' is not allowed"),
    (GLIDER + ["--freq-min", "500", "--freq-max", "100", "--freq-count", "3"],
     "freq_min=500.0 is not allowed: must be below freq_max=100.0"),
    (GLIDER + ["--freq-min", "0", "--freq-max", "100", "--freq-count", "3"],
     "freq_min=0.0 is not allowed: must be a finite number > 0"),
    (GLIDER + FREQ + ["--freq-count", "0"], "freq_count=0 is not allowed"),
    (GLIDER + FREQ + ["--freq-count", "1000000"], "freq_count=1000000 is not allowed"),
    (GLIDER + ["--freq-min", "-1", "--freq-max", "100", "--freq-count", "3"],
     "freq_min=-1.0 is not allowed"),
    (GLIDER + ["--freq-min", "nan", "--freq-max", "100", "--freq-count", "3"],
     "freq_min=nan is not allowed"),
    (GLIDER + ["--freq-min", "10"], "--freq-min, --freq-max and --freq-count go together"),
    (GLIDER + ["--damping", "foo"], "damping='foo' is not allowed"),
    (GLIDER + ["--damping", "-0.1"], "damping='-0.1' is not allowed"),
    (GLIDER + ["--damping", "inf"], "damping='inf' is not allowed"),
    (GLIDER + ["--workers", "0"], "workers=0 is not allowed"),
    (GLIDER + ["--workers", "2", "--scheduler", "tcp://h:1"],
     "--workers is not allowed with --scheduler"),
    (GLIDER + ["--checkpoint", "d", "--no-checkpoint"],
     "--checkpoint and --no-checkpoint are not allowed together"),
    (GLIDER + ["--drives", "x,q"], "drive='q' is not allowed"),
    (GLIDER + ["--drives", ","], "drives=() is not allowed"),
    (["solve", "missing.toml"], "case file 'missing.toml' does not exist"),
]

# argparse's own refusals: status 2, the option and its choices named
ARGPARSE_CASES = [
    (["mesh", "ring3"], "invalid choice: 'ring3'"),
    (GLIDER + ["--mesh", "huge"], "argument --mesh: invalid choice: 'huge'"),
    (GLIDER + ["--surface-average", "max"], "argument --surface-average: invalid choice"),
    (GLIDER + ["--buoyancy", "sinking"], "argument --buoyancy: invalid choice: 'sinking'"),
    (GLIDER + ["--freq-count", "many"], "argument --freq-count: invalid int value: 'many'"),
]

# case files through the command: (file bytes, the words of the message)
CASE_FILES = [
    (b"\xff\xfe[mesh]\n", "not UTF-8 text"),
    (b"[mesh\nfile = 1\n", "not valid TOML"),
    (b"[meshes]\nfile = 'x.msh'\n", "meshes: unknown key"),
    (b"[mesh]\nfile = 'none.msh'\n", "frequencies: required section [frequencies] is missing"),
    (b"[mesh]\nfile = 'none.msh'\n[frequencies]\nvalues_hz = [100.0]\n[medium]\n"
     b"kind = 'vacuum'\n[materials.a]\npreset = 'aluminium'\n[loads.s]\n"
     b"force_n = [0.0, 0.0, 1.0]\n", "none.msh' does not exist"),
    (b"[case]\nname = 3\n", "case.name=3 is not allowed"),
]


def _solid(**change):
    values = dict(name="a", density=2700.0, youngs_modulus=7e10, poisson_ratio=0.33)
    return SolidMaterial(**{**values, **change})


# (call, the words of the ValueError); none builds a mesh
API_CASES = [
    (lambda: GliderGeometry(hull_radius="0.1"), "hull_radius='0.1' is not allowed"),
    (lambda: GliderGeometry(hull_radius=float("nan")), "hull_radius=nan is not allowed"),
    (lambda: GliderGeometry(wing_span=-0.1), "wing_span=-0.1 is not allowed"),
    (lambda: RingGeometry(0.05, -0.01, 0.02), "thickness=-0.01 is not allowed"),
    (lambda: FluidDomain(WATER, clearance=0.0), "clearance=0.0 is not allowed"),
    (lambda: FluidDomain(WATER, pml_thickness=float("inf")), "pml_thickness=inf"),
    (lambda: FluidDomain(WATER, shape="cylinder"), "shape='cylinder' is not allowed"),
    (lambda: sizing_preset("tiny"), "sizing='tiny' is not allowed"),
    (lambda: FluidMaterial("w", float("nan"), 1500.0), "density=nan is not allowed"),
    (lambda: FluidMaterial("w", 1000.0, -1.0), "sound_speed=-1.0 is not allowed"),
    (lambda: _solid(poisson_ratio=0.5), "poisson_ratio=0.5 is not allowed"),
    (lambda: _solid(density="heavy"), "density='heavy' is not allowed"),
    (lambda: _solid(loss_factor=-0.1), "loss_factor=-0.1 is not allowed"),
    (lambda: BoxPMLProfile((-1, -1, -1), (1, 1, 1), 0.0, 343.0), "thickness=0.0"),
    (lambda: BoxPMLProfile((1, -1, -1), (-1, 1, 1), 0.1, 343.0),
     "lower=[1.0, -1.0, -1.0], upper=[-1.0, 1.0, 1.0] are not allowed"),
    (lambda: BoxPMLProfile((-1, -1, -1), (1, 1, 1), 0.1, 343.0, termination="soft"),
     "termination='soft' is not allowed"),
    (lambda: factorize(sp.eye(3), backend="umfpack"), "backend='umfpack' is not allowed"),
    (lambda: factorize(sp.random(3, 4, density=0.5)), "matrix.shape=(3, 4) is not allowed"),
    (lambda: factorize(sp.csr_matrix(np.array([[1.0, np.nan], [0.0, 1.0]]))),
     "NaN or infinite"),
    (lambda: factorize(sp.eye(3), backend="superlu").solve([1.0, np.nan, 0.0]),
     "rhs[1]=nan is not allowed"),
    (lambda: Direct(chunks=0), "chunks=0 is not allowed"),
    (lambda: Direct(backend="x"), "backend='x' is not allowed"),
    (lambda: Reduced(tol=-1.0), "tol=-1.0 is not allowed"),
    (lambda: GliderSweep(medium="oil"), "medium='oil' is not allowed"),
    (lambda: GliderSweep(drives=("q",)), "drive='q' is not allowed"),
    (lambda: GliderSweep(configuration_names=("three",)), "configuration='three'"),
    (lambda: GliderSweep(medium="water", power_method="x"), "power_method='x'"),
    (lambda: GliderSweep(medium="water", coupling="x"), "coupling='x' is not allowed"),
    (lambda: GliderSweep(medium="vacuum", coupling="one_way"),
     "coupling='one_way' is not allowed with medium='vacuum'"),
    (lambda: GliderSweep(medium="vacuum", pml_absorption=2.0),
     "pml_absorption=2.0 is not allowed with medium='vacuum'"),
    (lambda: GliderSweep(buoyancy="sink"), "buoyancy='sink' is not allowed"),
    (lambda: GliderSweep(surface_average="max"), "surface_average='max' is not allowed"),
    (lambda: GliderSweep(sizing="tiny"), "sizing='tiny' is not allowed"),
    (lambda: sweep_in_bands([], [100.0]), "bands=[] is not allowed"),
    (lambda: sweep_in_bands([{}], [-1.0]), "frequencies_hz[0]=-1.0 is not allowed"),
    (lambda: sweep_in_bands([{}, {}], [100.0]), "bands[1] is not allowed"),
    (lambda: box_sizing("coarse", AIR, -0.1), "size=-0.1 is not allowed"),
    (lambda: run_tasks(abs, [1], checkpoint=object()),
     "checkpoint of type object is not allowed"),
]


def test_the_table_is_large_enough():
    assert len(CLI_CASES) + len(ARGPARSE_CASES) + len(CASE_FILES) + len(API_CASES) >= 60


@pytest.mark.parametrize("argv, words", CLI_CASES + ARGPARSE_CASES,
                         ids=[" ".join(a) for a, _ in CLI_CASES + ARGPARSE_CASES])
def test_the_command_refuses_in_one_line(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written, and nothing is read from here
    try:
        status = main(["-q"] + argv)
    except SystemExit as stop:  # argparse
        status = stop.code
    err = capsys.readouterr().err
    assert status == 2
    assert words in err, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text, words", CASE_FILES, ids=[w for _, w in CASE_FILES])
def test_a_bad_case_file_is_refused_in_one_line(text, words, capsys, tmp_path):
    case = tmp_path / "case.toml"
    case.write_bytes(text)
    assert main(["solve", str(case), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and str(case) in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("call, words", API_CASES, ids=[w for _, w in API_CASES])
def test_the_api_refuses_naming_the_parameter(call, words):
    with pytest.raises(ValueError) as caught:
        call()
    assert words in str(caught.value)
