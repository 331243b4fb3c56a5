r"""Case-file loads of any field: expressions, body forces, point forces and the plane-wave
absorbing boundary, each against a closed form, and the input they refuse.

Meshes:

* the example sphere of ``examples/make_shell_mesh.py`` (radius a = 0.1 m, aluminium wall
  0.01 m, water to R = 0.2 m in four layers; the PML volume left out), for the oscillating
  rigid sphere and the free shell;
* a box ``[0, L] x [0, w] x [0, w]``, L = 1 m, w = 0.1 m, built here with gmsh (two halves
  fragmented, so the mid-plane x = L/2 is a surface group; a node embedded at the centre
  of the end x = L): a bar (aluminium-like, Poisson ratio 0, so the 3-D solution is
  exactly the 1-D one) or a water-filled duct. Groups: volume ``box``; surfaces ``x0``,
  ``xmid``, ``x1``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from exact.spheres import radiating_sphere_power
from meshes import example_shell_mesh
from vibroacoustic.case import CaseError, load_case, solve_case
from vibroacoustic.case.expressions import parse_expression
from vibroacoustic.materials import ALUMINIUM, WATER

A, H = 0.1, 0.01  # sphere radius and shell wall, m (examples/make_shell_mesh.py)
L, W = 1.0, 0.1  # box length and width, m
RHO_BAR, E_BAR = 2700.0, 7.0e10  # the bar's density and Young's modulus (Poisson ratio 0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder with the example's sphere mesh ``shell.msh`` and the box ``box.msh``."""
    out = tmp_path_factory.mktemp("loads")
    example_shell_mesh(out / "shell.msh")
    _box_mesh(out / "box.msh")
    return out


def _box_mesh(path: Path, size: float = 0.05) -> Path:
    """The box of the module docstring, linear tetrahedra of about ``size``."""
    import gmsh

    from geometry._gmsh import add_physical, gmsh_session, set_mesh_options, write_msh

    eps = 1e-6

    def faces_at(x: float) -> list[int]:
        return [t for _, t in gmsh.model.getEntitiesInBoundingBox(
            x - eps, -eps, -eps, x + eps, W + eps, W + eps, 2)]

    with gmsh_session("box"):
        occ = gmsh.model.occ
        left = occ.addBox(0.0, 0.0, 0.0, L / 2, W, W)
        right = occ.addBox(L / 2, 0.0, 0.0, L / 2, W, W)
        occ.fragment([(3, left)], [(3, right)])
        tip = occ.addPoint(L, W / 2, W / 2)
        occ.synchronize()
        gmsh.model.mesh.embed(0, [tip], 2, faces_at(L)[0])
        add_physical(3, [t for _, t in gmsh.model.getEntities(3)], "box")
        for name, x in (("x0", 0.0), ("xmid", L / 2), ("x1", L)):
            add_physical(2, faces_at(x), name)
        set_mesh_options(size_min=size / 2, size_max=size, order=1)
        gmsh.model.mesh.generate(3)
        write_msh(path)
    return path


def _write(folder: Path, text: str, name: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


# --- the expressions themselves ---------------------------------------------------------

def test_expression_coordinates_about_a_centre():
    """x, y, z are the point's coordinates; r, theta, phi are spherical about the centre,
    theta the polar angle from +z and phi the azimuth from +x towards +y; the evaluation is
    vectorised over any shape of points and complex where the expression is."""
    c = (1.0, 2.0, 3.0)
    d = np.array([[0.0, 0.0, 2.0], [0.0, 3.0, 0.0], [-4.0, 0.0, 0.0], [1.0, 1.0, -1.0]]).T
    points = (d + np.array(c)[:, None]).reshape(3, 2, 2)
    value = {name: parse_expression(name, "k", centre=c).evaluate(points).ravel()
             for name in ("x", "y", "z", "r", "theta", "phi")}
    np.testing.assert_allclose(value["x"], points[0].ravel())
    np.testing.assert_allclose(value["r"], [2.0, 3.0, 4.0, np.sqrt(3.0)])
    np.testing.assert_allclose(value["theta"], [0.0, np.pi / 2, np.pi / 2,
                                                np.pi - np.arccos(1 / np.sqrt(3))])
    np.testing.assert_allclose(value["phi"], [0.0, np.pi / 2, np.pi, np.pi / 4])
    dipole = parse_expression("1j * 0.01 * cos(theta)", "k", centre=c).evaluate(points)
    assert dipole.shape == (2, 2) and dipole.dtype == complex
    np.testing.assert_allclose(dipole.ravel(), 0.01j * (d[2] / np.linalg.norm(d, axis=0)),
                               atol=1e-15)
    patch = parse_expression("where(z > 3.5, 2.0, -1.0) * maximum(pi, e) + 2 ** -1", "k")
    np.testing.assert_allclose(patch.evaluate(points).ravel(),
                               np.array([2.0, -1.0, -1.0, -1.0]) * np.pi + 0.5)
    assert parse_expression("3", "k").evaluate(points).shape == (2, 2)


# --- (a) an oscillating rigid sphere: U cos(theta) --------------------------------------

DIPOLE = """
[mesh]
file = "shell.msh"
[frequencies]
values_hz = [500.0]
[medium]
kind = "water"
[fluid]
volumes = ["fluid_inner", "fluid"]
[absorbing_boundary]
surface = "fluid_pml_interface"
order = 2
[loads.wet_surface]
normal_velocity_ms = "0.01 * cos(theta)"
"""


def test_oscillating_sphere_from_an_expression_matches_the_dipole(folder):
    """A rigid sphere (the shell and its inside left out) oscillating along z with
    U = 0.01 m/s: ``normal_velocity_ms = "0.01 * cos(theta)"``, water to R = 0.2 m with the
    second-order Bayliss-Turkel condition, which annihilates both terms of the dipole's
    expansion, so only discretisation is left. Exact (Morse & Ingard 7.2):
    W = 1/2 |U|^2 Re[-i rho c h_1(ka)/h_1'(ka)] 4 pi a^2 / 3. Measured -0.0044 dB at
    500 Hz; tolerance 0.05 dB (the power amplifies near-field phase error by
    2/(ka)^3 = 1e3 at 500 Hz; test_acoustics_sphere bounds the same mesh so).

    The same load as a complex amplitude (``"1j * 0.01 * cos(theta)"``: the phase changes,
    not the power; measured 3e-16) and as a Python function on the Python API
    (``AcousticModel.normal_velocity_load(boundary, function)``) give the same power to
    round-off (tolerance relative 1e-9: two sparse factorisations of the same matrix)."""
    from vibroacoustic.mesh.loader import load_mesh
    from vibroacoustic.post import prescribed_velocity_power
    from vibroacoustic.solve.direct import factorize
    from vibroacoustic.system import AcousticModel

    u, f = 0.01, 500.0
    omega = 2 * np.pi * f
    result = solve_case(_write(folder, DIPOLE, "dipole.toml"))
    w = result["sound_power_w"][0]
    exact = radiating_sphere_power(n=1, radius=A, omega=omega, density=WATER.density,
                                   sound_speed=WATER.sound_speed, velocity=u)
    assert abs(10 * np.log10(w / exact)) < 0.05
    recorded = result.metadata["model"]["loads"]
    assert recorded == [{"table": "loads.wet_surface", "kind": "normal_velocity",
                         "normal_velocity_ms": "0.01 * cos(theta)", "centre": [0.0, 0.0, 0.0]}]
    assert result.metadata["model"]["absorbing_boundary"]["order"] == 2

    complex_text = DIPOLE.replace('"0.01 * cos(theta)"', '"1j * 0.01 * cos(theta)"')
    w_complex = solve_case(_write(folder, complex_text, "dipole_complex.toml"))
    assert w_complex["sound_power_w"][0] == pytest.approx(w, rel=1e-9)

    def velocity(x, n):
        return u * x[2] / np.linalg.norm(x, axis=0)

    mesh = load_mesh(folder / "shell.msh", normal_from={})
    model = AcousticModel(mesh, WATER, ["fluid_inner", "fluid"],
                          absorbing_boundary="fluid_pml_interface", abc_order=2)
    d = model.dofs
    p = np.zeros(model.n_dofs, dtype=complex)
    load = model.normal_velocity_load("wet_surface", velocity)
    p[d] = factorize(model.operator()(omega)[d][:, d]).solve(load(omega)[d])
    w_api = prescribed_velocity_power(model, p, "wet_surface", velocity)
    assert w_api == pytest.approx(w, rel=1e-9)


# --- (b) the plane-wave absorbing boundary in a duct ------------------------------------

DUCT = """
[mesh]
file = "box.msh"
[frequencies]
values_hz = [937.5, 1687.5]
[medium]
kind = "water"
[fluid]
volumes = ["box"]
[absorbing_boundary]
surface = "x1"
order = 0
[loads.x0]
normal_velocity_ms = 0.001
[outputs.points]
p1 = [0.1, 0.05, 0.05]
p2 = [0.37, 0.03, 0.06]
p3 = [0.62, 0.05, 0.05]
p4 = [0.9, 0.07, 0.04]
"""
V0 = 0.001


def test_plane_wave_absorbing_boundary_is_exact_in_a_duct(folder):
    """A water-filled duct, rigid walls, driven by a uniform normal velocity v0 at x = 0
    and closed at x = L by ``order = 0``, d_n p = -ik p. Exact (exp(+i omega t), outgoing
    exp(-ikx)): p = rho c v0 exp(-ikx), so |p| = rho c v0 everywhere and
    W = 1/2 rho c v0^2 w^2. The frequencies put the largest reflection of BGT-1 into the
    power (kL = pi/4 + n pi; kR = 3.9 and 7.1). Measured: power -3e-6 / -1e-4 dB, |p| at
    four points at most 1.2e-5 / 1.2e-4 relative (the dispersion error of the P2 plane wave
    with 14 and 8 elements per wavelength, counted with the longest edge); tolerances
    1e-3 dB and 1e-3.

    The first-order Bayliss-Turkel condition on the same surface (radius R, the mean
    distance of its nodes from the origin) adds 1/R: d_n p = -(ik + 1/R) p, which reflects
    B = -exp(-2ikL)/(1 + 2ikR); the same solution with that reflection (W = 1/2 rho c v0^2
    w^2 Re[(1 + B)/(1 - B)]) gives its power (measured 4e-6 / 1e-4 dB; tolerance 1e-3 dB),
    1.09 and 0.61 dB from the exact duct: the case file's order 0 is the condition that is
    exact here."""
    rho_c = WATER.density * WATER.sound_speed
    exact_w = 0.5 * rho_c * V0 ** 2 * W ** 2
    result = solve_case(_write(folder, DUCT, "duct.toml"))
    for i in range(2):
        assert abs(10 * np.log10(result["sound_power_w"][i] / exact_w)) < 1e-3
        for j in range(4):
            assert result[f"p{j + 1}_pressure_pa"][i] / (rho_c * V0) == pytest.approx(
                1.0, abs=1e-3)
    assert result.metadata["model"]["absorbing_boundary"] == {
        "surface": "x1", "order": 0, "radius_m": None}

    bgt1 = solve_case(_write(folder, DUCT.replace("order = 0", "order = 1"), "duct1.toml"))
    radius = bgt1.metadata["model"]["absorbing_boundary"]["radius_m"]
    assert radius == pytest.approx(np.sqrt(L ** 2 + W ** 2 / 3 * 2), rel=2e-2)
    for i, f in enumerate(bgt1.freq_hz):
        k = 2 * np.pi * f / WATER.sound_speed
        b = -np.exp(-2j * k * L) / (1 + 2j * k * radius)
        with_reflection = exact_w * np.real((1 + b) / (1 - b))
        assert abs(10 * np.log10(bgt1["sound_power_w"][i] / with_reflection)) < 1e-3
        assert abs(10 * np.log10(bgt1["sound_power_w"][i] / exact_w)) > 0.2

    with pytest.raises(CaseError, match=r"^absorbing_boundary\.radius: not allowed with "
                       r"absorbing_boundary\.order = 0"):
        load_case(_write(folder, DUCT.replace("order = 0", "order = 0\nradius = 1.0"),
                         "bad.toml"))
    with pytest.raises(CaseError, match=r"^absorbing_boundary\.order=3 is not allowed: must "
                       r"be one of \[0, 1, 2\]"):
        load_case(_write(folder, DUCT.replace("order = 0", "order = 3"), "bad.toml"))


# --- (c) a body force on a fixed-free bar; (d) a point force at its end ------------------

BAR = f"""
[mesh]
file = "box.msh"
[frequencies]
values_hz = [10.0, 300.0]
[medium]
kind = "vacuum"
[materials.box]
density = {RHO_BAR}
youngs_modulus = {E_BAR}
poisson_ratio = 0.0
[constraints]
fixed = ["x0"]
[outputs]
responses = ["xmid", "x1"]
"""


def _bar_k(f: float) -> float:
    """Wavenumber of longitudinal waves in the bar, 1/m (c = sqrt(E / rho))."""
    return 2 * np.pi * f / np.sqrt(E_BAR / RHO_BAR)


def test_uniform_body_force_on_a_fixed_free_bar(folder):
    """``body_force_n_m3 = [b, 0, 0]`` on the bar, fixed at x = 0 (all components: with
    Poisson ratio 0 the exact solution has no lateral motion, so the clamp is exact), free
    elsewhere. Exact: E u'' + rho omega^2 u + b = 0, u(0) = 0, u'(L) = 0, so
    u(x) = b / (rho omega^2) (cos kx + tan kL sin kx - 1) (static limit
    b (L x - x^2 / 2) / E); the responses are omega^2 |u| at x = L/2 and L (the section
    moves as one). Measured 3e-13 at 10 Hz (all but static: the quadratic, which P2
    reproduces) and 1.3e-10 at 300 Hz (kL = 0.37, the dynamic part 6 % of the response:
    the Galerkin solution of a 1-D problem is exact at its nodes, and both planes are
    nodes). Tolerance 1e-6: far below the dynamic part, far above round-off. Given as an
    expression (``"1e4 + 0 * x"``) it is the same load (measured equal; tolerance 1e-9)."""
    b = 1.0e4
    text = BAR + f"[loads.box]\nbody_force_n_m3 = [{b}, 0.0, 0.0]\n"
    result = solve_case(_write(folder, text, "body.toml"))
    for i, f in enumerate(result.freq_hz):
        omega, k = 2 * np.pi * f, _bar_k(f)
        for name, x in (("xmid", L / 2), ("x1", L)):
            u = b / (RHO_BAR * omega ** 2) * (np.cos(k * x) + np.tan(k * L) * np.sin(k * x) - 1)
            assert result[f"{name}_accel_ms2"][i] / (omega ** 2 * u) == pytest.approx(
                1.0, abs=1e-6)
    as_text = solve_case(_write(folder, text.replace(f"[{b}, 0.0, 0.0]", f'["{b} + 0 * x", '
                                                     "0.0, 0.0]"), "body_text.toml"))
    np.testing.assert_allclose(as_text["x1_accel_ms2"], result["x1_accel_ms2"], rtol=1e-9)


def test_linearly_varying_body_force_from_an_expression(folder):
    """``body_force_n_m3 = ["2e4 * x", 0, 0]`` (b = beta x): E u'' + rho omega^2 u =
    -beta x, u(0) = 0, u'(L) = 0 gives u = beta / (rho omega^2) (sin kx / (k cos kL) - x)
    (static limit beta (L^2 x / 2 - x^3 / 6) / E, a cubic, which P2 does not reproduce
    but whose nodal values the 1-D Galerkin solution has exactly). Measured 3e-11 at 10 Hz
    and 2.7e-9 at 300 Hz; tolerance 1e-6 as for the uniform force. A load evaluated at the
    wrong points (or not varying) would miss by the ratio of the two closed forms, > 10 %."""
    beta = 2.0e4
    text = BAR + '[loads.box]\nbody_force_n_m3 = ["2e4 * x", 0.0, 0.0]\n'
    result = solve_case(_write(folder, text, "body_x.toml"))
    for i, f in enumerate(result.freq_hz):
        omega, k = 2 * np.pi * f, _bar_k(f)
        for name, x in (("xmid", L / 2), ("x1", L)):
            u = beta / (RHO_BAR * omega ** 2) * (np.sin(k * x) / (k * np.cos(k * L)) - x)
            assert result[f"{name}_accel_ms2"][i] / (omega ** 2 * u) == pytest.approx(
                1.0, abs=1e-6)


def test_point_force_at_the_nearest_node_of_a_bar(folder):
    """``point_force_n = [F, 0, 0]`` at ``position`` 2 mm from the node at the centre of the
    end x = L: the force acts at that node, and the metadata names it and the distance.
    Far from the point (Saint-Venant: the local field decays like exp(-pi x / w), 1e-7 at
    the mid-plane, five widths away) the bar carries the uniform stress F / A: exact
    u(x) = F sin kx / (E A k cos kL) (static F x / (E A)); the response at x = L/2 is
    omega^2 |u(L/2)|. Measured 5e-13 at 10 Hz and 1e-8 at 300 Hz; tolerance 1e-5 (the
    Saint-Venant residue and the unstructured mesh's asymmetry; the singular field around
    the point is resolved only to the mesh, but it does not reach the mid-plane). A
    position farther from the structure than the longest edge at its nearest node is
    refused, naming it."""
    force = 100.0
    text = BAR + ("[loads.end]\npoint_force_n = [100.0, 0.0, 0.0]\n"
                  f"position = [{L}, {W / 2}, {W / 2 - 0.002}]\n")
    result = solve_case(_write(folder, text, "point.toml"))
    for i, f in enumerate(result.freq_hz):
        omega, k = 2 * np.pi * f, _bar_k(f)
        u = force * np.sin(k * L / 2) / (E_BAR * W ** 2 * k * np.cos(k * L))
        assert result["xmid_accel_ms2"][i] / (omega ** 2 * u) == pytest.approx(1.0, abs=1e-5)
    (entry,) = result.metadata["model"]["loads"]
    assert entry["table"] == "loads.end" and entry["kind"] == "point_force"
    assert entry["point_force_n"] == [100.0, 0.0, 0.0]
    np.testing.assert_allclose(entry["node_position_m"], [L, W / 2, W / 2], atol=1e-9)
    assert entry["distance_m"] == pytest.approx(0.002, rel=1e-6)
    assert isinstance(entry["node"], int)

    far = text.replace(f"position = [{L}, {W / 2}, {W / 2 - 0.002}]",
                       f"position = [{L + 0.5}, {W / 2}, {W / 2}]")
    with pytest.raises(CaseError, match=r"^loads\.end\.position=\[1\.5, 0\.05, 0\.05\] is not "
                       r"allowed: the nearest node of the structure, at \[1\.0, 0\.05, 0\.05\], "
                       r"is 0\.5 m away, farther than the longest edge of its elements"):
        solve_case(_write(folder, far, "far.toml"))


# --- (e) traction and pressure expressions on the free shell ----------------------------

SHELL = """
[mesh]
file = "shell.msh"
[frequencies]
values_hz = [10.0]
[medium]
kind = "vacuum"
[materials.shell]
preset = "aluminium"
[outputs]
responses = ["wet_surface"]
"""


def test_traction_expression_with_a_known_moment_turns_the_free_shell(folder):
    """``traction_pa = [0, 0, "t0 * x / a"]`` on the outer sphere of the free shell: no
    resultant (int x dS = 0) and a moment about y, M = -(t0 / a) int x^2 dS =
    -4 pi t0 a^3 / 3. At 10 Hz, far below the first elastic mode, the shell turns as a rigid
    body at alpha = |M| / I, I = 8 pi rho (a^5 - b^5) / 15, and the mean |a| over the outer
    sphere is alpha times the mean distance from the y axis, a pi / 4 (Newton and Euler;
    the elastic part is 1e-6 of it). Measured 1.9e-5 (the curved P2 sphere's area and
    volume); tolerance 1e-3. A traction evaluated at the wrong points would turn it by
    another moment, or not at all."""
    t0, b = 2.0, A - H
    text = SHELL + f'[loads.wet_surface]\ntraction_pa = [0.0, 0.0, "{t0} * x / {A}"]\n'
    result = solve_case(_write(folder, text, "moment.toml"))
    moment = 4 * np.pi * t0 * A ** 3 / 3
    inertia = 8 * np.pi * ALUMINIUM.density * (A ** 5 - b ** 5) / 15
    mean_accel = moment / inertia * A * np.pi / 4
    assert result["wet_surface_accel_ms2"][0] / mean_accel == pytest.approx(1.0, abs=1e-3)
    assert result.metadata["model"]["loads"][0]["traction_pa"] == [0.0, 0.0,
                                                                   f"{t0} * x / {A}"]


def test_pressure_expression_equals_the_uniform_pressure(folder):
    """``pressure_pa = "1.0 + 0 * x"`` goes through the expression path (evaluated at the
    quadrature points, assembled with the same oriented facets); it must give the uniform
    pressure's response to round-off (measured equal; tolerance 1e-9), at 500 Hz on the
    shell's inner surface."""
    text = SHELL.replace("[10.0]", "[500.0]") + "[loads.shell_inner]\npressure_pa = 1.0\n"
    constant = solve_case(_write(folder, text, "p_const.toml"))
    varying = solve_case(_write(folder, text.replace("pressure_pa = 1.0",
                                                     'pressure_pa = "1.0 + 0 * x"'),
                                "p_expr.toml"))
    np.testing.assert_allclose(varying["wet_surface_accel_ms2"],
                               constant["wet_surface_accel_ms2"], rtol=1e-9)


# --- what is refused ----------------------------------------------------------------------

@pytest.mark.parametrize("value, match", [
    ('"__import__(\'os\').system(\'ls\')"', r"=.* is not allowed: the call of "
     r".__import__\('os'\)\.system."),
    ('"x.real"', r"=.* is not allowed: attribute access 'x\.real'"),
    ('"[x, y][0]"', r"=.* is not allowed: a subscript '\[x, y\]\[0\]'"),
    ('"foo * 2"', r"=.* is not allowed: the unknown name 'foo'"),
    ('"2 * j"', r"=.* is not allowed: the unknown name 'j' \(write 1j for the imaginary "
     r"unit\)"),
    ('"gamma(x)"', r"=.* is not allowed: the call of the unknown function 'gamma'"),
    ('"(lambda: 1)()"', r"=.* is not allowed: the call of 'lambda: 1'"),
    ('"sum(v for v in x)"', r"=.* is not allowed: the call of the unknown function 'sum'"),
    ('"sin([v for v in x])"', r"=.* is not allowed: a comprehension '\[v for v in x\]'"),
    ('"cos(\'x\')"', r"=.* is not allowed: the constant \"'x'\""),
    ('"sin(x, y)"', r"=.* is not allowed: the call 'sin\(x, y\)' \(sin takes 1 argument, "
     r"not 2\)"),
    ('"x // 2"', r"=.* is not allowed: the operator 'x // 2'"),
    ('"0.01 * cos(theta"', r"=.* is not allowed: not a valid expression"),
    (f'"{"x + " * 200}x"', r": an expression of 801 characters is not allowed: at most 500"),
])
def test_unsafe_or_unknown_expressions_are_refused_naming_the_key(folder, value, match):
    """Anything outside the whitelist (numbers, x y z r theta phi pi e, + - * / **,
    comparisons, the listed NumPy functions) is refused by load_case, naming the key and
    the offending part; nothing of the text is executed."""
    text = DIPOLE.replace('"0.01 * cos(theta)"', value)
    with pytest.raises(CaseError, match=r"^loads\.wet_surface\.normal_velocity_ms" + match):
        load_case(_write(folder, text, "unsafe.toml"))


def test_non_finite_expression_is_refused_naming_the_key(folder):
    """``sqrt(z)`` is nan on the lower half of the sphere: solve_case refuses it before
    anything is solved, naming the key, how many points and one of them."""
    text = DIPOLE.replace('"0.01 * cos(theta)"', '"sqrt(z)"')
    with pytest.raises(CaseError, match=r"^loads\.wet_surface\.normal_velocity_ms='sqrt\(z\)' "
                       r"is not allowed: it is not finite \(nan\) at \d+ of the \d+ points "
                       r"where it is evaluated, e\.g\. at x = \[.*\] m"):
        solve_case(_write(folder, text, "nan.toml"))
    text = SHELL + '[loads.wet_surface]\ntraction_pa = [0.0, "1 / (x - x)", 0.0]\n'
    with pytest.raises(CaseError, match=r"^loads\.wet_surface\.traction_pa\[1\]='1 / \(x - x\)' "
                       r"is not allowed: it is not finite"):
        solve_case(_write(folder, text, "nan.toml"))


@pytest.mark.parametrize("table, match", [
    ("[loads.box]\nbody_force_n_m3 = 1.0\n", r"^loads\.box\.body_force_n_m3=1\.0 is not "
     r"allowed: must be a list of 3 numbers or expressions"),
    ("[loads.box]\nbody_force_n_m3 = [1.0, 0.0]\n", r"^loads\.box\.body_force_n_m3=\[1\.0, "
     r"0\.0\] is not allowed: must be a list of 3"),
    ("[loads.box]\nbody_force_n_m3 = [true, 0.0, 0.0]\n", r"^loads\.box\.body_force_n_m3\[0\]"
     r"=True is not allowed"),
    ("[loads.x1]\nbody_force_n_m3 = [1.0, 0.0, 0.0]\n", r"^loads\.x1\.body_force_n_m3: a body "
     r"force acts on a volume group of the structure; 'x1' has no \[materials\.x1\]"),
    ("[loads.end]\npoint_force_n = [1.0, 0.0, 0.0]\n", r"^loads\.end\.position: required key "
     r"is missing"),
    ("[loads.end]\npoint_force_n = [1.0, 0.0]\nposition = [1.0, 0.05, 0.05]\n",
     r"^loads\.end\.point_force_n=\[1\.0, 0\.0\] is not allowed: must be a list of 3 numbers$"),
    ('[loads.end]\npoint_force_n = ["x", 0.0, 0.0]\nposition = [1.0, 0.05, 0.05]\n',
     r"^loads\.end\.point_force_n\[0\]='x' is not allowed: must be a finite"),
    ("[loads.end]\npoint_force_n = [1.0, 0.0, 0.0]\nposition = [1.0, 0.05]\n",
     r"^loads\.end\.position=\[1\.0, 0\.05\] is not allowed: must be a list of 3 numbers"),
    ("[loads.x1]\nforce_n = [1.0, 0.0, 0.0]\ncentre = [0.0, 0.0, 0.0]\n",
     r"^loads\.x1\.centre: not allowed with force_n$"),
    ('[loads.x1]\nforce_n = ["1.0", 0.0, 0.0]\n', r"^loads\.x1\.force_n\[0\]='1\.0' is not "
     r"allowed: must be a finite"),
    ('[loads.x1]\ntraction_pa = ["x", 0.0, 0.0]\ncentre = [1.0, 0.0, 0.0]\n',
     r"^loads\.x1\.centre: not allowed here: it is the centre of r, theta and phi, and "
     r"loads\.x1\.traction_pa uses none of them"),
    ("[loads.x1]\ntraction_pa = [0.0, 0.0, 0.0]\nposition = [1.0, 0.0, 0.0]\n",
     r"^loads\.x1\.position: not allowed with traction_pa; traction_pa allows \['centre'\]"),
    ("[loads.x1]\ntraction_pa = [0.0, 0.0, 0.0]\ncenter = [1.0, 0.0, 0.0]\n",
     r"^loads\.x1\.center: unknown key \(did you mean 'centre'\?\)"),
])
def test_bad_load_tables_are_refused_naming_the_key(folder, table, match):
    """Wrong shapes, a body force off the structure, a point force without its position,
    options of another type and misspelt keys: refused by load_case, naming the key."""
    with pytest.raises(CaseError, match=match):
        load_case(_write(folder, BAR + table, "bad_load.toml"))
