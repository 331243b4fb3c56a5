"""Benchmark: the isolator design explorer against one factorisation and direct solves.

For a grid of ring designs (``--grid N``: Shore A 40 .. 90 in ``N`` steps for each ring, so
``N^2`` designs), one medium and mesh, all drives and both isolated configurations, measured
in one run:

* one full MUMPS factorisation of the two-stage system at the band's centre: the unit of
  "factorisation-equivalents" (FE);
* :func:`vibroacoustic.models.designs.sweep_designs` (the unisolated reference sweep and one
  design sweep per configuration): wall time in FE, factorisations, solves, basis sizes,
  where the time goes (factorisations, training, evaluating every design);
* :func:`vibroacoustic.models.design_constraints.isolator_constraints` per configuration;
* direct solves of each design's own material at ``--check`` random (design, frequency)
  samples and at the largest indicator (its design and frequency), per configuration: the
  largest deviation of the wing acceleration, per drive, in dB;
* the process's peak resident memory above the set-up.

    python benchmarks/bench_design_explorer.py --mesh coarse --medium vacuum --grid 4
    python benchmarks/bench_design_explorer.py --mesh reference --medium water --grid 10
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_rom_sweep import peak_memory  # noqa: E402
from vibroacoustic.materials import shore_a_youngs_modulus  # noqa: E402
from vibroacoustic.models.design_constraints import isolator_constraints  # noqa: E402
from vibroacoustic.models.designs import design_grid, sweep_designs  # noqa: E402
from vibroacoustic.models.glider import GliderSweep  # noqa: E402
from vibroacoustic.results import atomic_write  # noqa: E402
from vibroacoustic.solve import factorize  # noqa: E402


def direct_accel(sweep, configuration, design, frequency_hz):
    """The wing acceleration of ``design`` by a direct solve of its own material."""
    materials = dict(sweep.materials[configuration])
    for i, ring in enumerate(("ring1", "ring2")):
        if materials[ring] is sweep.materials["none"][ring]:
            continue
        materials[ring] = dataclasses.replace(
            materials[ring], youngs_modulus=shore_a_youngs_modulus(design.hardness[i]),
            loss_factor=design.loss_factor[i])
    model = sweep.structure if sweep.coupled is None else sweep.coupled
    operator = model.operator(materials).submatrix(sweep.active, sweep.active)
    problem = sweep.problem(configuration)
    omega = 2 * np.pi * frequency_hz
    x = factorize(operator(omega)).solve(problem.constant_load)
    return np.asarray(problem.evaluate(x, omega)["accel"]).reshape(-1)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="coarse")
    parser.add_argument("--medium", default="vacuum")
    parser.add_argument("--grid", type=int, default=4)
    parser.add_argument("--freq-count", type=int, default=1991)
    parser.add_argument("--drives", default="x,y,z")
    parser.add_argument("--check", type=int, default=20)
    parser.add_argument("--tol", type=float, default=1e-3,
                        help="the greedy's indicator target (sweep_designs' tol)")
    parser.add_argument("--n-moments", type=int, default=20)
    parser.add_argument("--training-count", type=int, default=200)
    parser.add_argument("--bands", type=int, default=1,
                        help="frequency bands with a basis each (sweep_designs' bands)")
    parser.add_argument("--separate-drives", action="store_true",
                        help="a basis per drive (sweep_designs' separate_drives)")
    parser.add_argument("--nested-training", action="store_true",
                        help="train on nested sweeps (sweep_designs' nested_training)")
    parser.add_argument("--workers", type=int, default=None,
                        help="run the (configuration, band) design sweeps on a local cluster "
                        "of N processes (their memory is not in this process's peak)")
    parser.add_argument("--scheduler", default=None,
                        help="or on this Dask scheduler, or 'serial'")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    freqs = np.linspace(10.0, 2000.0, args.freq_count)
    designs = design_grid(list(np.linspace(40.0, 90.0, args.grid)))
    drives = tuple(args.drives.split(","))
    record: dict = {"mesh": args.mesh, "medium": args.medium, "designs": len(designs),
                    "frequencies": int(freqs.size), "drives": list(drives), "tol": args.tol,
                    "n_moments": args.n_moments, "training_count": args.training_count,
                    "bands": args.bands, "separate_drives": args.separate_drives,
                    "nested_training": args.nested_training}
    start = time.perf_counter()
    sweep = GliderSweep(medium=args.medium, sizing=args.mesh, drives=drives, keep_fluid_terms=True)
    record["setup_s"] = round(time.perf_counter() - start, 2)
    record["unknowns"] = int(sweep.active.size)
    centre = 2 * np.pi * 0.5 * (freqs[0] + freqs[-1])
    with peak_memory(record, "factorisation_peak_bytes"):
        lu = factorize(sweep.operators["two_stage"](centre))
    unit = lu.factor_time_s
    del lu
    record["factorisation_s"] = round(unit, 3)
    tick = time.perf_counter()
    with peak_memory(record, "designs_peak_bytes"):
        study = sweep_designs(sweep, designs, freqs, progress=False, tol=args.tol,
                              n_moments=args.n_moments, training_count=args.training_count,
                              bands=args.bands, separate_drives=args.separate_drives,
                              nested_training=args.nested_training,
                              scheduler=args.scheduler, n_workers=args.workers)
    record["parallel"] = study.metadata["parallel"]
    record["designs_s"] = round(time.perf_counter() - tick, 2)
    record["designs_fe"] = round(record["designs_s"] / unit, 2)
    record["reference_sweep"] = {k: study.metadata["reference_sweep"]["none"][k] for k in (
        "factorizations", "basis_size", "wall_time_s")}
    record["design_sweeps"] = {c: {k: m[k] for k in (
        "distinct_designs", "factorizations", "solves", "basis_size", "wall_time_s",
        "training_time_s", "evaluation_time_s", "max_indicator_all_frequencies")}
        for c, m in study.metadata["design_sweeps"].items()}
    for c, m in study.metadata["design_sweeps"].items():
        record["design_sweeps"][c]["bands"] = [
            {k: b[k] for k in ("band_hz", "factorizations", "basis_sizes", "training_time_s",
                               "evaluation_time_s")} for b in m["bands"]]
    tick = time.perf_counter()
    constraints = {c: isolator_constraints(sweep, c, designs) for c in study.accel}
    record["constraints_s"] = round(time.perf_counter() - tick, 2)
    record["constraints"] = {c: {k: v.metadata[k] for k in ("factorizations", "basis_size",
                                                             "max_relative_residual")}
                             for c, v in constraints.items()}
    rng = np.random.default_rng(0)
    deviation = {}
    for c in study.accel:
        samples = [(int(rng.integers(len(designs))), int(rng.integers(freqs.size)))
                   for _ in range(args.check)]
        worst_design = int(np.argmax(study.indicator[c]))
        worst_hz = study.indicator_hz[c][worst_design]
        samples.append((worst_design, int(np.argmin(np.abs(freqs - worst_hz)))))
        worst = np.zeros(len(drives))
        for d, i in samples:
            exact = direct_accel(sweep, c, designs[d], freqs[i])
            got = study.accel[c][d, i]
            worst = np.maximum(worst, np.abs(20 * np.log10(got / exact)))
        deviation[c] = {drive: float(w) for drive, w in zip(drives, worst)}
    record["max_deviation_db"] = deviation
    record["total_fe"] = round((record["designs_s"] + record["constraints_s"]) / unit, 2)
    text = json.dumps(record, indent=1, default=float)
    print(text)
    if args.out is not None:
        with atomic_write(args.out) as handle:
            handle.write(text)


if __name__ == "__main__":
    main()
