"""MUMPS block low-rank (BLR) factorisation against full rank, on the glider's own matrix.

``--binding petsc`` runs every case through PETSc's MUMPS interface instead (the
``"petsc"`` back-end, :mod:`vibroacoustic.solve.petsc`), on the default threads and stack,
and ``--refinement K`` adds ``K`` steps of iterative refinement to each BLR solve.

The glider's coupled operator ``A(omega)`` (two-stage isolation, water by default) at one
frequency, symmetrically scaled as the reduced sweep scales it, factorised by python-mumps in core, full rank and with BLR
(``ICNTL(35) = 2``, tolerance ``CNTL(7) = eps``), each in its own process. Printed per run:
the factorisation's time (analysis and factorisation), the entries of the factors
(``INFOG(29)``; with BLR the compressed ones, ``INFOG(35)``), the memory MUMPS used
(``INFOG(22)``, MB), the relative residual of one solve and the solution's relative
difference from the full-rank one on the wing's unknowns (the response the studies
read), and the ratios to full rank.

On this machine's Debian MUMPS 5.5.1 a BLR factorisation crashes the process (SIGSEGV)
unless it runs on one OpenMP thread and with an unlimited stack: each BLR run is started
with ``OMP_NUM_THREADS=1`` and ``RLIMIT_STACK`` unlimited, and so is a full-rank run on one
thread, the fair baseline.

Usage::

    python benchmarks/bench_mumps_blr.py [--mesh coarse] [--medium water] [--hz 1000]
                                         [--eps 1e-8 1e-6 1e-4]
                                         [--binding python-mumps|petsc] [--refinement 2]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

CHILD = r"""
import json, sys, time
import numpy as np, scipy.sparse as sp, mumps
data = np.load(sys.argv[1])
a = sp.csr_matrix((data["data"], data["indices"], data["indptr"]), shape=tuple(data["shape"]))
b = data["b"]
eps = float(sys.argv[2])
ctx = mumps.Context()
ctx.set_matrix(a.tocoo())
if eps > 0:
    ctx.mumps_instance.icntl[35] = 2
    ctx.mumps_instance.cntl[7] = eps
start = time.perf_counter()
ctx.analyze(ordering="auto")
ctx.factor(reuse_analysis=True)
seconds = time.perf_counter() - start
x = np.array(ctx.solve(b))
info = ctx.mumps_instance.infog
np.save(sys.argv[3], x)
print(json.dumps({"factor_s": seconds, "entries": int(info[35] if eps > 0 else info[29]),
                  "full_entries": int(info[29]), "memory_mb": int(info[22]),
                  "residual": float(np.linalg.norm(a @ x - b) / np.linalg.norm(b))}))
"""

PETSC_CHILD = r"""
import json, sys, time
import numpy as np, scipy.sparse as sp
from vibroacoustic.solve.direct import factorize
data = np.load(sys.argv[1])
a = sp.csc_matrix(sp.csr_matrix((data["data"], data["indices"], data["indptr"]),
                                shape=tuple(data["shape"])))
b = data["b"]
eps, steps = float(sys.argv[2]), int(sys.argv[4])
start = time.perf_counter()
lu = factorize(a, backend="petsc", blr_tolerance=eps if eps > 0 else None,
               refinement_steps=steps if eps > 0 else 0)
seconds = time.perf_counter() - start
x = lu.solve(b)
meta = lu.metadata
np.save(sys.argv[3], x)
print(json.dumps({"factor_s": seconds,
                  "entries": meta["compressed_entries"] or meta["factor_entries"],
                  "full_entries": meta["factor_entries"], "memory_mb": meta["memory_mb"],
                  "residual": float(np.linalg.norm(a @ x - b) / np.linalg.norm(b))}))
"""


def _unlimited_stack() -> None:
    resource.setrlimit(resource.RLIMIT_STACK, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))


def _run(matrix_file: Path, eps: float, threads: int | None, out: Path, binding: str,
         refinement: int) -> dict:
    env = dict(os.environ)
    if threads is not None:
        env["OMP_NUM_THREADS"] = str(threads)
        env["OPENBLAS_NUM_THREADS"] = str(threads)
    child = [CHILD] if binding == "python-mumps" else [PETSC_CHILD]
    done = subprocess.run([sys.executable, "-c", *child, str(matrix_file), repr(eps), str(out),
                           str(refinement)],
                          env=env, capture_output=True, text=True, preexec_fn=_unlimited_stack)
    if done.returncode != 0:
        return {"error": f"exit status {done.returncode} {done.stderr.strip()[-200:]}"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="coarse")
    parser.add_argument("--medium", default="water")
    parser.add_argument("--hz", type=float, default=1000.0)
    parser.add_argument("--eps", type=float, nargs="+", default=[1e-8, 1e-6, 1e-4])
    parser.add_argument("--binding", choices=("python-mumps", "petsc"), default="python-mumps")
    parser.add_argument("--refinement", type=int, default=0,
                        help="iterative refinement steps of each BLR solve (petsc only)")
    parser.add_argument("--threads", type=int, default=1,
                        help="OpenMP threads of the BLR runs (python-mumps crashes on more)")
    args = parser.parse_args()
    if args.refinement and args.binding != "petsc":
        parser.error(f"--refinement {args.refinement} is not allowed with --binding "
                     f"{args.binding}: only the petsc binding refines")

    from vibroacoustic.models.glider import GliderSweep
    from vibroacoustic.solve.reduced.projection import unknown_scaling

    start = time.perf_counter()
    sweep = GliderSweep(("two_stage",), medium=args.medium, sizing=args.mesh, drives=("x",))
    matrix = sp.csr_matrix(sweep.operators["two_stage"](2 * np.pi * args.hz))
    load = np.ascontiguousarray(sweep.load[sweep.active][:, 0], dtype=complex)
    # as the reduced sweep factorises it: D A D z = D b, D = |diag A|^(-1/2), so that the
    # displacement (m) and pressure (Pa) unknowns are alike and BLR's tolerance means the
    # same in every block (unscaled, eps = 1e-6 gave a 0.1 residual and 3.5x off the wing)
    scale = unknown_scaling(matrix)
    matrix = sp.csr_matrix(sp.diags(scale) @ matrix @ sp.diags(scale))
    load = scale * load
    rows = sweep.output_rows()
    print(f"{args.mesh} glider, {args.medium}, two stage, {args.hz:g} Hz: n = {matrix.shape[0]}, "
          f"nnz = {matrix.nnz} (set up in {time.perf_counter() - start:.1f} s)")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        matrix_file = folder / "a.npz"
        np.savez(matrix_file, data=matrix.data, indices=matrix.indices, indptr=matrix.indptr,
                 shape=np.array(matrix.shape), b=load)
        threads = args.threads
        runs = [("full rank, default threads", 0.0, None),
                (f"full rank, {threads} thread(s)", 0.0, threads)]
        runs += [(f"BLR eps = {eps:g}, {threads} thread(s)"
                  + (f", {args.refinement} refinements" if args.refinement else ""), eps, threads)
                 for eps in args.eps]
        results = {}
        print(f"binding {args.binding}")
        for label, eps, n_threads in runs:
            results[label] = _run(matrix_file, eps, n_threads, folder / f"x{len(results)}.npy",
                                  args.binding, args.refinement)
            results[label]["x"] = folder / f"x{len(results) - 1}.npy"
        reference = np.load(results["full rank, default threads"]["x"])
        base = results[f"full rank, {threads} thread(s)"]
        print(f"{'run':<28} {'factor s':>9} {'entries':>12} {'MB':>7} {'residual':>10} "
              f"{'wing diff':>10} {'time/1-thread full':>19} {'entries/full':>13}")
        for label, r in results.items():
            if "error" in r:
                print(f"{label:<28} {r['error']}")
                continue
            x = np.load(r["x"])
            wing = float(np.linalg.norm(x[rows] - reference[rows])
                         / np.linalg.norm(reference[rows]))
            print(f"{label:<28} {r['factor_s']:9.2f} {r['entries']:12d} {r['memory_mb']:7d} "
                  f"{r['residual']:10.2e} {wing:10.2e} {r['factor_s'] / base['factor_s']:19.2f} "
                  f"{r['entries'] / base['full_entries']:13.2f}")


if __name__ == "__main__":
    main()
