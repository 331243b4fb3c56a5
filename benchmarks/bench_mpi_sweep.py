"""One glider sweep on one process and on ``mpirun -n N`` processes (the ``"petsc"`` back-end).

The glider (two-stage isolation, drive x, the default damped model) is swept three times
(the reduced-order sweep, or ``--method direct``), each in a fresh process:

1. sequential MUMPS (python-mumps), the project's default back-end;
2. MUMPS through PETSc on one process;
3. MUMPS through PETSc on ``N`` MPI processes (``mpirun -n N``), which factorise each
   expansion point together; every process assembles the same model.

Printed: the unknowns, the wall time, the expansion points, the factorisation time, MUMPS's
memory in all and on its largest process (``INFOG(22)``, ``INFOG(21)``), each process's
peak resident memory, and the largest difference of the wing acceleration level (dB) from
run 1 over all frequencies. On two cores ``N = 2`` cannot be faster; the point is the
memory of the factors spreading over the processes. The reduced sweeps agree to within
their tolerance (``--tol``, default 1e-3: their bases are built from solutions that differ
in round-off); direct solves agree to round-off. ``--refinement-steps`` adds iterative
refinement to the PETSc runs' solves (measured on the coarse glider: no closer than the
spread between runs, docs/cluster.md).

Usage::

    python benchmarks/bench_mpi_sweep.py [--mesh coarse] [--medium water] [-n 2]
                                         [--freq-min 10 --freq-max 2000 --freq-count 1991]
                                         [--method reduced|direct] [--tol 1e-3]
                                         [--refinement-steps 0] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CHILD = r"""
import json, resource, sys, time
import numpy as np
backend, mesh, medium, out = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
freqs = np.linspace(float(sys.argv[5]), float(sys.argv[6]), int(sys.argv[7]))
method, tol, steps = sys.argv[8], float(sys.argv[9]), int(sys.argv[10])
import vibroacoustic.solve.methods as methods
import vibroacoustic.solve.reduced.sweep as reduced
from vibroacoustic.models.glider import GliderSweep
records = []
factorize = reduced.factorize
def recorded(matrix, **options):
    if backend == "petsc" and steps:
        options["refinement_steps"] = steps
    lu = factorize(matrix, **options)
    records.append(lu.metadata)
    return lu
reduced.factorize = methods.factorize = recorded
rank = 0
if backend == "petsc":
    from vibroacoustic.solve.petsc import mpi_rank_and_size
    rank = mpi_rank_and_size()[0]
start = time.perf_counter()
sweep = GliderSweep(("two_stage",), medium=medium, sizing=mesh, drives=("x",),
                    backend=backend)
setup = time.perf_counter() - start
result = sweep.run(freqs, progress=False, method=method, tol=tol)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
report = {"rank": rank, "peak_rss_bytes": peak, "setup_s": setup,
          "wall_s": time.perf_counter() - start, "unknowns": int(sweep.n_unknowns),
          "factorisations": records}
if rank == 0:
    np.save(out + ".npy", result.acceleration_level_db("two_stage"))
with open(f"{out}.rank{rank}.json", "w") as f:
    json.dump(report, f, default=str)
"""


def _run(command: list[str], env: dict[str, str]) -> None:
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command[:4])} ... failed ({done.returncode}):\n"
                           f"{done.stderr[-3000:]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="coarse")
    parser.add_argument("--medium", default="water")
    parser.add_argument("-n", type=int, default=2, help="MPI processes of run 3")
    parser.add_argument("--freq-min", type=float, default=10.0)
    parser.add_argument("--freq-max", type=float, default=2000.0)
    parser.add_argument("--freq-count", type=int, default=1991)
    parser.add_argument("--method", choices=("reduced", "direct"), default="reduced")
    parser.add_argument("--tol", type=float, default=1e-3, help="the reduced sweep's tolerance")
    parser.add_argument("--refinement-steps", type=int, default=0,
                        help="iterative refinement steps in the PETSc runs' solves (MUMPS "
                             "ICNTL(10)); default none")
    parser.add_argument("--json", type=Path, help="also write the measurements here")
    args = parser.parse_args()
    if args.n < 1:
        parser.error(f"-n {args.n} is not allowed: must be >= 1")
    if args.refinement_steps < 0:
        parser.error(f"--refinement-steps {args.refinement_steps} is not allowed: must be >= 0")
    launcher = shutil.which("mpirun") or shutil.which("mpiexec")
    if launcher is None:
        parser.error("no mpirun or mpiexec on PATH: install Open MPI (scripts/setup_petsc.sh)")

    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    grid = [str(args.freq_min), str(args.freq_max), str(args.freq_count), args.method,
            str(args.tol), str(args.refinement_steps)]
    runs = {"mumps, 1 process": ("mumps", 1), "petsc, 1 process": ("petsc", 1),
            f"petsc, {args.n} MPI processes": ("petsc", args.n)}
    measured: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, (backend, n) in runs.items():
            out = str(Path(tmp) / label.replace(" ", "_").replace(",", ""))
            child = [sys.executable, "-c", CHILD, backend, args.mesh, args.medium, out, *grid]
            if n > 1:
                # one OpenMP thread per process: n processes share the cores
                child = [launcher, "-n", str(n), "--oversubscribe", "-x", "OMP_NUM_THREADS=1",
                         *child]
            _run(child, env)
            ranks = [json.loads(Path(f"{out}.rank{r}.json").read_text()) for r in range(n)]
            level = np.load(out + ".npy")
            measured[label] = {"ranks": ranks, "level_db": level}
    reference = measured["mumps, 1 process"]["level_db"]
    print(f"{args.mesh} glider, {args.medium}, two stage, drive x, {args.freq_count} "
          f"frequencies {args.freq_min:g}-{args.freq_max:g} Hz: "
          f"{measured['mumps, 1 process']['ranks'][0]['unknowns']} unknowns")
    print(f"method {args.method}" + (f", tol {args.tol:g}" if args.method == "reduced" else "")
          + f", {args.refinement_steps} refinement steps in the PETSc solves")
    print(f"{'run':<24} {'wall s':>8} {'points':>7} {'factor s':>9} {'MUMPS MB':>9} "
          f"{'largest MB':>11} {'peak RSS GiB per process':>26} {'max |dL| dB':>12}")
    table = {}
    for label, m in measured.items():
        first = m["ranks"][0]
        facts = first["factorisations"]
        factor_s = sum(float(f["factor_time_s"]) for f in facts)
        memory = max((f.get("memory_mb") for f in facts if f.get("memory_mb")), default=None)
        largest = max((f.get("memory_mb_largest_process") for f in facts
                       if f.get("memory_mb_largest_process")), default=None)
        peaks = [r["peak_rss_bytes"] / 2**30 for r in m["ranks"]]
        diff = float(np.nanmax(np.abs(m["level_db"] - reference)))
        table[label] = {"wall_s": first["wall_s"], "expansion_points": len(facts),
                        "factor_s": factor_s, "mumps_mb": memory, "largest_process_mb": largest,
                        "peak_rss_gib": peaks, "max_level_difference_db": diff}
        print(f"{label:<24} {first['wall_s']:8.1f} {len(facts):7d} {factor_s:9.1f} "
              f"{memory if memory is not None else '-':>9} "
              f"{largest if largest is not None else '-':>11} "
              f"{' / '.join(f'{p:.2f}' for p in peaks):>26} {diff:12.2e}")
    if args.json is not None:
        args.json.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()},
                                         "runs": table}, indent=1))


if __name__ == "__main__":
    main()
