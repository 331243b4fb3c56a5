"""Shared pieces of the ring dynamic-stiffness studies (Figs. 12 and 13, Sec. 4.1).

Each figure has three panels: hardness HS (a), radial thickness h (b) and axial width b
(c) varied about a base ring, the others held. Every panel is computed in each drive
direction and written as ``<fig><panel>_<direction>.csv`` with columns ``freq_hz``,
``HS=60``, ``h=0.008``, ... (``|K_D|`` in N/m).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from geometry.cache import cached_ring_mesh
from geometry.rings import RingGeometry
from vibroacoustic.materials import rubber_from_shore
from vibroacoustic.mesh import load_mesh
from vibroacoustic.results import Panel, StudyResult, format_value
from vibroacoustic.ring_stiffness import RingStiffnessModel

logger = logging.getLogger(__name__)

#: 10 Hz, then 50-1000 Hz in 50 Hz steps: the paper's band. Fine enough to follow the
#: axial stiffness through its dip near the rubber layer's quarter-wave frequency
#: ``c_s / (4 h)`` (about 850 Hz for HS 50 and h = 8 mm).
FREQ_HZ = np.concatenate([[10.0], np.arange(50.0, 1000.0 + 1e-9, 50.0)])

#: Element size as a fraction of min(h, b): ``coarse`` one quadratic element through the
#: rubber (radial |K_D| within ~3 % of ``reference`` on the measured O-ring), ``reference``
#: two, ``fine`` three.
MESH_FRACTIONS = {"coarse": 1.0, "reference": 0.5, "fine": 1.0 / 3.0}


@dataclass(frozen=True)
class RingCase:
    """A ring study: base ring and hardness, the values varied and the drive directions."""

    study: str
    title: str
    base: RingGeometry
    hardness: float
    hardness_values: tuple[float, ...]
    thickness_values: tuple[float, ...]
    width_values: tuple[float, ...]
    directions: tuple[str, ...]


def _model(ring: RingGeometry, hardness: float, mesh: str) -> RingStiffnessModel:
    size = MESH_FRACTIONS[mesh] * min(ring.thickness, ring.width)
    path = cached_ring_mesh(ring, mesh_size=size)
    return RingStiffnessModel(load_mesh(path), rubber_from_shore(hardness).linearised())


def run_ring_case(case: RingCase, *, mesh: str = "coarse",
                  freq_hz: Sequence[float] = FREQ_HZ, progress: bool = True) -> StudyResult:
    """Compute all panels of ``case``; one assembly per ring geometry."""
    if mesh not in MESH_FRACTIONS:
        raise ValueError(f"mesh={mesh!r} is not allowed: must be one of {sorted(MESH_FRACTIONS)}")
    freq = np.asarray(freq_hz, dtype=float)
    start = time.perf_counter()
    # (panel, label, ring, hardness) for every curve
    curves = [("a", f"HS={format_value(v)}", case.base, v) for v in case.hardness_values]
    curves += [("b", f"h={format_value(v)}", dataclasses.replace(case.base, thickness=v),
                case.hardness) for v in case.thickness_values]
    curves += [("c", f"b={format_value(v)}", dataclasses.replace(case.base, width=v),
                case.hardness) for v in case.width_values]
    values: dict[tuple[str, str], dict[str, np.ndarray]] = {}
    sizes: dict[str, dict] = {}
    models: dict[RingGeometry, RingStiffnessModel] = {}
    # The base ring at the base hardness appears in all three panels: compute it once.
    computed: dict[tuple[RingGeometry, float], dict] = {}
    unique = list(dict.fromkeys((ring, hardness) for _, _, ring, hardness in curves))
    for ring, hardness in tqdm(unique, desc=case.study, unit="ring", disable=not progress):
        if ring not in models:
            models[ring] = _model(ring, case.hardness, mesh)
        rubber = rubber_from_shore(hardness).linearised()
        computed[(ring, hardness)] = models[ring].dynamic_stiffness(
            freq, case.directions, material=rubber)
    for panel, label, ring, hardness in curves:
        result = computed[(ring, hardness)]
        for direction in case.directions:
            values.setdefault((panel, direction), {})[label] = result.magnitude(direction)
        sizes[f"{panel}:{label}"] = {k: result.metadata[k] for k in
                                     ("n_dofs", "n_free_dofs", "n_elements", "assembly_time_s",
                                      "sweep_time_s")}
        solver = result.metadata["solver"]
    titles = {"a": "hardness HS", "b": "thickness h (m)", "c": "width b (m)"}
    panels = tuple(
        Panel(f"{case.study}{panel}_{direction}",
              f"{case.title}: {titles[panel]} varied, {direction} direction",
              freq, curves_, "Dynamic stiffness |K_D| (N/m)")
        for (panel, direction), curves_ in values.items()
    )
    meta = {
        "model": "P2/P1 mixed elasticity, outer surface fixed, inner surface driven",
        "mesh": mesh, "mesh_fraction_of_min_h_b": MESH_FRACTIONS[mesh],
        "base_ring": dataclasses.asdict(case.base), "base_hardness": case.hardness,
        "directions": list(case.directions), "curves": sizes,
        "solver": {k: solver[k] for k in ("backend", "options")},
        "frequency_hz": freq.tolist(), "run_time_s": round(time.perf_counter() - start, 2),
    }
    return StudyResult(case.study, panels, meta)
