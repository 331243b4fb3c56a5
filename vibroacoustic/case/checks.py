"""Checks of a case against its mesh: group names and dimensions (before the mesh is
loaded), then on the loaded mesh the enclosure of the structure by the fluid, the PML's
radii, which side each surface touches and the node of each point force. All run before
anything is assembled and raise :class:`CaseError` naming the key path."""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .loads import load_type, nearest_node
from .schema import Case, CaseError, FluidSpec, PMLSpec

__all__ = ["mesh_groups", "group_references", "check_groups", "element_mask",
           "check_enclosure", "pml_geometry", "box_pml_geometry", "check_touch", "nearest_node",
           "normal_from",
           "wrap"]


def wrap(key: str, err: Exception) -> CaseError:
    """``err`` as a :class:`CaseError` on ``key``."""
    return CaseError(f"{key}: {err}")


def mesh_groups(path: Path) -> dict[str, int]:
    """Named physical groups of a mesh file and their dimensions."""
    import meshio

    if not path.is_file():
        raise CaseError(f"mesh.file: {str(path)!r} does not exist")
    try:
        raw = meshio.read(path)
    except Exception as err:  # meshio raises many types
        raise CaseError(f"mesh.file: {str(path)!r} could not be read ({err})") from err
    return {name: int(dim) for name, (_, dim) in raw.field_data.items()
            if not name.startswith("gmsh:")}


def group_references(case: Case) -> list[tuple[str, str, int]]:
    """(key path, group name, dimension) of every group the case names."""
    refs = [(f"materials.{m.volume}", m.volume, 3) for m in case.materials]
    if case.fluid is not None:
        refs += [(f"fluid.volumes[{i}]", v, 3) for i, v in enumerate(case.fluid.volumes)]
        if case.fluid.wet_surface is not None:
            refs.append(("fluid.wet_surface", case.fluid.wet_surface, 2))
    if case.pml is not None:
        refs += [(f"pml.volumes[{i}]", v, 3) for i, v in enumerate(case.pml.volumes)]
        if case.pml.outer_surface is not None:
            refs.append(("pml.outer_surface", case.pml.outer_surface, 2))
    if case.absorbing_boundary is not None:
        refs.append(("absorbing_boundary.surface", case.absorbing_boundary.surface, 2))
    dims = {"surface": 2, "volume": 3}  # a point force's table names no group
    refs += [(f"loads.{ld.name}", ld.name, dims[group]) for ld in case.loads
             if (group := load_type(ld).group) in dims]
    refs += [(f"constraints.fixed[{i}]", s, 2) for i, s in enumerate(case.fixed)]
    refs += [(f"outputs.responses[{i}]", s, 2) for i, s in enumerate(case.outputs.responses)]
    if case.outputs.control_surface is not None:
        refs.append(("outputs.control_surface", case.outputs.control_surface, 2))
        refs += [(f"outputs.control_inside[{i}]", v, 3)
                 for i, v in enumerate(case.outputs.control_inside)]
    return refs


def check_groups(case: Case, groups: Mapping[str, int]) -> None:
    """Raise :class:`CaseError` for a group the case names that the mesh lacks (or that has
    the wrong dimension)."""
    kind = {3: "volume", 2: "surface"}
    for key, name, dim in group_references(case):
        have = sorted(n for n, d in groups.items() if d == dim)
        if name not in groups:
            near = difflib.get_close_matches(name, have, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise CaseError(f"{key}: {kind[dim]} group {name!r} is not in the mesh "
                            f"{str(case.mesh_file)!r}{hint}; its {kind[dim]} groups are {have}")
        if groups[name] != dim:
            raise CaseError(f"{key}: {name!r} is a {kind.get(groups[name], 'lower-dimensional')} "
                            f"group of the mesh, a {kind[dim]} group is needed; its "
                            f"{kind[dim]} groups are {have}")


def normal_from(case: Case) -> dict[str, tuple[str, ...]]:
    """The orientation rules the mesh is loaded with: the control surface's normals leave
    the volumes inside it."""
    out = {}
    if case.outputs.control_surface is not None:
        out[case.outputs.control_surface] = case.outputs.control_inside
    return out


# --- on the loaded mesh -----------------------------------------------------------------

def element_mask(mesh, volumes: Sequence[str]) -> np.ndarray:
    """True for the elements of the named volume groups."""
    mask = np.zeros(mesh.nelements, dtype=bool)
    for v in volumes:
        mask[np.asarray(mesh.subdomains[v])] = True
    return mask


def _touching(mesh, facets: np.ndarray, mask: np.ndarray) -> np.ndarray:
    from ..mesh import facet_sides

    side0, side1 = facet_sides(mesh, facets, mask)
    return side0 | side1


def check_enclosure(mesh, solid: np.ndarray, fluid: np.ndarray, spec: FluidSpec,
                    structure_volumes: Sequence[str]) -> None:
    """The structure (elements ``solid``, volume groups ``structure_volumes``) must not
    reach the outer boundary of the modelled domain, and every facet between structure and
    fluid (elements ``fluid``, the fluid and PML volumes) must be on ``spec.wet_surface``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from ..mesh import facet_sides

    modelled = solid | fluid
    all_facets = np.arange(mesh.facets.shape[1])
    a, b = facet_sides(mesh, all_facets, modelled)
    boundary = all_facets[a != b]
    tri = mesh.facets[:, boundary]
    nv = mesh.p.shape[1]
    rows = np.concatenate([tri[0], tri[1], tri[2]])
    cols = np.concatenate([tri[1], tri[2], tri[0]])
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(nv, nv))
    _, label = connected_components(graph, directed=False)
    verts = np.unique(tri)
    centre = np.asarray(spec.centre)[:, None]
    far = verts[np.argmax(np.linalg.norm(mesh.p[:, verts] - centre, axis=0))]
    outer = boundary[label[tri[0]] == label[far]]
    exposed = outer[_touching(mesh, outer, solid)]
    if exposed.size:
        raise CaseError(
            f"fluid.volumes={list(spec.volumes)}: the fluid domain does not enclose the "
            f"structure: {exposed.size} of the {outer.size} facets of the outer boundary of the "
            f"modelled domain belong to the structure ({list(structure_volumes)})")
    s0, s1 = facet_sides(mesh, all_facets, solid)
    f0, f1 = facet_sides(mesh, all_facets, fluid)
    between = all_facets[(s0 & f1) | (s1 & f0)]
    wet = np.asarray(mesh.boundaries[spec.wet_surface])
    missing = np.setdiff1d(between, wet)
    if missing.size:
        raise CaseError(
            f"fluid.wet_surface={spec.wet_surface!r}: {missing.size} of the "
            f"{between.size} facets between the structure and the fluid are not in it, so the "
            "fluid would not feel the structure there; tag the whole interface")


def _radii(mesh, mask: np.ndarray, centre: np.ndarray) -> np.ndarray:
    verts = np.unique(mesh.t[:, mask])
    return np.linalg.norm(mesh.p[:, verts] - centre[:, None], axis=0)


def pml_geometry(mesh, spec: PMLSpec, fluid: FluidSpec, solid: np.ndarray,
                 fluid_only: np.ndarray) -> tuple[float, float]:
    """``(inner radius, thickness)`` of the PML: the case's values checked against what
    the PML volumes span about ``fluid.centre`` (2 % of the thickness), else the mesh's."""
    centre = np.asarray(fluid.centre)
    r = _radii(mesh, element_mask(mesh, spec.volumes), centre)
    r_in, r_out = float(r.min()), float(r.max())
    span = r_out - r_in
    if span <= 1e-9 * max(r_out, 1e-300):
        raise CaseError(f"pml.volumes={list(spec.volumes)}: the PML has no thickness in the "
                        "mesh")
    tol = 0.02 * span
    inner = r_in if spec.inner_radius is None else spec.inner_radius
    thickness = span if spec.thickness is None else spec.thickness
    if abs(inner - r_in) > tol:
        raise CaseError(f"pml.inner_radius={inner!r} does not match the mesh: the PML volumes "
                        f"{list(spec.volumes)} span r = {r_in:.6g} .. {r_out:.6g} m about "
                        f"fluid.centre={list(fluid.centre)}")
    if abs(thickness - span) > tol:
        raise CaseError(f"pml.thickness={thickness!r} does not match the mesh: the PML volumes "
                        f"{list(spec.volumes)} span r = {r_in:.6g} .. {r_out:.6g} m "
                        f"(thickness {span:.6g} m) about fluid.centre={list(fluid.centre)}")
    inside = solid | fluid_only
    if inside.any():
        r_max = float(_radii(mesh, inside, centre).max())
        if r_max > inner + tol:
            raise CaseError(f"pml.inner_radius={inner!r}: the structure and fluid reach "
                            f"r = {r_max:.6g} m, inside the PML; the PML must enclose them")
    return inner, thickness


def box_pml_geometry(mesh, spec: PMLSpec, solid: np.ndarray, fluid_only: np.ndarray
                     ) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """``(lower, upper, thickness)`` of a box PML: the interface is the bounding box of the
    structure and fluid, the outer walls that of the PML volumes, the same distance out on
    every side (2 % of it); the case's values are checked against them."""
    def extent(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pts = mesh.p[:, np.unique(mesh.t[:4, mask])]
        return pts.min(axis=1), pts.max(axis=1)

    pml = element_mask(mesh, spec.volumes)
    inside = solid | fluid_only
    if not inside.any():
        raise CaseError("pml.shape = 'box': there is no fluid or structure inside the PML")
    lo, hi = extent(inside)
    out_lo, out_hi = extent(pml)
    sides = np.concatenate([lo - out_lo, out_hi - hi])
    span = float(sides.mean())
    if span <= 0.0 or np.abs(sides - span).max() > 0.02 * span:
        raise CaseError(f"pml.volumes={list(spec.volumes)}: not a box layer of one thickness; "
                        f"it reaches {np.round(sides, 6).tolist()} m beyond the fluid and "
                        "structure on the sides -x, -y, -z, +x, +y, +z")
    lower = tuple(float(v) for v in lo) if spec.lower is None else spec.lower
    upper = tuple(float(v) for v in hi) if spec.upper is None else spec.upper
    thickness = span if spec.thickness is None else spec.thickness
    for key, given, mesh_value in (("lower", lower, lo), ("upper", upper, hi)):
        if np.abs(np.asarray(given) - mesh_value).max() > 0.02 * span:
            raise CaseError(f"pml.{key}={list(given)!r} does not match the mesh: the fluid and "
                            f"structure span {lo.round(6).tolist()} .. {hi.round(6).tolist()} m")
    if abs(thickness - span) > 0.02 * span:
        raise CaseError(f"pml.thickness={thickness!r} does not match the mesh: the PML volumes "
                        f"{list(spec.volumes)} are {span:.6g} m thick")
    return lower, upper, thickness


def check_touch(mesh, name: str, key: str, mask: np.ndarray, what: str) -> None:
    """Every facet of surface ``name`` must touch an element of ``mask`` (``what``:
    ``"structural"``, ``"fluid"``)."""
    facets = np.asarray(mesh.boundaries[name])
    ok = _touching(mesh, facets, mask)
    if not ok.all():
        raise CaseError(f"{key}: {int((~ok).sum())} of the {facets.size} facets of surface "
                        f"{name!r} touch no {what} element")
