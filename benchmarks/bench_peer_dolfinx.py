"""Per-frequency peer: the in-vacuo glider response with DOLFINx 0.5.2 + PETSc MUMPS.

What a conventional per-frequency finite-element code costs on the glider problem, on
the same mesh, with the same weak form as :class:`vibroacoustic.models.glider.GliderSweep`
in vacuo:

* P2 (quadratic) elasticity, free structure (no supports), isoparametric on ``tetra10``
  meshes; quadrature degree 4 everywhere (the package's ``intorder=4``);
* materials per volume (``vibroacoustic.models.isolation.material_map(configuration)``), complex Lamé
  parameters ``lambda*, mu*`` as the package computes them (``E (1 + i eta)``);
* the rubber rings (``ring1``, ``ring2``) in the mixed Taylor-Hood P2/P1 form
  ``2 mu eps(u):eps(v) + p div v + q div u - p q / lambda`` (``--form mixed``, default;
  the P1 pressure lives on the ring vertices only: the pressure unknowns of every other
  vertex are fixed to zero with an identity row) or pure displacement P2 everywhere
  (``--form displacement``);
* 1 N along x spread as uniform traction over ``drive``; response: the ``wing_front``
  area average of ``|a| = omega^2 |u|``.

Per frequency it times two ways of building ``A(omega) = K - omega^2 M``:

``assemble``
    assemble the form of ``A(omega)`` at each frequency, then a new MUMPS LU
    (analysis + factorisation) and a solve: the textbook per-frequency code.
``combine``
    assemble ``K`` and ``M`` once, then ``A = K - omega^2 M`` (PETSc ``MatAXPY``) per
    frequency, factorised by one KSP whose symbolic analysis is kept from the first
    frequency (numeric factorisation only afterwards), and a solve.

Both use PETSc's MUMPS with the package's options (Scotch ordering, ``ICNTL(7)=3``;
pivot threshold ``CNTL(1)=0.01``). The mesh and materials come from the project's own
Python through ``benchmarks/peer/export_problem.py`` (run as a subprocess), which also
runs the package on the same frequencies for the comparison (``--skip-ours`` to leave it
out).

Run it with the system Python that has DOLFINx (``apt-get install python3-dolfinx-complex``)::

    /usr/bin/python3 benchmarks/bench_peer_dolfinx.py --mesh coarse --freqs 10 500 1000 2000 \\
        --out peer_coarse.json

It prints a table and writes every number to ``--out`` (JSON). See ``benchmarks/PEER.md``.
"""

from __future__ import annotations

import os
import sys

COMPLEX_PETSC_DIR = "/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-complex"
# Debian's dolfinx.pth and petsc4py.pth put $PETSC_DIR/lib/python3/dist-packages on
# sys.path at interpreter start-up: the real or complex build is chosen then. Without
# PETSC_DIR set, restart this script once with the complex build's.
if "PETSC_DIR" not in os.environ:
    os.environ["PETSC_DIR"] = COMPLEX_PETSC_DIR
    os.execv(sys.executable, [sys.executable, *sys.argv])

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
N_SWEEP = 1991  # 10-2000 Hz at 1 Hz


def _import_dolfinx():
    import dolfinx
    import dolfinx.fem
    import dolfinx.fem.petsc
    import dolfinx.mesh
    import ufl
    from mpi4py import MPI
    from petsc4py import PETSc

    if not np.issubdtype(PETSc.ScalarType, np.complexfloating):
        raise RuntimeError(f"PETSc.ScalarType is {PETSc.ScalarType}: the complex PETSc build "
                           f"is needed (PETSC_DIR={COMPLEX_PETSC_DIR})")
    return dolfinx, ufl, MPI, PETSc


# --- the problem from the project's Python --------------------------------------------

def export_problem(args: argparse.Namespace, work: Path) -> tuple[dict, dict, dict | None]:
    """Run ``benchmarks/peer/export_problem.py`` in the project's Python."""
    cmd = [args.ours_python, str(REPO / "benchmarks" / "peer" / "export_problem.py"),
           "--mesh", args.mesh, "--configuration", args.configuration,
           "--out-dir", str(work), "--freqs", *[f"{f:g}" for f in args.freqs]]
    if args.skip_ours:
        cmd.append("--skip-ours")
    env = dict(os.environ)
    env.pop("PETSC_DIR", None)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).strip(os.pathsep)
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, cwd=REPO, env=env)
    info = json.loads((work / "problem.json").read_text())
    arrays = dict(np.load(work / "problem.npz"))
    ours_path = work / "ours.json"
    ours = json.loads(ours_path.read_text()) if ours_path.exists() else None
    return info, arrays, ours


# --- mesh -------------------------------------------------------------------------------

#: DOLFINx (basix) edge numbering of the reference tetrahedron: the P2 node of edge k
#: comes after the four vertices.
_DOLFINX_TET_EDGES = ((2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1))


def to_dolfinx_order(cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Reorder ``tetra10`` cells to DOLFINx's node order, finding each mid-edge node's edge
    by geometry (the node nearest the straight midpoint of the edge), so that the order of
    the input (gmsh's or VTK's) does not matter."""
    if cells.shape[1] == 4:
        return cells
    verts, mids = cells[:, :4], cells[:, 4:]
    xm = points[mids]  # (m, 6, 3)
    out = np.empty_like(cells)
    out[:, :4] = verts
    rows = np.arange(cells.shape[0])
    taken = np.zeros(mids.shape, dtype=bool)
    for k, (i, j) in enumerate(_DOLFINX_TET_EDGES):
        centre = 0.5 * (points[verts[:, i]] + points[verts[:, j]])
        d = np.linalg.norm(xm - centre[:, None, :], axis=2)
        d[taken] = np.inf
        pick = np.argmin(d, axis=1)
        edge_len = np.linalg.norm(points[verts[:, i]] - points[verts[:, j]], axis=1)
        if np.any(d[rows, pick] > 0.25 * edge_len):
            raise RuntimeError("a mid-edge node is far from its edge's midpoint: cannot "
                               "assign the tetra10 nodes")
        taken[rows, pick] = True
        out[:, 4 + k] = mids[rows, pick]
    return out


def build_mesh(info: dict, arrays: dict, dolfinx, ufl, MPI):
    """DOLFINx mesh with cell tags (volume index + 1) and facet tags (surface index + 1)."""
    comm = MPI.COMM_WORLD
    if comm.size != 1:
        raise RuntimeError("this benchmark runs in serial (2-core machine)")
    points = arrays["points"]
    cells_in = arrays["cells"]
    used, compact = np.unique(cells_in, return_inverse=True)
    cells_c = compact.reshape(cells_in.shape).astype(np.int64)
    x = np.ascontiguousarray(points[used])
    cells_d = to_dolfinx_order(cells_c, x)
    degree = 2 if cells_in.shape[1] == 10 else 1
    domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.tetrahedron, degree))
    msh = dolfinx.mesh.create_mesh(comm, cells_d, x, domain)
    tdim = 3
    topo = msh.topology
    topo.create_connectivity(tdim, 0)
    c2v = topo.connectivity(tdim, 0).array.reshape(-1, 4)
    ncell = c2v.shape[0]
    gdof = msh.geometry.dofmap.array.reshape(ncell, -1)
    igi = np.asarray(msh.geometry.input_global_indices, dtype=np.int64)
    nvert = topo.index_map(0).size_local + topo.index_map(0).num_ghosts
    vert_node = np.full(nvert, -1, dtype=np.int64)  # vertex -> compact input node
    vert_node[c2v.ravel()] = igi[gdof[:, :4].ravel()]
    corners = np.unique(cells_c[:, :4])  # keys on corner ranks keep them in int64

    def keys(nodes: np.ndarray) -> np.ndarray:
        s = np.sort(np.searchsorted(corners, nodes), axis=1).astype(np.int64)
        out = np.zeros(s.shape[0], dtype=np.int64)
        for col in range(s.shape[1]):
            out = out * corners.size + s[:, col]
        return out

    def match(entity_nodes: np.ndarray, wanted: np.ndarray, what: str) -> np.ndarray:
        ek, wk = keys(entity_nodes), keys(wanted)
        order = np.argsort(ek)
        pos = np.searchsorted(ek[order], wk)
        pos = np.minimum(pos, len(ek) - 1)
        ok = ek[order][pos] == wk
        if not ok.all():
            raise RuntimeError(f"{int((~ok).sum())} {what} not found in the DOLFINx mesh")
        return order[pos]

    # Cells: match by their four corner nodes.
    cell_index = match(vert_node[c2v], cells_c[:, :4], "cells")
    cell_values = np.empty(ncell, dtype=np.int32)
    cell_values[cell_index] = arrays["cell_volume"].astype(np.int32) + 1
    ct = dolfinx.mesh.meshtags(msh, tdim, np.arange(ncell, dtype=np.int32), cell_values)
    # Facets of the named surfaces.
    topo.create_connectivity(tdim - 1, 0)
    topo.create_connectivity(tdim - 1, tdim)
    f2v = topo.connectivity(tdim - 1, 0).array.reshape(-1, 3)
    facet_nodes = vert_node[f2v]
    f_idx, f_val = [], []
    surfaces = [s for s in info["surface_names"] if s in (info["load_surface"],
                                                          info["response_surface"])]
    for s in surfaces:
        tri = np.searchsorted(used, arrays[f"facets_{s}"])
        idx = np.unique(match(facet_nodes, tri, f"facets of {s}"))
        f_idx.append(idx)
        f_val.append(np.full(idx.size, info["surface_names"].index(s) + 1, dtype=np.int32))
    f_idx = np.concatenate(f_idx)
    f_val = np.concatenate(f_val)
    order = np.argsort(f_idx)
    ft = dolfinx.mesh.meshtags(msh, tdim - 1, f_idx[order].astype(np.int32), f_val[order])
    return msh, ct, ft, degree


# --- forms and solve -------------------------------------------------------------------

class Peer:
    def __init__(self, info: dict, msh, ct, ft, form: str, dolfinx, ufl, PETSc,
                 mumps_options: dict, quadrature_degree: int = 4) -> None:
        self.info, self.msh, self.form_kind = info, msh, form
        self.dolfinx, self.ufl, self.PETSc = dolfinx, ufl, PETSc
        fem = dolfinx.fem
        cell = ufl.tetrahedron
        ve = ufl.VectorElement("Lagrange", cell, 2)
        volumes = info["volume_names"]
        tag = {v: i + 1 for i, v in enumerate(volumes)}
        mixed = [v for v in info["mixed_volumes"] if v in volumes] if form == "mixed" else []
        self.mixed = mixed
        md = {"quadrature_degree": quadrature_degree}
        dx = ufl.Measure("dx", domain=msh, subdomain_data=ct, metadata=md)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=ft, metadata=md)
        t0 = time.perf_counter()
        if mixed:
            qe = ufl.FiniteElement("Lagrange", cell, 1)
            W = fem.FunctionSpace(msh, ufl.MixedElement([ve, qe]))
            u, p = ufl.TrialFunctions(W)
            v, q = ufl.TestFunctions(W)
        else:
            W = fem.FunctionSpace(msh, ve)
            u, v = ufl.TrialFunction(W), ufl.TestFunction(W)
        self.W = W
        S = PETSc.ScalarType

        def eps(w):
            return ufl.sym(ufl.grad(w))

        k_form = 0
        m_form = 0
        for vol in volumes:
            mat = info["materials"][vol]
            lam = fem.Constant(msh, S(complex(*mat["lambda"])))
            mu = fem.Constant(msh, S(complex(*mat["mu"])))
            rho = fem.Constant(msh, S(mat["density"]))
            shear = 2.0 * mu * ufl.inner(eps(u), eps(v))
            if vol in mixed:
                k_form += (shear + ufl.inner(p, ufl.div(v)) + ufl.inner(ufl.div(u), q)
                           - ufl.inner(p, q) / lam) * dx(tag[vol])
            else:
                k_form += (shear + lam * ufl.inner(ufl.div(u), ufl.div(v))) * dx(tag[vol])
            m_form += rho * ufl.inner(u, v) * dx(tag[vol])
        self.bcs = []
        if mixed:
            # Zero-valued pressure mass on every cell, so that every pressure DOF is in the
            # sparsity pattern; the DOFs off the rings are then fixed to zero (identity rows).
            zero = fem.Constant(msh, S(0.0))
            k_form += zero * ufl.inner(p, q) * dx
            m_form += zero * ufl.inner(p, q) * dx
            ring_cells = np.concatenate([ct.find(tag[v]) for v in mixed])
            c2v = msh.topology.connectivity(3, 0).array.reshape(-1, 4)
            nvert = msh.topology.index_map(0).size_local
            on_ring = np.zeros(nvert, dtype=bool)
            on_ring[c2v[ring_cells].ravel()] = True
            off = np.flatnonzero(~on_ring).astype(np.int32)
            Q, _ = W.sub(1).collapse()
            dofs = fem.locate_dofs_topological((W.sub(1), Q), 0, off)
            zero_p = fem.Function(Q)
            self.bcs = [fem.dirichletbc(zero_p, dofs, W.sub(1))]
            self.n_fixed = int(len(dofs[0]))
        else:
            self.n_fixed = 0
        self.omega2 = fem.Constant(msh, S(0.0))
        a_form = k_form - self.omega2 * m_form
        # Load: total force spread as uniform traction over the load surface.
        s_idx = {s: i + 1 for i, s in enumerate(info["surface_names"])}
        one = fem.Constant(msh, S(1.0))
        self.drive_area = fem.assemble_scalar(fem.form(one * ds(s_idx[info["load_surface"]]))).real
        self.wing_area = fem.assemble_scalar(
            fem.form(one * ds(s_idx[info["response_surface"]]))).real
        self.volumes = {vol: fem.assemble_scalar(fem.form(one * dx(tag[vol]))).real
                        for vol in volumes}
        traction = fem.Constant(msh, S(np.asarray(info["force_n"], float) / self.drive_area))
        l_form = ufl.inner(traction, v) * ds(s_idx[info["load_surface"]])
        self.K = fem.form(k_form)
        self.M = fem.form(m_form)
        self.A = fem.form(a_form)
        self.L = fem.form(l_form)
        # Response: (1/S) int |u| dS and (1/S) int u dS (times -omega^2 later).
        self.w = fem.Function(W)
        uh = ufl.split(self.w)[0] if mixed else self.w
        dsw = ds(s_idx[info["response_surface"]])
        self.R_mag = fem.form(ufl.sqrt(ufl.real(ufl.inner(uh, uh))) * dsw)
        self.R_vec = [fem.form(uh[i] * dsw) for i in range(3)]
        self.jit_time_s = time.perf_counter() - t0
        im = W.dofmap.index_map
        self.n = int(im.size_global * W.dofmap.index_map_bs)
        self.mumps_options = mumps_options
        # Load vector, once (it does not depend on frequency).
        t0 = time.perf_counter()
        self.b = dolfinx.fem.petsc.assemble_vector(self.L)
        self.b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        dolfinx.fem.petsc.set_bc(self.b, self.bcs)
        self.load_time_s = time.perf_counter() - t0

    # ---------------------------------------------------------------------------------
    def new_ksp(self, A):
        PETSc = self.PETSc
        opts = PETSc.Options()
        prefix = f"peer{id(A)}_"
        for k, val in self.mumps_options.items():
            opts[prefix + k] = val
        ksp = PETSc.KSP().create(self.msh.comm)
        ksp.setOptionsPrefix(prefix)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
        ksp.setFromOptions()
        ksp.setOperators(A)
        return ksp

    def solve(self, ksp, omega: float) -> dict:
        x = self.b.duplicate()
        t0, c0 = time.perf_counter(), time.process_time()
        ksp.setUp()  # MUMPS analysis (first time) and numeric factorisation
        t_factor, c_factor = time.perf_counter() - t0, time.process_time() - c0
        t0, c0 = time.perf_counter(), time.process_time()
        ksp.solve(self.b, x)
        t_solve, c_solve = time.perf_counter() - t0, time.process_time() - c0
        reason = ksp.getConvergedReason()
        if reason < 0:
            raise RuntimeError(f"KSP failed: reason {reason}")
        self.w.vector.array[:] = x.array
        self.w.x.scatter_forward()
        fem = self.dolfinx.fem
        mag = fem.assemble_scalar(self.R_mag).real / self.wing_area
        vec = [-omega ** 2 * fem.assemble_scalar(r) / self.wing_area for r in self.R_vec]
        x.destroy()
        return {"factor_s": t_factor, "solve_s": t_solve, "factor_cpu_s": c_factor,
                "solve_cpu_s": c_solve, "accel_ms2": omega ** 2 * mag,
                "accel_vector_ms2": [[c.real, c.imag] for c in vec]}

    def run_assemble(self, freqs: list[float]) -> list[dict]:
        """Assemble A(omega) at each frequency, new LU each time."""
        out = []
        petsc = self.dolfinx.fem.petsc
        for f in freqs:
            omega = 2.0 * np.pi * f
            self.omega2.value = omega ** 2
            t0, c0 = time.perf_counter(), time.process_time()
            A = petsc.assemble_matrix(self.A, bcs=self.bcs)
            A.assemble()
            t_asm, c_asm = time.perf_counter() - t0, time.process_time() - c0
            ksp = self.new_ksp(A)
            r = self.solve(ksp, omega)
            r.update(frequency_hz=f, assembly_s=t_asm, assembly_cpu_s=c_asm,
                     nnz=int(A.getInfo()["nz_used"]))
            ksp.destroy()
            A.destroy()
            out.append(r)
            print(f"  assemble  {f:8.1f} Hz: assembly {t_asm:6.2f} s, factor "
                  f"{r['factor_s']:6.2f} s, solve {r['solve_s']:5.2f} s, |a| "
                  f"{r['accel_ms2']:.5g}", flush=True)
        return out

    def run_combine(self, freqs: list[float]) -> tuple[dict, list[dict]]:
        """K and M once; A = K - omega^2 M per frequency; one KSP (analysis kept)."""
        PETSc = self.PETSc
        petsc = self.dolfinx.fem.petsc
        t0 = time.perf_counter()
        K = petsc.assemble_matrix(self.K, bcs=self.bcs)
        K.assemble()
        t_k = time.perf_counter() - t0
        t0 = time.perf_counter()
        M = petsc.assemble_matrix(self.M)  # no BC rows: they stay K's identity
        M.assemble()
        t_m = time.perf_counter() - t0
        A = K.duplicate(copy=True)
        ksp = self.new_ksp(A)
        out = []
        for f in freqs:
            omega = 2.0 * np.pi * f
            t0, c0 = time.perf_counter(), time.process_time()
            K.copy(A, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
            A.axpy(-omega ** 2, M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            t_comb, c_comb = time.perf_counter() - t0, time.process_time() - c0
            ksp.setOperators(A)
            r = self.solve(ksp, omega)
            r.update(frequency_hz=f, combine_s=t_comb, combine_cpu_s=c_comb)
            out.append(r)
            print(f"  combine   {f:8.1f} Hz: K-w2M {t_comb:6.3f} s, factor "
                  f"{r['factor_s']:6.2f} s, solve {r['solve_s']:5.2f} s, |a| "
                  f"{r['accel_ms2']:.5g}", flush=True)
        once = {"assemble_K_s": t_k, "assemble_M_s": t_m,
                "nnz_K": int(K.getInfo()["nz_used"]), "nnz_M": int(M.getInfo()["nz_used"])}
        for obj in (ksp, A, K, M):
            obj.destroy()
        return once, out


def _loaded_blas() -> list[str]:
    try:
        with open("/proc/self/maps") as fh:
            libs = {line.split()[-1] for line in fh if "blas" in line or "lapack" in line}
        return sorted(os.path.realpath(p) for p in libs if p.startswith("/"))
    except OSError:
        return []


def _versions(dolfinx, ufl, PETSc) -> dict:
    import basix
    import ffcx
    import petsc4py
    v = PETSc.Sys.getVersion()
    return {"python": platform.python_version(), "dolfinx": dolfinx.__version__,
            "ufl": ufl.__version__, "basix": basix.__version__, "ffcx": ffcx.__version__,
            "petsc": ".".join(map(str, v)), "petsc4py": petsc4py.__version__,
            "numpy": np.__version__, "scalar": str(np.dtype(PETSc.ScalarType)),
            "petsc_dir": os.environ.get("PETSC_DIR")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="coarse", help="sizing preset: coarse, reference")
    parser.add_argument("--freqs", type=float, nargs="+", default=[10, 500, 1000, 2000])
    parser.add_argument("--configuration", default="two_stage",
                        help="none, single_stage or two_stage (default)")
    parser.add_argument("--form", choices=("mixed", "displacement"), default="mixed",
                        help="rings in the mixed P2/P1 form (default, as the package) or "
                             "pure displacement P2")
    parser.add_argument("--paths", nargs="+", choices=("assemble", "combine"),
                        default=["assemble", "combine"])
    parser.add_argument("--ordering", type=int, default=3,
                        help="MUMPS ICNTL(7): 3 Scotch (default, as the package), 7 auto")
    parser.add_argument("--quadrature-degree", type=int, default=4,
                        help="quadrature degree of every integral (default 4, the package's "
                             "intorder)")
    parser.add_argument("--ours-python", default=None,
                        help="the project's Python (default: the first python3 on PATH that "
                             "is not this interpreter)")
    parser.add_argument("--skip-ours", action="store_true",
                        help="do not run the package on the same frequencies")
    parser.add_argument("--work-dir", type=Path, default=None,
                        help="where the exported problem goes (default: a temporary folder)")
    parser.add_argument("--out", type=Path, default=None, help="JSON file for the results")
    args = parser.parse_args()
    if args.ours_python is None:
        args.ours_python = _find_project_python()
    dolfinx, ufl, MPI, PETSc = _import_dolfinx()
    # FFCx calls logging.basicConfig() at import and its JIT builds through distutils,
    # which sets the root logger to INFO and logs every compile: let the root handlers
    # pass warnings only.
    import ffcx  # noqa: F401  (adds the handler, if dolfinx has not imported it yet)
    for handler in logging.getLogger().handlers:
        handler.setLevel(logging.WARNING)
    load_start = list(os.getloadavg())

    tmp = None
    if args.work_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="peer_")
        work = Path(tmp.name)
    else:
        work = args.work_dir
        work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    info, arrays, ours = export_problem(args, work)
    t_export = time.perf_counter() - t0

    t0 = time.perf_counter()
    msh, ct, ft, degree = build_mesh(info, arrays, dolfinx, ufl, MPI)
    t_mesh = time.perf_counter() - t0
    mumps_options = {"mat_mumps_icntl_7": args.ordering, "mat_mumps_cntl_1": 0.01}
    peer = Peer(info, msh, ct, ft, args.form, dolfinx, ufl, PETSc, mumps_options,
                args.quadrature_degree)
    print(f"mesh {args.mesh}: {info['cell_type']} ({info['n_cells']} cells, geometry degree "
          f"{degree}), form {args.form}: {peer.n} unknowns ({peer.n_fixed} fixed pressure "
          f"rows), mesh {t_mesh:.2f} s, JIT {peer.jit_time_s:.2f} s", flush=True)
    checks = {"drive_area_m2": [peer.drive_area, info["areas_m2"][info["load_surface"]]],
              "wing_front_area_m2": [peer.wing_area, info["areas_m2"][info["response_surface"]]],
              "volumes_m3": {v: [peer.volumes[v], info["volumes_m3"][v]] for v in peer.volumes}}
    worst = max(abs(a / b - 1) for a, b in [checks["drive_area_m2"], checks["wing_front_area_m2"],
                                             *checks["volumes_m3"].values()])
    print(f"geometry check (areas, volumes vs the package): worst relative difference "
          f"{worst:.2e}", flush=True)
    if worst > 1e-4:
        raise RuntimeError(f"the DOLFINx mesh differs from the package's: {checks}")

    results: dict = {"assemble": None, "combine": None}
    if "assemble" in args.paths:
        results["assemble"] = peer.run_assemble(args.freqs)
    if "combine" in args.paths:
        once, per = peer.run_combine(args.freqs)
        results["combine"] = {"once": once, "per_frequency": per}
    blas = _loaded_blas()

    summary = summarise(args, peer, results, ours)
    print_table(args, peer, results, ours, summary)
    record = {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "processor": _cpu_model(), "blas_loaded": blas},
        "versions": _versions(dolfinx, ufl, PETSc),
        "command": " ".join([sys.executable, *sys.argv]),
        "mesh": {"sizing": args.mesh, "file": info["mesh_file"], "cell_type": info["cell_type"],
                 "n_cells": info["n_cells"], "geometry_degree": degree},
        "problem": {"configuration": args.configuration, "form": args.form,
                    "mixed_volumes": peer.mixed, "materials": info["materials"],
                    "force_n": info["force_n"], "load_surface": info["load_surface"],
                    "response_surface": info["response_surface"],
                    "quadrature_degree": args.quadrature_degree},
        "solver": {"ksp": "preonly", "pc": "lu", "factor": "mumps", "options": mumps_options},
        "dofs": {"unknowns": peer.n, "fixed_pressure_rows": peer.n_fixed,
                 "effective": peer.n - peer.n_fixed},
        "geometry_check": checks,
        "times_s": {"export_and_ours": t_export, "mesh": t_mesh, "jit": peer.jit_time_s,
                    "load_vector": peer.load_time_s},
        "load_average": {"start": load_start, "end": list(os.getloadavg())},
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "frequencies_hz": list(args.freqs),
        "peer": results, "ours": ours, "summary": summary,
    }
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1, default=float))
        print(f"wrote {args.out}")
    if tmp is not None:
        tmp.cleanup()


def _find_project_python() -> str:
    here = os.path.realpath(sys.executable)
    for d in os.environ.get("PATH", "").split(os.pathsep):
        cand = shutil.which("python3", path=d)
        if cand and os.path.realpath(cand) != here:
            return cand
    raise RuntimeError("no project python3 on PATH: pass --ours-python")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def summarise(args, peer, results, ours) -> dict:
    out: dict = {"n_sweep": N_SWEEP}
    per = results.get("assemble")
    if per:
        t = [r["assembly_s"] + r["factor_s"] + r["solve_s"] for r in per]
        out["assemble"] = {
            "mean_assembly_s": float(np.mean([r["assembly_s"] for r in per])),
            "mean_factor_s": float(np.mean([r["factor_s"] for r in per])),
            "mean_solve_s": float(np.mean([r["solve_s"] for r in per])),
            "mean_factor_cpu_s": float(np.mean([r["factor_cpu_s"] for r in per])),
            "mean_per_frequency_s": float(np.mean(t)),
            "extrapolated_sweep_s": float(np.mean(t) * N_SWEEP)}
    comb = results.get("combine")
    if comb:
        per = comb["per_frequency"]
        t = [r["combine_s"] + r["factor_s"] + r["solve_s"] for r in per]
        once = comb["once"]["assemble_K_s"] + comb["once"]["assemble_M_s"]
        out["combine"] = {
            "assemble_K_M_once_s": once,
            "mean_combine_s": float(np.mean([r["combine_s"] for r in per])),
            "mean_factor_s": float(np.mean([r["factor_s"] for r in per])),
            "first_factor_s": per[0]["factor_s"],  # with MUMPS's analysis
            # Numeric factorisation only: the analysis is kept after the first frequency.
            "mean_factor_after_first_s": (float(np.mean([r["factor_s"] for r in per[1:]]))
                                          if len(per) > 1 else None),
            "mean_solve_s": float(np.mean([r["solve_s"] for r in per])),
            "mean_factor_cpu_s": float(np.mean([r["factor_cpu_s"] for r in per])),
            "mean_per_frequency_s": float(np.mean(t)),
            "extrapolated_sweep_s": float(once + np.mean(t) * N_SWEEP)}
    if ours:
        ref = results.get("assemble") or results["combine"]["per_frequency"]
        rel = [r["accel_ms2"] / a - 1 for r, a in zip(ref, ours["accel_ms2"])]
        out["accel_relative_difference"] = rel
        out["ours_mean_per_frequency_s"] = float(np.mean(ours["wall_per_frequency_s"]))
        out["ours_extrapolated_full_order_sweep_s"] = float(
            ours["setup_time_s"] + np.mean(ours["wall_per_frequency_s"]) * N_SWEEP)
    return out


def print_table(args, peer, results, ours, summary) -> None:
    print()
    print(f"load average (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} CPUs")
    print(f"per-frequency peer (DOLFINx {peer.dolfinx.__version__}, PETSc MUMPS), mesh "
          f"{args.mesh}, {peer.n} unknowns, form {args.form}")
    head = f"{'f Hz':>8} {'asm s':>7} {'LU s':>7} {'solve s':>7} | {'K-w2M s':>7} " \
           f"{'LU s':>7} {'solve s':>7} | {'peer |a|':>11} {'ours |a|':>11} {'rel diff':>9}"
    print(head)
    print("-" * len(head))
    asm = results.get("assemble") or [None] * len(args.freqs)
    comb = (results.get("combine") or {}).get("per_frequency") or [None] * len(args.freqs)
    for i, f in enumerate(args.freqs):
        a, c = asm[i], comb[i]
        ref = a or c
        cols = [f"{f:8.1f}"]
        cols.append(f"{a['assembly_s']:7.2f} {a['factor_s']:7.2f} {a['solve_s']:7.3f}" if a
                    else f"{'-':>7} {'-':>7} {'-':>7}")
        cols.append(f"{c['combine_s']:7.3f} {c['factor_s']:7.2f} {c['solve_s']:7.3f}" if c
                    else f"{'-':>7} {'-':>7} {'-':>7}")
        if ours:
            o = ours["accel_ms2"][i]
            cols.append(f"{ref['accel_ms2']:11.5g} {o:11.5g} {ref['accel_ms2'] / o - 1:9.2e}")
        else:
            cols.append(f"{ref['accel_ms2']:11.5g} {'-':>11} {'-':>9}")
        print(" | ".join(cols))
    for key in ("assemble", "combine"):
        s = summary.get(key)
        if s:
            print(f"{key}: {s['mean_per_frequency_s']:.2f} s per frequency -> "
                  f"{N_SWEEP} frequencies: {s['extrapolated_sweep_s']:.0f} s "
                  f"({s['extrapolated_sweep_s'] / 3600:.2f} h), extrapolated")
    if ours:
        print(f"package, full order, per frequency: {summary['ours_mean_per_frequency_s']:.2f} s "
              f"-> {N_SWEEP} frequencies: {summary['ours_extrapolated_full_order_sweep_s']:.0f} s "
              "(extrapolated)")


if __name__ == "__main__":
    main()
