"""Case files (``vibroacoustic solve CASE.toml``): closed-form checks and bad input.

All cases run on the mesh of ``examples/make_shell_mesh.py``: a sphere of radius
a = 0.1 m with an aluminium wall 0.01 m thick (volume ``shell``), water to R = 0.2 m
(``fluid_inner`` inside the control sphere r = 0.15 m, ``fluid`` outside it), then a PML
0.1 m thick in 6 layers. Leaving the shell out of the model makes the same mesh a rigid
sphere for the pulsating-sphere cases. Exact solutions: :mod:`exact.spheres` (Morse &
Ingard 7.2 and Junger & Feit ch. 6 for the radiating sphere; Graff 8.4 with the fluid's
radiation impedance for the shell).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from exact.spheres import elastic_shell_response, pulsating_sphere_impedance, radiating_sphere_power
from meshes import example_shell_mesh
from vibroacoustic.case import CaseError, load_case, solve_case
from vibroacoustic.cli import main
from vibroacoustic.materials import ALUMINIUM, WATER
from vibroacoustic.results import read_panel_csv

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
A, H = 0.1, 0.01  # shell outer radius and wall, m (examples/make_shell_mesh.py)


def _shell_exact(frequency_hz, fluid_density=WATER.density):
    """Exact (u_r(a), p(a)) of the shell under 1 Pa internal pressure."""
    return elastic_shell_response(
        inner_radius=A - H, outer_radius=A, omega=2 * np.pi * frequency_hz,
        internal_pressure=1.0, solid_density=ALUMINIUM.density,
        youngs_modulus=ALUMINIUM.youngs_modulus, poisson_ratio=ALUMINIUM.poisson_ratio,
        fluid_density=fluid_density, sound_speed=WATER.sound_speed)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder with the example's mesh (built by the example's own script)."""
    out = tmp_path_factory.mktemp("case")
    example_shell_mesh(out / "shell.msh")
    return out


def _write(folder: Path, text: str, name: str = "case.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


# --- the shipped example, through the command line ---------------------------------

def test_example_through_cli_matches_the_exact_shell(folder, tmp_path):
    """``vibroacoustic solve examples/shell_in_water.toml --out DIR`` on the example mesh.

    Exact: W = 1/2 Re(z0) |omega u_a|^2 4 pi a^2 with u_a the exact breathing displacement.
    Wet-surface power measured -0.0018 / -0.0023 / -0.0026 dB at 100 / 1000 / 2000 Hz,
    tolerance 0.05 dB; the control sphere (P2 gradient) -0.069 .. -0.056 dB, tolerance
    0.1 dB; mean |a| on the wet surface against omega^2 |u_a|: 8e-5, tolerance 1e-3; the
    hydrophone at r = 0.18 m against |p(a)| a / r: 6e-4, tolerance 5e-3."""
    case = shutil.copy(EXAMPLES / "shell_in_water.toml", folder / "shell_in_water.toml")
    out = tmp_path / "out"
    assert main(["-q", "solve", str(case), "--out", str(out)]) == 0
    freq, columns = read_panel_csv(out / "results.csv")
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["freq_hz", "sound_power_w", "lw_db"]
    assert {"wet_surface_accel_ms2", "wet_surface_accel_db", "control_surface_power_w",
            "hydrophone_pressure_pa", "hydrophone_spl_db"} <= set(header)
    np.testing.assert_array_equal(freq, [100.0, 1000.0, 2000.0])
    for i, f in enumerate(freq):
        omega = 2 * np.pi * f
        u_a, p_a = _shell_exact(f)
        z0 = pulsating_sphere_impedance(radius=A, omega=omega, density=WATER.density,
                                        sound_speed=WATER.sound_speed)
        exact = 0.5 * z0.real * abs(omega * u_a) ** 2 * 4 * np.pi * A ** 2
        assert abs(10 * np.log10(columns["sound_power_w"][i] / exact)) < 0.05
        assert columns["lw_db"][i] == pytest.approx(10 * np.log10(columns["sound_power_w"][i]
                                                                  / 1e-12), abs=1e-6)
        assert abs(10 * np.log10(columns["control_surface_power_w"][i] / exact)) < 0.1
        accel = omega ** 2 * abs(u_a)
        assert columns["wet_surface_accel_ms2"][i] / accel == pytest.approx(1.0, abs=1e-3)
        assert columns["wet_surface_accel_db"][i] == pytest.approx(
            20 * np.log10(columns["wet_surface_accel_ms2"][i] / 1e-6), abs=1e-6)
        assert columns["hydrophone_pressure_pa"][i] / (abs(p_a) * A / 0.18) == pytest.approx(
            1.0, abs=5e-3)
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["case"]["name"] == "shell_in_water"
    # what the tetrahedra hold: the curved mesh's shell against 4/3 pi (a^3 - (a-h)^3),
    # measured -1.5e-4; its centre of mass at the origin to 4e-7 m
    shell = meta["structure"]["parts"]["shell"]
    assert shell["volume_m3"] == pytest.approx(4 / 3 * np.pi * (A ** 3 - (A - H) ** 3), rel=1e-3)
    assert shell["mass_kg"] == pytest.approx(shell["volume_m3"] * ALUMINIUM.density, rel=1e-12)
    np.testing.assert_allclose(meta["structure"]["centre_of_mass_m"], 0.0, atol=1e-5)
    assert meta["case"]["input"]["medium"]["kind"] == "water"
    assert meta["mesh"]["n_elements"] > 0 and meta["mesh"]["cell_type"] == "MeshTet2"
    assert meta["dofs"]["unknowns"] == meta["dofs"]["structure"] + meta["dofs"]["fluid"]
    assert meta["solver"]["n_frequencies"] == 3 and meta["solver"]["backend"]
    # results.nc: the same columns on a freq_hz coordinate, with units (the CSV keeps 10
    # significant digits, the dataset all of them: rtol 1e-9)
    import xarray as xr

    with xr.open_dataset(out / "results.nc", engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["freq_hz"].values, freq)
        for name, values in columns.items():
            np.testing.assert_allclose(ds[name].values, values, rtol=1e-9)
        assert ds["sound_power_w"].attrs["units"] == "W"
        assert ds["lw_db"].attrs["reference"] == "1e-12 W"
        assert json.loads(ds.attrs["metadata_json"])["case"]["name"] == "shell_in_water"
    assert meta["model"]["kind"] == "coupled" and meta["wall_time_s"] > 0
    assert meta["versions"]["numpy"] == np.__version__
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries


# --- pulsating rigid sphere (fluid only) ----------------------------------------------

PULSATING = """
[mesh]
file = "shell.msh"
[frequencies]
values_hz = [300.0, 2000.0]
[medium]
kind = "water"
[fluid]
volumes = ["fluid_inner", "fluid"]
[pml]
volumes = ["pml"]
outer_surface = "pml_outer"
sublayers = 6
[loads.wet_surface]
normal_velocity_ms = 1.0
"""


def test_pulsating_sphere_with_pml(folder):
    """Rigid sphere (the shell volume left out) pulsating with U = 1 m/s; PML radius and
    thickness measured from the mesh. W = 1/2 rho c (ka)^2/(1+(ka)^2) |U|^2 4 pi a^2
    (Morse & Ingard 7.2): measured -0.0014 / -0.0019 dB at 300 / 2000 Hz (as in
    test_acoustics_sphere); tolerance 0.05 dB."""
    result = solve_case(_write(folder, PULSATING, "pulsating.toml"))
    assert list(result.columns) == ["sound_power_w", "lw_db"]
    for f, w in zip(result.freq_hz, result["sound_power_w"]):
        exact = radiating_sphere_power(n=0, radius=A, omega=2 * np.pi * f,
                                       density=WATER.density, sound_speed=WATER.sound_speed)
        assert abs(10 * np.log10(w / exact)) < 0.05
    assert result.metadata["model"]["pml"]["inner_radius_m"] == pytest.approx(0.2, rel=1e-9)
    assert result.metadata["model"]["pml"]["thickness_m"] == pytest.approx(0.1, rel=1e-9)
    assert result.metadata["model"]["kind"] == "fluid"


def test_pulsating_sphere_with_absorbing_boundary_and_resolution_warning(folder):
    """The PML volume left out: a first-order Bayliss-Turkel condition on r = 0.2 m, which
    is exact for a monopole (measured 0.001 dB in test_acoustics_sphere); tolerance 0.05 dB.
    With 50 elements per wavelength demanded the resolution warning names the number, the
    frequency and the medium."""
    text = PULSATING.replace('[pml]\nvolumes = ["pml"]\nouter_surface = "pml_outer"\n'
                             'sublayers = 6\n',
                             '[absorbing_boundary]\nsurface = "fluid_pml_interface"\n'
                             'order = 1\n[solver]\nmin_elements_per_wavelength = 50.0\n')
    case = dataclasses.replace(load_case(_write(folder, text, "abc.toml")),
                               frequencies_hz=(2000.0,))
    with pytest.warns(UserWarning, match=r"only (\d+\.\d+) P2 elements per wavelength at "
                      r"2000 Hz in water") as record:
        result = solve_case(case)
    number = result.metadata["resolution"]["elements_per_wavelength_at_max_frequency"]
    assert f"{number:.2f}" in str(record[0].message)
    exact = radiating_sphere_power(n=0, radius=A, omega=2 * np.pi * 2000.0,
                                   density=WATER.density, sound_speed=WATER.sound_speed)
    assert abs(10 * np.log10(result["sound_power_w"][0] / exact)) < 0.05


# --- in vacuo -------------------------------------------------------------------------

IN_VACUO = """
[mesh]
file = "shell.msh"
[frequencies]
values_hz = [500.0, 2000.0]
[medium]
kind = "vacuum"
[materials.shell]
density = 2780.0
youngs_modulus = 7.2e10
poisson_ratio = 0.3
[loads.shell_inner]
pressure_pa = 1.0
[outputs]
responses = ["wet_surface"]
"""


def test_shell_in_vacuo_under_internal_pressure(folder):
    """Structure only (the fluid volumes void): mean |a| on the outer surface against
    omega^2 |u_r(a)| of the exact elastodynamic shell with no fluid (fluid density 1e-12).
    Measured 1e-4 (as with water, test_coupling_shell); tolerance 1e-3. No power column."""
    result = solve_case(_write(folder, IN_VACUO, "vacuo.toml"))
    assert list(result.columns) == ["wet_surface_accel_ms2", "wet_surface_accel_db"]
    for f, a in zip(result.freq_hz, result["wet_surface_accel_ms2"]):
        u_a, _ = _shell_exact(f, fluid_density=1e-12)
        assert a / ((2 * np.pi * f) ** 2 * abs(u_a)) == pytest.approx(1.0, abs=1e-3)
    assert result.metadata["dofs"]["fluid"] == 0
    assert result.metadata["model"]["kind"] == "in_vacuo"


def test_viscoelastic_material_in_a_case_file(folder):
    """``viscoelastic = {...}`` on the shell: the in-vacuo shell against the exact
    elastodynamic shell with E*(omega) = E g(omega) at each frequency (measured 7.7e-5, as
    without the model; tolerance 1e-3 as there). The model changes |a| by far more (the
    static-E exact is > 10 % off), and the metadata records its parameters; ``"default"``
    is RUBBER_VISCOELASTIC, the preset ``damped_rubber`` carries it and ``"none"`` removes it."""
    from vibroacoustic.materials import DAMPED_RUBBER, RUBBER_VISCOELASTIC, FractionalZener

    model = FractionalZener(3.0, 1e-4, 0.5)
    text = IN_VACUO.replace("poisson_ratio = 0.3\n", "poisson_ratio = 0.3\nviscoelastic = "
                            "{high_frequency_ratio = 3.0, relaxation_time_s = 1e-4, "
                            "order = 0.5}\n")
    result = solve_case(_write(folder, text, "viscoelastic.toml"))
    for f, a in zip(result.freq_hz, result["wet_surface_accel_ms2"]):
        omega = 2 * np.pi * f
        e_star = ALUMINIUM.youngs_modulus * complex(model.factor(omega))
        u_a, _ = elastic_shell_response(
            inner_radius=A - H, outer_radius=A, omega=omega, internal_pressure=1.0,
            solid_density=ALUMINIUM.density, youngs_modulus=e_star,
            poisson_ratio=ALUMINIUM.poisson_ratio, fluid_density=1e-12,
            sound_speed=WATER.sound_speed)
        assert a / (omega ** 2 * abs(u_a)) == pytest.approx(1.0, abs=1e-3)
        u_static, _ = _shell_exact(f, fluid_density=1e-12)
        assert abs(u_static) > 1.1 * abs(u_a)
    recorded = result.metadata["model"]["materials"]["shell"]["viscoelastic"]
    assert recorded == dataclasses.asdict(model)
    assert "g_fz(b=3, tau=0.0001 s, alpha=0.5)" in result.metadata["model"]["affine_terms"]
    json.dumps(result.metadata)  # the metadata stays JSON
    shell = "[materials.shell]\n"
    cases = {'preset = "rubber"\nviscoelastic = "default"\n': RUBBER_VISCOELASTIC,
             'preset = "damped_rubber"\n': DAMPED_RUBBER.viscoelastic,
             'preset = "damped_rubber"\nviscoelastic = "none"\n': None,
             'shore_a = 60\nviscoelastic = "default"\n': RUBBER_VISCOELASTIC}
    for table, expected in cases.items():
        body = IN_VACUO.replace("density = 2780.0\nyoungs_modulus = 7.2e10\n"
                                "poisson_ratio = 0.3\n", table)
        assert shell + table in body
        case = load_case(_write(folder, body, "rubber.toml"))
        assert case.materials[0].material.viscoelastic == expected, table
    for value, match in (('"soft"', r"viscoelastic='soft' is not allowed: must be one of "
                          r"\['default', 'none'\]"),
                         ("1.0", r"viscoelastic=1\.0 is not allowed: must be \"default\""),
                         ("{high_frequency_ratio = 0.5, relaxation_time_s = 1e-4, order = 0.5}",
                          r"viscoelastic\.high_frequency_ratio=0\.5 is not allowed: must be a "
                          r"finite number > 1"),
                         ("{high_frequency_ratio = 2.0, relaxation_time = 1e-4, order = 0.5}",
                          r"viscoelastic\.relaxation_time: unknown key"),
                         ("{high_frequency_ratio = 2.0, order = 0.5}",
                          r"viscoelastic\.relaxation_time_s: required key is missing")):
        body = IN_VACUO.replace("poisson_ratio = 0.3\n", f"poisson_ratio = 0.3\n"
                                f"viscoelastic = {value}\n")
        with pytest.raises(CaseError, match=r"^materials\.shell\." + match):
            load_case(_write(folder, body, "bad_viscoelastic.toml"))


def test_free_shell_under_a_force_moves_as_a_rigid_body(folder):
    """A 1 N force along z spread over the outer surface at 10 Hz, far below the shell's
    first elastic mode (kHz): the free body accelerates at F / m, m = rho 4/3 pi (a^3 - b^3)
    (Newton; measured 4e-4, the curved P2 volume); tolerance 5e-3. A fixed surface does
    not move at all."""
    text = (IN_VACUO.replace("values_hz = [500.0, 2000.0]", "values_hz = [10.0]")
            .replace("[loads.shell_inner]\npressure_pa = 1.0",
                     "[loads.wet_surface]\nforce_n = [0.0, 0.0, 1.0]"))
    result = solve_case(_write(folder, text, "force.toml"))
    mass = ALUMINIUM.density * 4 / 3 * np.pi * (A ** 3 - (A - H) ** 3)
    assert result["wet_surface_accel_ms2"][0] * mass == pytest.approx(1.0, abs=5e-3)
    fixed = text.replace('responses = ["wet_surface"]',
                         'responses = ["wet_surface", "shell_inner"]') \
        + '[constraints]\nfixed = ["shell_inner"]\n'
    held = solve_case(_write(folder, fixed, "fixed.toml"))
    assert held["shell_inner_accel_ms2"][0] < 1e-12 * held["wet_surface_accel_ms2"][0]
    assert held.metadata["dofs"]["fixed"] > 0


def test_free_shell_under_a_uniform_traction_moves_as_a_rigid_body(folder):
    """``traction_pa = [0, 0, t]`` on the outer sphere at 10 Hz: the total force is
    F = t 4 pi a^2 and the free body accelerates at F / m (Newton; measured 5e-5, the
    curved P2 area and volume); tolerance 5e-3 as for the force. A scalar is refused."""
    t = 2.0
    text = (IN_VACUO.replace("values_hz = [500.0, 2000.0]", "values_hz = [10.0]")
            .replace("[loads.shell_inner]\npressure_pa = 1.0",
                     f"[loads.wet_surface]\ntraction_pa = [0.0, 0.0, {t}]"))
    result = solve_case(_write(folder, text, "traction.toml"))
    mass = ALUMINIUM.density * 4 / 3 * np.pi * (A ** 3 - (A - H) ** 3)
    force = t * 4 * np.pi * A ** 2
    assert result["wet_surface_accel_ms2"][0] * mass / force == pytest.approx(1.0, abs=5e-3)
    with pytest.raises(CaseError, match=r"^loads\.wet_surface\.traction_pa=2\.0 is not allowed: "
                       r"must be a list of 3 numbers"):
        load_case(_write(folder, text.replace(f"[0.0, 0.0, {t}]", f"{t}"), "bad.toml"))


def test_every_load_type_of_the_registry_is_documented():
    """docs/case_files.md lists each key of the load registry in its [loads] table."""
    from vibroacoustic.case import LOAD_TYPES

    docs = (EXAMPLES.parent / "docs" / "case_files.md").read_text()
    for key in LOAD_TYPES:
        assert f"| `{key}` " in docs, key


# --- bad input ------------------------------------------------------------------------

BASE = (EXAMPLES / "shell_in_water.toml").read_text()


@pytest.mark.parametrize("old, new, match", [
    ("[solver]", "[solvers]", r"^solvers: unknown key \(did you mean 'solver'\?\)"),
    ("thickness = 0.1 ", "thiknes = 0.1 ", r"^pml\.thiknes: unknown key \(did you mean "
     r"'thickness'\?\)"),
    ("loss_factor = 0.0", "loss_factr = 0.0", r"^materials\.shell\.loss_factr: unknown key"),
    ("thickness = 0.1 ", "thickness = 0.0 ", r"^pml\.thickness=0\.0 is not allowed: must be "
     r"a finite number > 0"),
    ("loss_factor = 0.0", "density = -1.0", r"^materials\.shell\.density=-1\.0 is not "
     r"allowed: must be a finite number > 0"),
    ("loss_factor = 0.0", "poisson_ratio = 0.5", r"^materials\.shell\.poisson_ratio=0\.5 is "
     r"not allowed"),
    ("loss_factor = 0.0", 'density = "heavy"', r"^materials\.shell\.density='heavy' is not "
     r"allowed"),
    ("values_hz = [100.0, 1000.0, 2000.0]", "values_hz = [100.0, -5.0]",
     r"^frequencies\.values_hz\[1\]=-5\.0 is not allowed"),
    ("values_hz = [100.0, 1000.0, 2000.0]", "start_hz = 100.0\nstop_hz = 10.0\ncount = 3",
     r"^frequencies\.stop_hz=10\.0 is not allowed"),
    ("values_hz = [100.0, 1000.0, 2000.0]",
     "start_hz = 100.0\nstop_hz = 200.0\ncount = 1000000000000",
     r"^frequencies\.count=1000000000000 is not allowed: must be an integer <= 100000"),
    ("[frequencies]\nvalues_hz = [100.0, 1000.0, 2000.0]", "",
     r"^frequencies: required section \[frequencies\] is missing"),
    ('kind = "water" ', 'kind = "oil" ', r"^medium\.kind='oil' is not allowed: must be one "
     r"of \['air', 'custom', 'vacuum', 'water'\]"),
    ('kind = "water" ', 'kind = "vacuum" ', r"^fluid: not allowed with medium\.kind = "
     r"'vacuum'"),
    ('wet_surface = "wet_surface" ', "", r"^fluid\.wet_surface: required key is missing"),
    ("[materials.shell]", "[materials.wing]", r"^materials\.wing: volume group 'wing' is not "
     r"in the mesh .*; its volume groups are \['fluid', 'fluid_inner', 'pml', 'shell'\]"),
    ("[loads.shell_inner]", "[loads.shell_innr]", r"^loads\.shell_innr: surface group "
     r"'shell_innr' is not in the mesh .* \(did you mean 'shell_inner'\?\)"),
    ('volumes = ["pml"]', 'volumes = ["pml_outer"]', r"^pml\.volumes\[0\]: 'pml_outer' is a "
     r"surface group of the mesh, a volume group is needed"),
    ('volumes = ["fluid_inner", "fluid"]', 'volumes = ["fluid_inner", "shell"]',
     r"^fluid\.volumes: volume group 'shell' is also in materials\.shell"),
    ("pressure_pa = 1.0 ", "pressure_pa = 1.0\nforce_n = [0.0, 0.0, 1.0] ",
     r"^loads\.shell_inner: give exactly one of"),
    ('control_inside = ["shell", "fluid_inner"]', "", r"^outputs\.control_inside: required"),
    ('file = "shell.msh" ', 'file = "missing.msh" ', r"^mesh\.file: '.*missing\.msh' does "
     r"not exist"),
])
def test_bad_case_files_are_refused_naming_the_key(folder, old, new, match):
    """Each mistake raises CaseError whose message starts with the key path."""
    assert old in BASE, old
    path = _write(folder, BASE.replace(old, new, 1), "bad.toml")
    with pytest.raises(CaseError, match=match):
        load_case(path)


def test_a_case_changed_in_python_is_checked_again(folder):
    """Frequencies set on a Case in Python, past the file's checks: refused by name before
    anything is built."""
    case = load_case(_write(folder, BASE, "good.toml"))
    for bad, text in (((-5.0,), r"frequencies_hz\[0\]=-5\.0"),
                      ((100.0, float("nan")), r"frequencies_hz\[1\]=nan")):
        with pytest.raises(ValueError, match=text + " is not allowed"):
            solve_case(dataclasses.replace(case, frequencies_hz=bad))


def test_normal_velocity_on_the_wet_surface_of_a_structure_is_refused(folder):
    text = BASE.replace("[loads.shell_inner]", "[loads.wet_surface]").replace(
        "pressure_pa = 1.0 ", "normal_velocity_ms = 1.0 ")
    with pytest.raises(CaseError, match=r"^loads\.wet_surface\.normal_velocity_ms: not "
                       r"allowed on fluid\.wet_surface"):
        load_case(_write(folder, text, "bad.toml"))


@pytest.mark.parametrize("old, new, match", [
    ("thickness = 0.1 ", "thickness = 0.05 ", r"^pml\.thickness=0\.05 does not match the mesh: "
     r"the PML volumes \['pml'\] span r = 0\.2 \.\. 0\.3 m"),
    ("inner_radius = 0.2 ", "inner_radius = 0.25 ", r"^pml\.inner_radius=0\.25 does not match "
     r"the mesh"),
    ('wet_surface = "wet_surface" ', 'wet_surface = "control_surface" ',
     r"^fluid\.wet_surface='control_surface': \d+ of the \d+ facets between the structure and "
     r"the fluid are not in it"),
    ("[loads.shell_inner]", "[loads.control_surface]",
     r"^loads\.control_surface: \d+ of the \d+ facets of surface 'control_surface' touch no "
     r"structural element"),
    ('control_inside = ["shell", "fluid_inner"]', 'control_inside = ["shell"]',
     r"^outputs\.control_surface: .*'control_surface'.* do not separate"),
    ("hydrophone = [0.0, 0.0, 0.18]", "hydrophone = [0.0, 0.0, 5.0]",
     r"^outputs\.points\.hydrophone = \[0\.0, 0\.0, 5\.0\] is not allowed: the point lies "
     r"outside the fluid mesh"),
    ("hydrophone = [0.0, 0.0, 0.18]", "hydrophone = [0.0, 0.25, 0.0]",
     r"^outputs\.points\.hydrophone = \[0\.0, 0\.25, 0\.0\] is not allowed: the point "
     r"lies in the PML"),
])
def test_case_that_does_not_fit_its_mesh_is_refused_before_assembly(folder, old, new, match):
    """Checks that need the mesh itself (radii, facets), made before anything is assembled
    (the field points: once the fluid is, before the sweep)."""
    assert old in BASE, old
    with pytest.raises(CaseError, match=match):
        solve_case(_write(folder, BASE.replace(old, new, 1), "bad.toml"))


def test_a_mesh_too_large_for_the_machine_is_refused_before_assembly(folder, monkeypatch):
    """The example mesh (19 260 unknowns, 0.28 GiB by the fill model) on a machine
    pretending to have 0.1 GiB of memory and no disk: refused by the mesh file's name, with
    its counts, before anything is assembled."""
    import vibroacoustic.case.build as build
    import vibroacoustic.solve.memory as memory

    def no_assembly(*args, **kwargs):
        raise AssertionError("the case was assembled")

    monkeypatch.setattr(memory, "available_memory_bytes", lambda: 2 ** 30 // 10)
    monkeypatch.setattr(memory, "out_of_core_free_bytes", lambda: 0)
    monkeypatch.setattr(build, "_assemble", no_assembly)
    with pytest.raises(CaseError, match=r"^mesh\.file='.*shell\.msh' is not allowed: its \d+ "
                       r"unknowns \(\d+ structural, \d+ fluid\) need about [\d.]+ GiB to "
                       r"factorise, more than the 0\.1 GiB"):
        solve_case(_write(folder, BASE, "big.toml"))


def test_fluid_that_does_not_enclose_the_structure_is_refused(folder):
    """The outer layer made solid, the water inside it: the structure is the outer boundary
    of the model, the fluid encloses nothing."""
    text = """
[mesh]
file = "shell.msh"
[frequencies]
values_hz = [100.0]
[medium]
kind = "water"
[materials.pml]
preset = "aluminium"
[fluid]
volumes = ["fluid_inner", "fluid"]
wet_surface = "fluid_pml_interface"
[loads.pml_outer]
force_n = [0.0, 0.0, 1.0]
"""
    with pytest.raises(CaseError, match=r"^fluid\.volumes=\['fluid_inner', 'fluid'\]: the fluid "
                       r"domain does not enclose the structure: \d+ of the \d+ facets of the "
                       r"outer boundary"):
        solve_case(_write(folder, text, "outside.toml"))


def test_cli_reports_a_bad_case_with_its_key_and_exit_status_2(folder, tmp_path, capsys):
    path = _write(folder, BASE.replace("thickness = 0.1 ", "thickness = 0 ", 1), "bad.toml")
    assert main(["solve", str(path), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "pml.thickness=0 is not allowed" in err and "bad.toml" in err
    assert not (tmp_path / "x").exists()
