"""Benchmark: ring dynamic-stiffness sweep, assembly once against solve per frequency.

For the glider's O-ring (r_i = 76 mm, h = 8 mm, b = 40 mm, HS 60, mixed P2/P1) on meshes
of decreasing element size, prints DOF counts, the one-off assembly time, the time per
frequency (factorisation + two solves: radial and axial share it) and the ratio of the
whole sweep to the assembly, all measured in this run.

    python benchmarks/bench_ring_sweep.py                    # fractions 1.0 0.7 0.5 of h
    python benchmarks/bench_ring_sweep.py --fractions 1.0 0.5 --frequencies 20
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from geometry.cache import cached_ring_mesh
from geometry.glider import GliderGeometry
from vibroacoustic.materials import rubber_from_shore
from vibroacoustic.mesh import load_mesh
from vibroacoustic.ring_stiffness import RingStiffnessModel
from vibroacoustic.solve import default_backend


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fractions", type=float, nargs="+", default=[1.0, 0.7, 0.5],
                        help="element size as a fraction of the ring thickness")
    parser.add_argument("--frequencies", type=int, default=5,
                        help="number of frequencies in 10-1000 Hz (default 5)")
    args = parser.parse_args()
    ring = GliderGeometry().ring1
    rubber = rubber_from_shore(60).linearised()
    freqs = np.linspace(10.0, 1000.0, args.frequencies)
    print(f"back-end: {default_backend()}; {args.frequencies} frequencies, 2 directions")
    print(f"{'size mm':>8} {'elements':>9} {'dofs':>8} {'free':>8} {'mesh s':>7} "
          f"{'assemble s':>10} {'s/freq':>7} {'sweep/assembly':>14}")
    with tempfile.TemporaryDirectory() as cache:
        for fraction in args.fractions:
            size = fraction * ring.thickness
            start = time.perf_counter()
            mesh = load_mesh(cached_ring_mesh(ring, mesh_size=size, cache_dir=cache))
            t_mesh = time.perf_counter() - start
            start = time.perf_counter()
            model = RingStiffnessModel(mesh, rubber)
            t_asm = time.perf_counter() - start
            start = time.perf_counter()
            model.dynamic_stiffness(freqs, ("radial", "axial"))
            t_sweep = time.perf_counter() - start
            print(f"{1e3 * size:>8.2f} {model.structure.elements.size:>9} "
                  f"{model.structure.dofs.size:>8} {model.n_free_dofs:>8} {t_mesh:>7.2f} "
                  f"{t_asm:>10.2f} {t_sweep / freqs.size:>7.2f} {t_sweep / t_asm:>14.1f}")


if __name__ == "__main__":
    main()
