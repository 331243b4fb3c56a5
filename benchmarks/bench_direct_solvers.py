"""Benchmark: MUMPS against tuned SuperLU on complex 3-D P2 Helmholtz systems.

Assembles ``K - k^2 (1 - 0.05 i) M`` plus a small unsymmetric perturbation on unit-cube
meshes of increasing size (scikit-fem, P2 tetrahedra), factorises it with each available
back-end once, solves one right-hand side and prints factor time, solve time, relative
residual and the SuperLU/MUMPS time ratio measured in this run.

    python benchmarks/bench_direct_solvers.py               # 3 sizes up to ~30 k DOF
    python benchmarks/bench_direct_solvers.py --refine 3 4 5 --superlu-max-dofs 60000
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTetP2, MeshTet

from vibroacoustic.physics.acoustics import helmholtz_mass_form, helmholtz_stiffness_form
from vibroacoustic.solve import available_backends, factorize


def helmholtz_system(refine: int, wavenumber: float = 8.0) -> tuple[sp.csr_matrix, float]:
    """P2 Helmholtz matrix on a cube refined ``refine`` times, and its assembly time (s)."""
    start = time.perf_counter()
    basis = Basis(MeshTet.init_tensor(*(np.linspace(0, 1, 2 + 2**refine),) * 3), ElementTetP2())
    k = helmholtz_stiffness_form.assemble(basis)
    m = helmholtz_mass_form.assemble(basis)
    a = (k - wavenumber**2 * (1 - 0.05j) * m).tocsr()
    # An unsymmetric part like the u-p coupling blocks: a random skew pattern, small.
    n = a.shape[0]
    rng = np.random.default_rng(0)
    rows = rng.integers(0, n, n // 10)
    a = a + sp.csr_matrix((np.full(rows.size, 0.1), (rows, (rows + 1) % n)), shape=(n, n))
    return a.tocsr(), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refine", type=int, nargs="+", default=[2, 3, 4],
                        help="cube subdivisions 2 + 2**r per side (default: 2 3 4)")
    parser.add_argument("--superlu-max-dofs", type=int, default=45_000,
                        help="skip SuperLU above this size (it scales much worse)")
    args = parser.parse_args()
    backends = available_backends()
    print(f"back-ends here: {', '.join(backends)}")
    print(f"{'dofs':>8} {'assemble s':>10} {'backend':>8} {'factor s':>9} {'solve s':>8} "
          f"{'residual':>9}")
    for refine in args.refine:
        a, t_asm = helmholtz_system(refine)
        n = a.shape[0]
        b = np.ones(n, dtype=complex)
        times = {}
        for backend in backends:
            if backend == "superlu" and n > args.superlu_max_dofs:
                print(f"{n:>8} {t_asm:>10.2f} {backend:>8}   skipped (> --superlu-max-dofs)")
                continue
            lu = factorize(a, backend=backend)
            start = time.perf_counter()
            x = lu.solve(b)
            t_solve = time.perf_counter() - start
            res = np.linalg.norm(a @ x - b) / np.linalg.norm(b)
            times[backend] = lu.factor_time_s
            print(f"{n:>8} {t_asm:>10.2f} {backend:>8} {lu.factor_time_s:>9.2f} {t_solve:>8.3f} "
                  f"{res:>9.1e}")
        if len(times) == 2:
            print(f"{'':>8} factor-time ratio superlu/mumps = {times['superlu'] / times['mumps']:.1f}")


if __name__ == "__main__":
    main()
