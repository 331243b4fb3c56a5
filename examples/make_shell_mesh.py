"""Build the mesh of ``shell_in_water.toml``: an aluminium spherical shell in water.

Outer radius 0.1 m, wall 0.01 m (one quadratic element layer), water to r = 0.2 m in four
layers, then a PML 0.1 m thick in six layers; the closed sphere ``control_surface`` at
r = 0.15 m lies in the water. Groups (see :mod:`geometry.spheres`): volumes ``shell``,
``fluid_inner`` (water inside the control sphere), ``fluid``, ``pml``; surfaces
``shell_inner``, ``wet_surface``, ``control_surface``, ``fluid_pml_interface``,
``pml_outer``.

Usage::

    python examples/make_shell_mesh.py [OUT.msh]      # default: examples/shell.msh
    vibroacoustic solve examples/shell_in_water.toml --out results/shell_in_water
"""

from __future__ import annotations

import sys
from pathlib import Path

from geometry.spheres import build_sphere_mesh

#: Geometry of the example, m.
OUTER_RADIUS, WALL, FLUID_RADIUS, PML_THICKNESS = 0.1, 0.01, 0.2, 0.1


def make_shell_mesh(path: str | Path) -> Path:
    """Write the example mesh to ``path`` (MSH 4.1, about 2 s) and return the path."""
    return build_sphere_mesh(path, radius=OUTER_RADIUS, fluid_radius=FLUID_RADIUS,
                             surface_size=0.4, fluid_layers=4, pml_thickness=PML_THICKNESS,
                             pml_layers=6, shell_thickness=WALL, shell_layers=1,
                             control_radius=0.15)


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("shell.msh")
    print(make_shell_mesh(target))
