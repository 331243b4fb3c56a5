"""The ``"petsc"`` back-end (vibroacoustic.solve.petsc): MUMPS through PETSc, full rank and
block low-rank, on one process and under ``mpirun -n 2``.

Needs petsc4py built for complex scalars (``scripts/setup_petsc.sh``); the module is
skipped without it. Exact solutions: a manufactured one (``b = A x0`` for a random ``x0``)
on a complex shifted 3-D Laplacian, whose condition number (about 2e3 at n = 27,000) puts
a backward-stable LU's forward error near 1e-13; and the breathing aluminium shell in water
of ``examples/shell_in_water.toml`` (Junger & Feit, via ``tests/test_case_file.py``'s
closed form), solved by ``vibroacoustic solve`` on one and on two MPI processes; and the
hysteretic chain of ``tests/test_reduced_sweep.py`` (modal closed form), swept by the
reduced-order sweep on two MPI processes.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

pytest.importorskip("petsc4py", reason="the 'petsc' back-end needs petsc4py "
                    "(scripts/setup_petsc.sh)")

from meshes import example_shell_mesh  # noqa: E402
from test_case_file import A, _shell_exact  # noqa: E402
from vibroacoustic.case import solve_case  # noqa: E402
from vibroacoustic.materials import WATER  # noqa: E402
from vibroacoustic.solve.direct import available_backends, default_backend, factorize  # noqa: E402

from exact.spheres import pulsating_sphere_impedance  # noqa: E402

pytestmark = pytest.mark.petsc

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _shifted_laplacian(n: int) -> sp.csc_matrix:
    """``-Laplacian - (0.5 + 0.05 i) I`` on an ``n^3`` grid (7-point stencil): complex,
    indefinite, lossy, like a damped Helmholtz operator."""
    e = np.ones(n)
    t = sp.diags([-e[:-1], 2 * e, -e[:-1]], [-1, 0, 1])
    i = sp.eye(n)
    lap = sp.kron(sp.kron(t, i), i) + sp.kron(sp.kron(i, t), i) + sp.kron(sp.kron(i, i), t)
    return (lap - (0.5 + 0.05j) * sp.eye(n ** 3)).tocsc()


@pytest.fixture(scope="module")
def system():
    a = _shifted_laplacian(30)  # 27,000 unknowns: fronts large enough for BLR to compress
    x0 = np.random.default_rng(0).standard_normal((a.shape[0], 2)) * (1 + 0.5j)
    return a, x0, a @ x0


def _error(x, x0):
    return np.abs(x - x0).max() / np.abs(x0).max()


def test_petsc_is_available_but_never_the_automatic_choice():
    assert "petsc" in available_backends()
    assert default_backend() != "petsc"


def test_full_rank_solves_to_round_off(system):
    """Measured: forward error 1.0e-15, two right-hand sides at once."""
    a, x0, b = system
    lu = factorize(a, backend="petsc")
    assert _error(lu.solve(b), x0) < 1e-12
    assert _error(lu.solve(b[:, 0]), x0[:, 0]) < 1e-12
    meta = lu.metadata
    assert meta["backend"] == "petsc" and meta["mpi_processes"] == 1
    assert meta["compressed_entries"] is None and meta["factor_entries"] > a.nnz
    assert meta["versions"]["petsc"].startswith("3.")


def test_real_systems_give_real_solutions(system):
    """The real part of the Laplacian shifted to positive definite (``+ 0.5 I``), whose
    condition number (about 25) keeps the error near 1e-15."""
    a, x0, _ = system
    real = sp.csc_matrix(a.real + sp.eye(a.shape[0]))
    x = factorize(real, backend="petsc").solve(real @ x0[:, 0].real)
    assert x.dtype == np.float64 and _error(x, x0[:, 0].real) < 1e-12


def test_block_low_rank_compresses_and_refinement_restores_round_off(system):
    """BLR drops blocks below ``eps`` (relative): the factors shrink and the solve is only
    as accurate as ``eps`` times the condition number; iterative refinement brings it
    back. Measured at eps = 1e-4: 85 % of the full-rank entries, error 2.7e-4 without
    refinement, 3.5e-14 with three steps; at 1e-8: 97 %, 2.3e-8 and 8.9e-16 with two."""
    a, x0, b = system
    full = factorize(a, backend="petsc").metadata["factor_entries"]
    loose = factorize(a, backend="petsc", blr_tolerance=1e-4)
    assert loose.metadata["compressed_entries"] < 0.95 * full
    assert 1e-6 < _error(loose.solve(b), x0) < 1e-2  # dropped blocks do show
    refined = factorize(a, backend="petsc", blr_tolerance=1e-4, refinement_steps=3)
    assert _error(refined.solve(b), x0) < 1e-12


def test_out_of_core_factors_solve_the_same(system, tmp_path, monkeypatch):
    monkeypatch.setenv("MUMPS_OOC_TMPDIR", str(tmp_path))
    a, x0, b = system
    assert _error(factorize(a, backend="petsc", out_of_core=True).solve(b), x0) < 1e-12


def _resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="needs /proc (Linux)")
def test_a_dropped_factorisation_returns_its_memory(system):
    """A factorisation's MUMPS memory goes with the object: left to petsc4py's garbage
    collection it stayed (measured: +170 MB per factorisation of this system, 5 in a row
    grew the process from 0.30 to 0.98 GB; with the explicit destroy, 0.30 to 0.30 GB).
    Allowed: 100 MB over five factorisations, less than one leaked factorisation."""
    a, _, b = system
    factorize(a, backend="petsc").solve(b)  # PETSc's own one-off allocations
    before = _resident_bytes()
    for _ in range(5):
        lu = factorize(a, backend="petsc")
        lu.solve(b)
        del lu
    assert _resident_bytes() - before < 100 * 2**20


@pytest.mark.parametrize("options, message", [
    ({"blr_tolerance": 2.0}, r"blr_tolerance=2.0 is not allowed: must be None"),
    ({"blr_tolerance": 0}, r"blr_tolerance=0 is not allowed"),
    ({"refinement_steps": -1}, r"refinement_steps=-1 is not allowed"),
    ({"out_of_core": "auto"}, r"out_of_core='auto' is not allowed: must be True or False"),
    ({"pivot_tol": 1.5}, r"pivot_tol=1.5 is not allowed"),
    ({"ordering": "scotch"}, r"option\(s\) \['ordering'\] are not allowed for backend='petsc'"),
])
def test_bad_options_are_refused_by_name(options, message):
    with pytest.raises(ValueError, match=message):
        factorize(sp.eye(3, format="csc"), backend="petsc", **options)


def _case(folder: Path, backend: str) -> Path:
    text = (EXAMPLES / "shell_in_water.toml").read_text()
    line = next(t for t in text.splitlines() if t.startswith("backend = "))
    path = folder / f"shell_{backend}.toml"
    path.write_text(text.replace(line, f'backend = "{backend}"'))
    return path


def _mpirun() -> list[str]:
    launcher = shutil.which("mpirun") or shutil.which("mpiexec")
    if launcher is None:
        pytest.skip("no mpirun on PATH")
    return [launcher, "-n", "2"] + (["--oversubscribe"] if "openmpi" in
                                    os.path.realpath(launcher).lower() else [])


def test_two_mpi_processes_solve_the_case_as_one(tmp_path):
    """``mpirun -n 2 vibroacoustic solve`` on the example shell in water: the results equal
    the sequential MUMPS back-end's to round-off (measured 1e-15 relative on a 3-D
    Laplacian), only the first process writes them, and they are the closed form's
    (sound power within 0.05 dB, as tests/test_case_file.py asks of one process)."""
    example_shell_mesh(tmp_path / "shell.msh")
    serial = solve_case(_case(tmp_path, "mumps"))
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMP_NUM_THREADS": "1"}
    out = tmp_path / "mpi"
    run = subprocess.run(_mpirun() + [sys.executable, "-m", "vibroacoustic", "-q", "solve",
                                      str(_case(tmp_path, "petsc")), "--out", str(out)],
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    import xarray as xr

    with xr.open_dataset(out / "results.nc", engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["freq_hz"].values, serial.freq_hz)
        for name, column in serial.columns.items():
            np.testing.assert_allclose(ds[name].values, column, rtol=1e-9, err_msg=name)
    import json

    solver = json.loads((out / "metadata.json").read_text())["solver"]
    assert solver["backend"] == "petsc" and solver["mpi_processes"] == 2
    for i, f in enumerate(serial.freq_hz):
        omega = 2 * np.pi * f
        u_a, _ = _shell_exact(f)
        z0 = pulsating_sphere_impedance(radius=A, omega=omega, density=WATER.density,
                                        sound_speed=WATER.sound_speed)
        exact = 0.5 * z0.real * abs(omega * u_a) ** 2 * 4 * np.pi * A ** 2
        assert abs(10 * np.log10(serial.columns["sound_power_w"][i] / exact)) < 0.05


REDUCED_SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[2])
from test_reduced_sweep import FREQS, N, _chain, _force
from vibroacoustic.solve.petsc import mpi_rank_and_size
from vibroacoustic.solve.reduced import reduced_sweep
result = reduced_sweep(_chain(), _force(), FREQS, output_rows=[N - 1], backend="petsc")
rank, size = mpi_rank_and_size()
np.save(f"{sys.argv[1]}/tip{rank}.npy", result.restrict([N - 1])[0])
with open(f"{sys.argv[1]}/points{rank}.json", "w") as f:
    json.dump({"size": size, "expansion_hz": result.expansion_hz}, f)
"""


def test_a_reduced_sweep_on_two_mpi_processes(tmp_path):
    """The reduced sweep of tests/test_reduced_sweep.py's hysteretic chain (400 frequencies
    over about 40 resonances) on ``mpirun -n 2``: both processes choose the same
    expansion points (each gets the whole solution of every factorisation, so their
    greedy decisions agree) and the tip response is within 0.01 dB of the modal closed
    form, as the sequential sweep's test asks."""
    import json

    from test_reduced_sweep import FREQS, _force, _modal, _tip

    script = tmp_path / "reduced.py"
    script.write_text(REDUCED_SCRIPT)
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMP_NUM_THREADS": "1"}
    run = subprocess.run(_mpirun() + [sys.executable, str(script), str(tmp_path),
                                      str(Path(__file__).parent)],
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    points = [json.loads((tmp_path / f"points{r}.json").read_text()) for r in (0, 1)]
    assert points[0]["size"] == 2 and points[0]["expansion_hz"] == points[1]["expansion_hz"]
    tips = [np.load(tmp_path / f"tip{r}.npy") for r in (0, 1)]
    np.testing.assert_array_equal(tips[0], tips[1])
    exact = np.array([_tip(_modal(_force(), 2 * np.pi * f))[0] for f in FREQS])
    assert np.abs(20 * np.log10(np.abs(tips[0]) / exact)).max() < 0.01
