"""Solve a case: build the model once, sweep the frequencies, write the results.

:func:`solve_case` writes ``results.csv`` (the columns of
:class:`~vibroacoustic.case.build.CaseOutputs`) and ``metadata.json``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate as check
from ..physics.box_pml import BoxPMLProfile
from .build import CaseModel, build_model
from .mesh_build import built_mesh
from .parse import load_case
from .schema import Case, CaseResult

__all__ = ["solve_case"]

logger = logging.getLogger(__name__)


def _solution_norm(x: np.ndarray, omega: float) -> dict[str, float]:
    return {"solution_norm": float(np.linalg.norm(x))}


def _sweep(model: CaseModel, freqs: np.ndarray, executor: Any
           ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The output columns at every frequency, by the sweep engine (one factorisation of
    ``A(omega)`` each, :class:`~vibroacoustic.solve.frequency.Direct`, chunks of
    frequencies as tasks of ``executor`` if one is given); and the solver metadata
    (back-end, options, ``total_factor_time_s``, ``total_solve_time_s``) with the
    parallel run's report under ``parallel`` (``None`` in this process)."""
    from ..solve.frequency import Direct, FrequencyProblem, sweep

    # The engine needs an output; a case without output columns still solves (and writes
    # freq_hz alone).
    outputs = model.outputs if model.outputs.names else _solution_norm
    problem = FrequencyProblem(model.operator, model.load, outputs, name=model.case.name)
    result = sweep(problem, freqs, Direct(backend=model.case.solver.backend),
                   executor=executor)
    solver = dict(result.metadata["solver"])
    direct = result.metadata["direct"]
    solver["parallel"] = None if executor is None else {
        k: direct[k] for k in ("scheduler", "n_workers", "n_chunks", "n_worker_processes")}
    return {k: result.outputs[k] for k in model.outputs.names}, solver


def _writes_files(case: Case) -> bool:
    """Whether this process writes the results: all but the first process of a
    ``backend = "petsc"`` run under ``mpirun`` solved the same system and leave it to it."""
    if case.solver.backend != "petsc":
        return True
    from ..solve.petsc import mpi_rank_and_size

    return mpi_rank_and_size()[0] == 0


def _executor(scheduler: Any, n_workers: Any) -> Any:
    from ..solve.frequency import Executor

    if scheduler is None and n_workers is None:
        return None
    return Executor(scheduler, n_workers)  # refuses either by name


def solve_case(case_or_path: Case | str | Path, out_dir: str | Path | None = None, *,
               scheduler: Any = None, n_workers: int | None = None) -> CaseResult:
    """Solve a case at its frequencies; with ``out_dir``, write ``results.csv``,
    ``results.nc`` and ``metadata.json`` there (each atomically, ``metadata.json`` last;
    all or nothing: :func:`~vibroacoustic.results.result_folder`).

    The system is assembled once (an affine operator over the active unknowns); each
    frequency is one weighted sum of stored matrices, one factorisation and one solve.

    Parameters
    ----------
    case_or_path : Case or path-like
        The case, or its TOML file.
    out_dir : path-like, optional
        Folder of the results (default: none written).
    scheduler, n_workers : optional
        Run chunks of frequencies as tasks (:func:`~vibroacoustic.parallel.run_tasks`): on
        a local cluster of ``n_workers`` processes, on the Dask cluster at ``scheduler``
        (an address or a ``distributed.Client``), or one after another here with
        ``scheduler="serial"``. Each task runs with one BLAS thread, so these three give
        bit-identical results, also when a worker dies and its chunk runs again elsewhere.
        Default: this process, BLAS on every core (the same numbers to about 1e-10
        relative: multithreaded sums round differently).

    Returns
    -------
    CaseResult
        ``freq_hz``, the columns of the CSV, the metadata and the paths written.
    """
    from ..dataset import write_netcdf
    from ..results import Panel, result_folder, write_json, write_panel_csv

    start = time.perf_counter()
    # load_case meshes a [mesh.build] case; one made in Python is meshed here
    case = built_mesh(case_or_path) if isinstance(case_or_path, Case) else \
        load_case(case_or_path)
    # a Case built or changed in Python has not been through the file's checks
    freqs = check.positive_array("frequencies_hz", case.frequencies_hz)
    executor = _executor(scheduler, n_workers)
    model = build_model(case, start)
    columns, solver_meta = _sweep(model, freqs, executor)
    if "sound_power_w" in columns:
        for freq, power in zip(freqs, columns["sound_power_w"]):
            if power <= 0:
                logger.warning("%s: radiated power %.3g W <= 0 at %g Hz (lw_db = nan): the "
                               "mesh or the PML does not resolve this frequency", case.name,
                               power, freq)

    metadata = _metadata(model, freqs, solver_meta, list(columns))
    metadata["wall_time_s"] = round(time.perf_counter() - start, 3)
    paths: tuple[Path, ...] = ()
    if out_dir is not None and _writes_files(case):
        out = Path(out_dir)
        with result_folder(out) as written:
            panel = Panel("results", case.name, freqs, columns, "see metadata.json: columns")
            written.append(write_panel_csv(panel, out / "results.csv"))
            metadata["wall_time_s"] = round(time.perf_counter() - start, 3)
            dataset = CaseResult(case.name, freqs, columns, metadata).to_dataset()
            written.append(write_netcdf(dataset, out / "results.nc"))
            written.append(write_json(metadata, out / "metadata.json"))
        paths = tuple(written)
        logger.info("%s: %d frequencies, %d unknowns, wrote %s (%.2f s)", case.name,
                    freqs.size, model.active.size, out, metadata["wall_time_s"])
    return CaseResult(case.name, freqs, columns, metadata, paths)


def _build_record(case: Case) -> dict[str, Any] | None:
    """The ``[mesh.build]`` options and record of a case that meshed its hull, or None."""
    import json

    from .mesh_build import record_path

    if case.mesh_build is None:
        return None
    record = json.loads(record_path(case.mesh_file).read_text())
    return {**{k: str(v) if isinstance(v, Path) else v
               for k, v in dataclasses.asdict(case.mesh_build).items()}, **record}


def _mass_properties(model: CaseModel) -> dict[str, Any]:
    """Volume, mass and centre of mass of each solid volume group and of the whole
    structure, from the mesh (quadrature on its geometry, curved or not): what the
    tetrahedra hold, to compare with the CAD's values."""
    from ..mesh import subdomain_centroids, subdomain_volumes

    if not model.case.materials:
        return {}
    volumes, centroids = subdomain_volumes(model.mesh), subdomain_centroids(model.mesh)
    names = [m.volume for m in model.case.materials]
    volume = np.array([volumes[n] for n in names])
    mass = volume * np.array([m.material.density for m in model.case.materials])
    centre = np.array([centroids[n] for n in names])  # (parts, 3)
    parts = {n: {"volume_m3": float(v), "mass_kg": float(w), "centre_of_mass_m": c.tolist()}
             for n, v, w, c in zip(names, volume, mass, centre)}
    return {"parts": parts, "volume_m3": float(volume.sum()), "mass_kg": float(mass.sum()),
            "centre_of_mass_m": (mass @ centre / mass.sum()).tolist()}


def _metadata(model: CaseModel, freqs: np.ndarray, solver_meta: dict[str, Any],
              names: Sequence[str]) -> dict[str, Any]:
    """``metadata.json`` but for the wall time."""
    from ..conventions import ACCELERATION_REFERENCE, SOUND_POWER_REFERENCE, TIME_CONVENTION
    from ..results import package_versions

    case, mesh, parts, pml = model.case, model.mesh, model.parts, model.pml_profile
    acoustic = parts.acoustic
    return {
        "case": {"name": case.name, "description": case.description,
                 "file": None if case.source is None else str(case.source),
                 "input": dict(case.raw), "frequencies_hz": freqs.tolist()},
        "mesh": {"file": str(case.mesh_file.resolve()), "cell_type": type(mesh).__name__,
                 "n_elements": int(mesh.nelements), "n_vertices": int(mesh.p.shape[1]),
                 "volumes": {k: int(len(v)) for k, v in mesh.subdomains.items()},
                 "surfaces": {k: int(len(v)) for k, v in mesh.boundaries.items()},
                 "load_time_s": round(model.mesh_time_s, 4),
                 "build": _build_record(case)},
        "structure": _mass_properties(model),
        "model": {"kind": model.kind,
                  "medium": case.medium.kind,
                  "fluid": None if case.medium.fluid is None
                  else dataclasses.asdict(case.medium.fluid),
                  "materials": {m.volume: {**dataclasses.asdict(m.material), "mixed": m.mixed}
                                for m in case.materials},
                  "pml": None if pml is None else {
                      **({"shape": "box", "lower_m": list(pml.lower),
                          "upper_m": list(pml.upper), "termination": pml.termination}
                         if isinstance(pml, BoxPMLProfile) else
                         {"shape": "sphere", "inner_radius_m": pml.inner_radius,
                          "sublayers": pml.sublayers}),
                      "thickness_m": pml.thickness,
                      "absorption_np": pml.absorption, "power": pml.power,
                      "frequency_shift_rad_s": pml.frequency_shift,
                      "stretch_nodes": None if acoustic is None or acoustic.pml_stretch is None
                      else int(acoustic.pml_stretch.nodes.size)},
                  "absorbing_boundary": None if case.absorbing_boundary is None else {
                      "surface": case.absorbing_boundary.surface,
                      "order": case.absorbing_boundary.order,
                      "radius_m": None if acoustic is None or case.absorbing_boundary.order == 0
                      else acoustic.abc_radius},
                  "loads": list(model.loads),
                  "affine_terms": list(model.full_operator.labels),
                  "assembly_time_s": round(model.assembly_time_s, 4)},
        "dofs": {"structure": 0 if parts.structure is None else int(parts.structure.dofs.size),
                 "fluid": 0 if acoustic is None else int(acoustic.dofs.size),
                 "fixed": int(model.fixed.size), "unknowns": int(model.active.size)},
        "resolution": None if acoustic is None or model.resolution is None else {
            "elements_per_wavelength_at_max_frequency": round(float(model.resolution), 4),
            "max_element_size_m": acoustic.max_element_size(),
            "minimum_advised": case.solver.min_elements_per_wavelength},
        "solver": {**solver_meta, "n_frequencies": int(freqs.size),
                   "total_factor_time_s": round(solver_meta["total_factor_time_s"], 4),
                   "total_solve_time_s": round(solver_meta["total_solve_time_s"], 4)},
        "columns": _column_doc(names),
        "conventions": {"time": TIME_CONVENTION, "amplitudes": "peak (not rms)",
                        "acceleration_reference_ms2": ACCELERATION_REFERENCE,
                        "sound_power_reference_w": SOUND_POWER_REFERENCE,
                        "pressure_reference_pa": model.outputs.pressure_reference_pa},
        "versions": package_versions(),
        "wall_time_s": None,
    }


def _column_doc(names: Sequence[str]) -> dict[str, str]:
    doc = {"freq_hz": "frequency, Hz"}
    for name in names:
        if name == "sound_power_w":
            doc[name] = "radiated sound power 1/2 Re int p conj(v_n) dS over the sources, W"
        elif name == "lw_db":
            doc[name] = "sound power level 10 lg(W / 1e-12 W), dB"
        elif name == "control_surface_power_w":
            doc[name] = "power through outputs.control_surface, W"
        elif name.endswith("_accel_ms2"):
            doc[name] = "area average of |a| = omega^2 |u| over the surface, m/s^2 (amplitude)"
        elif name.endswith("_accel_db"):
            doc[name] = "acceleration level 20 lg(a / 1e-6 m/s^2), dB"
        elif name.endswith("_pressure_pa"):
            doc[name] = "pressure amplitude |p| at the point, Pa"
        elif name.endswith("_spl_db"):
            doc[name] = "sound pressure level 20 lg(|p| / sqrt 2 / p_ref), dB"
    return doc
