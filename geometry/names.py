"""Physical-group names: the contract between :mod:`geometry` and :mod:`vibroacoustic`.

Every builder in :mod:`geometry` tags each volume and each interface surface of the
meshes it writes with one of the names below, and :mod:`vibroacoustic.mesh` finds them
only by these names. The names live here and nowhere else.

Glider (:func:`geometry.glider.build_glider_mesh`)
--------------------------------------------------
Volumes (dimension 3); every tetrahedron is in exactly one of them:

``power_module``
    The power system (buoyancy pump and motor housing), mass ``m_A`` of the lumped model.
``ring1``
    First-stage isolator: the O-ring between the power module and the battery.
``battery``
    The battery pack with the cup that holds ring 1, the middle mass ``m_B``.
``ring2``
    Second-stage isolator: the C-ring between the battery and the frame.
``frame``
    The pressure hull section with its end caps, which carries the wing.
``wing``
    The two wing plates (one physical group, two volumes). ``frame`` + ``wing`` is ``m_C``.
``fluid``
    Surrounding water or air (only with a fluid domain).
``pml``
    Perfectly matched layer around the fluid (only with a fluid domain).

Which of ``ring1`` and ``ring2`` is rubber and which is aluminium is decided by the
isolation configuration (:func:`vibroacoustic.models.isolation.material_map`), not by the mesh: all
three configurations share one mesh.

Surfaces (dimension 2), with the side their normals point *away from* in
:data:`NORMAL_FROM`:

``drive``
    Front end face of the power module, where the harmonic force is applied.
``wing_front``
    Leading-edge faces of the wing, where the response (acceleration) is read.
``wet_surface``
    The whole outer surface of the structure (hull and wing). With a fluid it is the
    structure/fluid interface, normals from the structure into the fluid; in vacuo it
    is the free outer surface, normals outward.
``ring1_inner`` / ``ring1_outer``
    Power module / ring 1 and ring 1 / battery interfaces.
``ring2_inner`` / ``ring2_outer``
    Battery / ring 2 and ring 2 / frame interfaces.
``frame_wing``
    Frame / wing interface.
``fluid_pml_interface``
    Fluid / PML interface (a sphere), normals from the fluid into the PML.
``pml_outer``
    Outer surface of the PML (a sphere), normals outward.

Hull from a surface file (:func:`geometry.hull.build_hull_mesh`)
-----------------------------------------------------------------
``hull`` (volume: the solid body bounded by the user's surface) and ``wet_surface``
(its surface, normals outward). A hollow hull adds ``hull_cavity``: the inner surfaces of
its cavities, normals from the wall into the cavity. With a fluid
(:func:`geometry.hull_fluid.build_hull_fluid_mesh`) also ``fluid``, ``pml``,
``fluid_pml_interface`` and ``pml_outer`` as for the glider.

Stand-alone rings (:func:`geometry.rings.build_ring_mesh`)
----------------------------------------------------------
``ring`` (volume), ``ring_inner`` and ``ring_outer`` (the cylindrical surfaces, normals
outward from the ring), ``ring_sides`` (the two flat annular faces) and, for a C-ring,
``ring_gap_faces`` (the two faces that bound the gap).
"""

from __future__ import annotations

__all__ = [
    "POWER_MODULE",
    "RING1",
    "BATTERY",
    "RING2",
    "FRAME",
    "WING",
    "FLUID",
    "PML",
    "DRIVE",
    "WING_FRONT",
    "WET_SURFACE",
    "RING1_INNER",
    "RING1_OUTER",
    "RING2_INNER",
    "RING2_OUTER",
    "FRAME_WING",
    "FLUID_PML_INTERFACE",
    "PML_OUTER",
    "HULL",
    "HULL_CAVITY",
    "RING",
    "RING_INNER",
    "RING_OUTER",
    "RING_SIDES",
    "RING_GAP_FACES",
    "STRUCTURE_VOLUMES",
    "ISOLATOR_VOLUMES",
    "GLIDER_VOLUMES",
    "GLIDER_SURFACES",
    "FLUID_VOLUMES",
    "FLUID_SURFACES",
    "RING_VOLUMES",
    "RING_SURFACES",
    "NORMAL_FROM",
]

# --- glider volumes -----------------------------------------------------------------
POWER_MODULE = "power_module"
RING1 = "ring1"
BATTERY = "battery"
RING2 = "ring2"
FRAME = "frame"
WING = "wing"
FLUID = "fluid"
PML = "pml"

# --- glider surfaces ----------------------------------------------------------------
DRIVE = "drive"
WING_FRONT = "wing_front"
WET_SURFACE = "wet_surface"
RING1_INNER = "ring1_inner"
RING1_OUTER = "ring1_outer"
RING2_INNER = "ring2_inner"
RING2_OUTER = "ring2_outer"
FRAME_WING = "frame_wing"
FLUID_PML_INTERFACE = "fluid_pml_interface"
PML_OUTER = "pml_outer"

# --- hull from a surface file ------------------------------------------------------
HULL = "hull"
HULL_CAVITY = "hull_cavity"

# --- stand-alone ring ---------------------------------------------------------------
RING = "ring"
RING_INNER = "ring_inner"
RING_OUTER = "ring_outer"
RING_SIDES = "ring_sides"
RING_GAP_FACES = "ring_gap_faces"

#: Structural volumes of the glider, in load-path order (power module to wing).
STRUCTURE_VOLUMES: tuple[str, ...] = (POWER_MODULE, RING1, BATTERY, RING2, FRAME, WING)
#: The two isolator volumes, first stage then second stage.
ISOLATOR_VOLUMES: tuple[str, ...] = (RING1, RING2)
#: Volumes of an in-vacuo glider mesh.
GLIDER_VOLUMES: tuple[str, ...] = STRUCTURE_VOLUMES
#: Surfaces of an in-vacuo glider mesh.
GLIDER_SURFACES: tuple[str, ...] = (
    DRIVE,
    WING_FRONT,
    WET_SURFACE,
    RING1_INNER,
    RING1_OUTER,
    RING2_INNER,
    RING2_OUTER,
    FRAME_WING,
)
#: Extra volumes of a glider mesh with a fluid domain.
FLUID_VOLUMES: tuple[str, ...] = (FLUID, PML)
#: Extra surfaces of a glider mesh with a fluid domain.
FLUID_SURFACES: tuple[str, ...] = (FLUID_PML_INTERFACE, PML_OUTER)
#: Volumes of a stand-alone ring mesh.
RING_VOLUMES: tuple[str, ...] = (RING,)
#: Surfaces of a stand-alone ring mesh (``ring_gap_faces`` only for a C-ring).
RING_SURFACES: tuple[str, ...] = (RING_INNER, RING_OUTER, RING_SIDES)

#: For each interface surface, the volumes its normals point away from. The loader
#: orients facets of these surfaces so that the normal leaves an element of one of these
#: volumes (e.g. ``wet_surface``: from the structure into the fluid). Surfaces not listed
#: here are exterior surfaces of the mesh, whose normals point outward.
NORMAL_FROM: dict[str, tuple[str, ...]] = {
    WET_SURFACE: STRUCTURE_VOLUMES + (HULL,),
    HULL_CAVITY: (HULL,),
    WING_FRONT: (WING,),
    DRIVE: (POWER_MODULE,),
    RING1_INNER: (POWER_MODULE,),
    RING1_OUTER: (RING1,),
    RING2_INNER: (BATTERY,),
    RING2_OUTER: (RING2,),
    FRAME_WING: (FRAME,),
    FLUID_PML_INTERFACE: (FLUID,),
    PML_OUTER: (PML,),
    RING_INNER: (RING,),
    RING_OUTER: (RING,),
    RING_SIDES: (RING,),
    RING_GAP_FACES: (RING,),
}
