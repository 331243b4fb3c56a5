r"""Fail before meshing: the least a glider's fluid model can cost, from its domain alone.

A fluid domain (its clearance, radius, layer thickness) and a mesh sizing decide how many
elements gmsh will make; a large domain or a small fluid element can ask for millions of
them, and a user would then wait for the mesher and the assembly before the factorisation
runs out of memory. :func:`check_fluid_size` puts a *lower bound* on that cost from
numbers known before meshing, and refuses a model that cannot run on this machine.

The bound
    - volume: the fluid region (the sphere or box inside the PML, less the structure's
      bounding box, which holds more than the structure) and the PML shell, m^3;
    - tetrahedra: ``TETRAHEDRA_PER_CUBE * V / h^3`` per region, with ``h`` the region's
      element size (:func:`geometry.glider_mesh.glider_element_sizes`; a graded sizing
      only makes elements smaller near the structure, so its far size bounds the count
      from below). :data:`TETRAHEDRA_PER_CUBE` is below every count measured with gmsh:
      4.59-4.93 in a hollow sphere meshed uniformly (20 k to 436 k tetrahedra), 5.6 in the
      glider's PML and 7.3-13.0 in its fluid (coarse and default meshes in water);
    - unknowns: quadratic pressure, :data:`P2_NODES_PER_TETRAHEDRON` nodes per
      tetrahedron (measured 1.38-1.50 in the same meshes); the structure's unknowns are
      left out, which keeps the bound a bound;
    - memory: :func:`~vibroacoustic.solve.iterative.estimate_factorization_bytes` (the
      fill model calibrated on MUMPS's peaks) with ``nnz / n`` of a P2 Helmholtz matrix,
      :data:`~vibroacoustic.solve.iterative.HELMHOLTZ_P2_NNZ_PER_ROW`.

The check
    A model whose bound exceeds the memory available now plus the free disk space of the
    out-of-core folder (``$MUMPS_OOC_TMPDIR``, else ``/tmp``) cannot be
    factorised here even out of core: it is refused before meshing, by name, with the
    numbers. One whose bound exceeds the available memory alone will need out-of-core
    factors: a warning says so.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from geometry import names
from geometry.fluid import FluidDomain
from geometry.glider import GliderGeometry
from geometry.sizing import MeshSizing

from ..solve.iterative import HELMHOLTZ_P2_NNZ_PER_ROW, estimate_factorization_bytes
from ..solve.memory import available_memory_bytes, out_of_core_folder, out_of_core_free_bytes

if TYPE_CHECKING:
    from geometry.hull_glider import HullGlider

__all__ = [
    "P2_NODES_PER_TETRAHEDRON",
    "TETRAHEDRA_PER_CUBE",
    "FluidSizeEstimate",
    "check_fluid_size",
    "fluid_size_estimate",
]

logger = logging.getLogger(__name__)

#: Tetrahedra per ``h^3`` of volume, a lower bound of gmsh's counts (module docstring).
TETRAHEDRA_PER_CUBE = 4.5

#: Nodes of a quadratic tetrahedral mesh per tetrahedron, a lower bound (1.38 measured
#: on 436 k tetrahedra, more on smaller meshes).
P2_NODES_PER_TETRAHEDRON = 1.35


@dataclass(frozen=True)
class FluidSizeEstimate:
    """Lower bounds on a glider model's fluid before it is meshed.

    Attributes
    ----------
    fluid_volume_m3, pml_volume_m3 : float
        The fluid region less the structure's bounding box, and the PML shell, m^3.
    fluid_size_m, pml_size_m : float
        Their element sizes, m.
    tetrahedra : int
        At least this many fluid and PML tetrahedra.
    unknowns : int
        At least this many pressure unknowns (quadratic elements).
    factorization_bytes : int
        At least this much memory for the factorisation of the fluid alone, bytes.
    """

    fluid_volume_m3: float
    pml_volume_m3: float
    fluid_size_m: float
    pml_size_m: float
    tetrahedra: int
    unknowns: int
    factorization_bytes: int


def _volumes(glider: GliderGeometry | HullGlider, fluid: FluidDomain) -> tuple[float, float]:
    lower, upper = glider.bounding_box
    structure_box = math.prod(b - a for a, b in zip(lower, upper))
    t = fluid.pml_thickness
    if fluid.shape == "box":
        inner_lo, inner_hi = fluid.box(lower, upper)
        inner = math.prod(b - a for a, b in zip(inner_lo, inner_hi))
        outer = math.prod(b - a + 2 * t for a, b in zip(inner_lo, inner_hi))
    else:
        _, radius = fluid.sphere(lower, upper)
        inner = 4.0 / 3.0 * math.pi * radius ** 3
        outer = 4.0 / 3.0 * math.pi * (radius + t) ** 3
    return max(inner - structure_box, 0.0), outer - inner


def fluid_size_estimate(glider: GliderGeometry | HullGlider, fluid: FluidDomain,
                        sizing: MeshSizing) -> FluidSizeEstimate:
    """Lower bounds on the elements, unknowns and factorisation memory of the fluid and PML
    that :func:`geometry.glider_mesh.build_glider_mesh` would make (module docstring)."""
    from geometry.glider_mesh import glider_element_sizes

    sizes = glider_element_sizes(glider.section, sizing, fluid=fluid)
    fluid_volume, pml_volume = _volumes(glider, fluid)
    h_fluid, h_pml = sizes[names.FLUID], sizes[names.PML]
    tetrahedra = int(TETRAHEDRA_PER_CUBE * (fluid_volume / h_fluid ** 3
                                            + pml_volume / h_pml ** 3))
    unknowns = max(int(P2_NODES_PER_TETRAHEDRON * tetrahedra), 1)
    memory = estimate_factorization_bytes(unknowns, int(HELMHOLTZ_P2_NNZ_PER_ROW * unknowns))
    return FluidSizeEstimate(fluid_volume, pml_volume, h_fluid, h_pml, tetrahedra, unknowns,
                             memory)


def check_fluid_size(glider: GliderGeometry | HullGlider, fluid: FluidDomain,
                     sizing: MeshSizing, *,
                     memory_bytes: int | None = None, disk_bytes: int | None = None
                     ) -> FluidSizeEstimate:
    """Refuse, before meshing, a fluid model that cannot be factorised on this machine.

    Parameters
    ----------
    glider, fluid, sizing
        The model's geometry, fluid domain and mesh sizing.
    memory_bytes, disk_bytes : int, optional
        The memory available and the disk space free for out-of-core factors, bytes
        (default: measured now, :func:`~vibroacoustic.solve.memory.available_memory_bytes`
        and :func:`~vibroacoustic.solve.memory.out_of_core_free_bytes`).

    Returns
    -------
    FluidSizeEstimate

    Raises
    ------
    ValueError
        If even the lower bound on the factorisation exceeds the memory and the disk
        together; the message names ``fluid_domain`` and ``sizing`` with the numbers.
    """
    estimate = fluid_size_estimate(glider, fluid, sizing)
    memory = available_memory_bytes() if memory_bytes is None else int(memory_bytes)
    folder = out_of_core_folder()
    disk = out_of_core_free_bytes() if disk_bytes is None else int(disk_bytes)
    gib = 2.0 ** 30
    what = (f"its fluid and PML ({estimate.fluid_volume_m3:.3g} m^3 with elements of "
            f"{estimate.fluid_size_m:.3g} m, {estimate.pml_volume_m3:.3g} m^3 with "
            f"{estimate.pml_size_m:.3g} m) make at least {estimate.tetrahedra} tetrahedra "
            f"and {estimate.unknowns} unknowns, whose factorisation needs at least "
            f"{estimate.factorization_bytes / gib:.1f} GiB")
    if estimate.factorization_bytes > memory + disk:
        raise ValueError(
            f"fluid_domain={fluid!r} is not allowed with sizing={sizing!r}: {what}; this "
            f"machine has {memory / gib:.1f} GiB available and {disk / gib:.1f} GiB free "
            f"for out-of-core factors in {folder}. Use a smaller domain (clearance, radius, "
            "pml_thickness), a box domain, or larger fluid elements")
    if estimate.factorization_bytes > memory:
        logger.warning("%s, more than the %.1f GiB available: the factorisation will run "
                       "out of core (factors in %s)", what, memory / gib, folder)
    else:
        logger.info("fluid size before meshing: %s", what)
    return estimate
