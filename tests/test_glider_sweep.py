"""The glider sweep core (:mod:`vibroacoustic.models.glider`) on the coarse mesh.

One :class:`GliderSweep` per medium is built once (module fixtures) and run at a few
frequencies: in vacuo at 10, 500 and 1000 Hz (9 solves of 26.5 k unknowns) and 10 Hz
(``none``, with a field snapshot), in water at 50 Hz (``none`` only, with a snapshot) and
500 Hz (4 solves of 44.4 k unknowns: 26.5 k structure, 17.9 k fluid, since the coarse
preset's fluid elements were capped at 0.14 m). The numbers below are those of the meshes
gmsh builds with one thread (cache format 2, reproducible): 26 547 unknowns in vacuo,
44 414 in water. Measured on the 2-core machine (2026-12-12, MUMPS, machine otherwise
idle): about 1.4 s per solve in vacuo, 2.5-2.9 s in water, 5 s and 9 s to set the sweeps
up. The paper's claims over the whole band are
in tests/test_glider_claims.py, regression values in tests/test_glider_regression.py.

What is checked, and against what:

* a free body pushed by ``F`` below its first elastic resonance moves rigidly, so the
  wing accelerates at ``F / m`` with ``m = t^T M t`` (``t`` the rigid translation along
  ``x``, ``M`` the configuration's assembled mass): closed form; on that rigid
  translation the wing's RMS (the default ``accel``) is ``|a|`` itself (the other drives'
  rigid motions are checked in tests/test_glider_drives.py);
* insertion loss of a configuration against itself is 0;
* water adds mass at low frequency (``0 < m_added <`` the displaced water mass);
* the radiated power is positive and finite where the coarse mesh resolves the field;
* the paper's "isolation acts at high frequency" and "two stage beats single stage" at
  1000 Hz, as the default (neutrally buoyant, damped) model gives them (see the
  docstrings of those tests);
* the metadata reports the section's mass against the water it displaces;
* VTU snapshots hold the field the sweep solved (rigid motion at 10 Hz: closed form);
* bad input, including more frequencies than memory allows, is refused by name.
"""

from __future__ import annotations

import math

import meshio
import numpy as np
import pytest
import skfem

import vibroacoustic.models.glider as glider_sweep
from vibroacoustic.models.glider import CONFIGURATIONS, GliderSweep
from vibroacoustic.materials import WATER

#: One worker runs this module's tests: its module fixtures are built once, not once
#: per worker.
pytestmark = pytest.mark.xdist_group("glider_sweep")

VACUUM_HZ = (10.0, 500.0, 1000.0)


def _forbid_assembly(*args, **kwargs):
    raise AssertionError("finite-element assembly inside the frequency loop")


@pytest.fixture(scope="module")
def vacuum():
    sweep = GliderSweep(medium="vacuum")
    # The frequency loop must only evaluate, factorise and solve: any form assembly fails.
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(skfem.BilinearForm, "assemble", _forbid_assembly)
        mp.setattr(skfem.LinearForm, "assemble", _forbid_assembly)
        result = sweep.run(VACUUM_HZ, progress=False)
    return sweep, result


@pytest.fixture(scope="module")
def water(tmp_path_factory):
    sweep = GliderSweep(medium="water")
    fields = tmp_path_factory.mktemp("water_fields")
    low = sweep.run([50.0], progress=False, configurations=("none",), snapshots_hz=[40.0],
                    snapshot_dir=fields)
    return sweep, low, sweep.run([500.0], progress=False)


def _index(result, f):
    return int(np.flatnonzero(result.freq_hz == f)[0])


def _rigid_mass(sweep, configuration):
    t = sweep.structure.rigid_body_modes()[:, 0]
    return float(t @ (sweep.structure.mass(sweep.materials[configuration]) @ t))


# --- in vacuo --------------------------------------------------------------------------

@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_free_body_moves_rigidly_at_low_frequency(vacuum, configuration):
    """At 10 Hz the wing accelerates at F / m along x (free rigid body, closed form).

    ``m`` is the configuration's assembled mass of the neutrally buoyant section (29.57 kg
    with aluminium rings, 29.30 and 28.83 kg with one and two rubber rings; the CAD
    masses are 30.47, 30.20 and 29.73 kg, the coarse mesh's polygonal hull holds 3 % less).
    Tolerance: the quasi-static correction of the lowest elastic mode that the force
    excites, ``~(f / f_1)^2``: with both rings aluminium ``f_1`` is far above 10 Hz
    (measured 1.8e-4: 0.5 % allowed); with rubber rings the light modules bounce on the
    rings near 200 Hz, ``(10/200)^2 = 0.25 %`` (measured 0.16 % single, 0.42 % two stage):
    1 % allowed. Damping makes that correction complex: ``Im a / Re a`` is at most the
    loss factor times it, ``tan delta(10 Hz) = 0.093`` of the rubber (measured 1.3e-4 and
    3.6e-4; 1e-3 allowed) and, without rubber, the structure's 2e-3 (measured 3.6e-7:
    1e-6 allowed). Transverse mean measured 3e-4 of ``F/m``.
    """
    sweep, result = vacuum
    i = _index(result, 10.0)
    expected = 1.0 / _rigid_mass(sweep, configuration)  # F = 1 N
    tol = 0.005 if configuration == "none" else 0.01
    assert result.drives == ("x", "y", "z")
    assert result.accel_vector[configuration].shape == (len(VACUUM_HZ), 3, 3)
    a = result.accel_vector[configuration][i, 0]  # drive x
    assert a[0].real == pytest.approx(expected, rel=tol)
    assert abs(a[0].imag) < (1e-6 if configuration == "none" else 1e-3) * expected
    # the transverse mean vanishes by symmetry of the wing pair (mesh asymmetry: 1 %)
    assert np.hypot(abs(a[1]), abs(a[2])) < 0.01 * expected
    assert result.accel[configuration][i, 0] == pytest.approx(expected, rel=tol)
    assert result.acceleration(configuration)[i] == result.accel[configuration][i, 0]


def test_insertion_loss_against_itself_is_zero(vacuum):
    _, result = vacuum
    for c in CONFIGURATIONS:
        np.testing.assert_array_equal(result.insertion_loss_db(c, reference=c), 0.0)


def test_isolation_acts_at_high_frequency_in_vacuo(vacuum):
    """What the model gives for "isolation acts above some frequency" (Sec. 4.2), for the
    default glider (neutrally buoyant, damped rubber, RMS over the wing front).

    Measured on the coarse mesh (IL of the wing acceleration against ``none``, drive x):

    ========  =============  ==========
    f (Hz)    single stage   two stage
    ========  =============  ==========
    10        +0.1 dB        +0.3 dB
    500       -3.8 dB        +8.7 dB
    1000      -17.9 dB       -40.0 dB
    ========  =============  ==========

    Below the isolator resonances the rubber rings amplify, above them they isolate. The
    neutrally buoyant modules (4.2 and 8.4 kg instead of 15.1 and 30.2 kg of solid
    aluminium) put those resonances about sqrt(3.5) = 1.9 times higher than in the
    paper's all-aluminium glider (near 100-170 Hz there), so at 500 Hz the two stage still
    amplifies; the crossover over the band is measured in tests/test_glider_claims.py.
    Asserted: the isolation at 1000 Hz, the two stage more than 10 dB below the single
    stage there, and the levels' definition.
    """
    _, result = vacuum
    i500, i1000 = (_index(result, f) for f in (500.0, 1000.0))
    single = result.insertion_loss_db("single_stage")
    two = result.insertion_loss_db("two_stage")
    assert two[i1000] < single[i1000] - 10 < -20
    assert result.acceleration_level_db("none")[i500] == pytest.approx(
        20 * math.log10(result.accel["none"][i500, 0] / 1e-6))
    assert result.acceleration_level_db("none", drive="z")[i500] == pytest.approx(
        20 * math.log10(result.accel["none"][i500, 2] / 1e-6))


def test_metadata_names_the_run(vacuum):
    sweep, result = vacuum
    meta = result.metadata
    assert meta["dofs"]["structure"] == meta["dofs"]["unknowns"] == sweep.n_unknowns
    assert meta["dofs"]["fluid"] == 0
    assert meta["mesh"]["file"] == str(sweep.mesh_file)
    assert meta["solver"]["backend"] in ("mumps", "superlu")
    assert len(meta["solver"]["factor_time_s"]["two_stage"]) == len(VACUUM_HZ)
    assert meta["parameters"]["drives"]["y"]["direction"] == [0.0, 1.0, 0.0]
    assert meta["parameters"]["surface_average"] == "rms"
    buoyancy = meta["parameters"]["buoyancy"]
    assert buoyancy["choice"] == "neutral"
    assert buoyancy["displaced_volume_m3"] == pytest.approx(0.03047, abs=5e-6)
    # CAD mass of the section with aluminium rings = the displaced water (isolation tests)
    assert buoyancy["mass_kg"]["none"] == pytest.approx(buoyancy["displaced_water_mass_kg"],
                                                        rel=1e-4)
    assert buoyancy["mesh_mass_kg"]["none"] == pytest.approx(_rigid_mass(sweep, "none"))
    # the per-element rules, with the rubber rings: on the coarse mesh the frame's 8 cm
    # elements govern (bending, measured 771 Hz); ring 2's shear, with the damped rubber's
    # modulus at the frequency, reaches 920 Hz (672 Hz with the static modulus)
    resolution = meta["mesh_resolution"]
    assert resolution["governing_rule"] == "bending:frame"
    assert resolution["resolved_frequency_hz"] == min(resolution["rules_hz"].values())
    assert meta["valid_up_to_hz"] == resolution["resolved_frequency_hz"]
    assert meta["resolved_frequency_hz"] is None  # no fluid
    assert meta["wall_time_s"]["run"] > 0
    assert not result.power
    with pytest.raises(ValueError, match="no sound power"):
        result.sound_power_level_db("none")


# --- in water --------------------------------------------------------------------------

def test_configurations_share_the_fluid_terms(water):
    """The three configurations' operators differ in the rings' terms only: every fluid
    term (the PML's sigma-weighted ones, here all but ``1`` and ``-omega^2``, which also
    hold the structure) is one restricted matrix shared by all three, not three copies."""
    sweep = water[0]
    # The acoustic model's own terms were released after the set-up, and the sweeps (two
    # runs, outgoing-wave power, snapshots) did not need them again.
    assert sweep.acoustic._terms is None
    ops = [sweep.operators[c] for c in CONFIGURATIONS]
    fluid = [c for c, _ in sweep.acoustic.terms if c.name not in ("1", "-omega^2")]
    assert fluid
    for coef in fluid:
        first = ops[0].matrices[ops[0].coefficients.index(coef)]
        for op in ops[1:]:
            other = op.matrices[op.coefficients.index(coef)]
            assert np.shares_memory(first.data, other.data), coef.name
    # The isolated configurations also share the union of their patterns and the fluid
    # terms' positions in it (these took two thirds of the terms' memory when each
    # configuration had its own). The unisolated glider's union has 39 entries fewer (its
    # rings are aluminium, glued otherwise): it keeps its own.
    single, two = ops[1], ops[2]
    assert two._pattern is single._pattern and ops[0]._pattern is not single._pattern
    for coef in fluid:
        i, j = single.coefficients.index(coef), two.coefficients.index(coef)
        assert single._positions[i] is not None, coef.name
        assert two._positions[j] is single._positions[i], coef.name


def test_water_adds_mass_at_low_frequency(vacuum, water):
    """At 50 Hz the unisolated glider in water accelerates less than in vacuo: the water
    it drags adds ``m_a = F/a_water - F/a_vacuum`` (in vacuo the 10 Hz value, which is the
    rigid ``F/m``; at 50 Hz in vacuo it differs by 0.5 %). Bound: ``0 < m_a < rho V``, ``V`` the
    volume the hull displaces (axial added mass of a slender body is a small fraction of
    it: 0.5 for a sphere, less for a body 5 times longer than wide). Measured 4.6 kg
    against ``rho V = 38`` kg."""
    _, vac = vacuum
    sweep, wat, _ = water
    a_vac = vac.accel_vector["none"][_index(vac, 10.0), 0, 0]  # rigid: F/m to 2e-4
    a_wat = wat.accel_vector["none"][0, 0, 0]
    added = 1.0 / abs(a_wat) - 1.0 / abs(a_vac)
    g = sweep.glider
    x0, x1 = g.hull_extent
    displaced = WATER.density * math.pi * g.hull_radius ** 2 * (x1 - x0)
    assert 0.0 < added < 0.5 * displaced


def test_radiated_power_positive_where_resolved(water):
    """At 500 Hz the power through the wet surface is positive and finite for every
    configuration and drive, and the isolation cuts it (measured, drive x: single stage
    -4.1 dB, two stage -7.1 dB in power against none; -4.1 and -12.5 dB in wing
    acceleration)."""
    _, _, result = water
    i = _index(result, 500.0)
    for c in CONFIGURATIONS:
        assert np.all(np.isfinite(result.power[c][i]) & (result.power[c][i] > 0))
        w = result.sound_power_w(c)[i]
        assert math.isfinite(w) and w > 0
        assert math.isfinite(result.sound_power_level_db(c)[i])
    assert result.power_insertion_loss_db("two_stage")[i] < \
        result.power_insertion_loss_db("single_stage")[i] < 0
    assert result.insertion_loss_db("two_stage")[i] < \
        result.insertion_loss_db("single_stage")[i] < 0
    assert result.metadata["dofs"]["fluid"] > 0
    assert result.metadata["parameters"]["pml"]["sublayers"] is None  # continuous profile


def test_fluid_resolution_is_judged_on_the_longest_fluid_element(water):
    """``resolved_frequency_hz`` is ``c / (3 h_max)`` with ``h_max`` the longest edge of any
    fluid or PML element (not a quantile of the edges), recomputed here from the mesh; the
    whole mesh's ``valid_up_to_hz`` is the lowest rule (ring 2's shear on coarse)."""
    sweep, _, result = water
    t = sweep.mesh.t[:, sweep.acoustic.elements]
    x = sweep.mesh.p[:, t]
    h_max = max(float(np.linalg.norm(x[:, i] - x[:, j], axis=0).max())
                for i, j in ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)))
    assert sweep.resolved_frequency_hz == pytest.approx(WATER.sound_speed / (3.0 * h_max),
                                                        rel=1e-12)
    assert result.metadata["resolved_frequency_hz"] == sweep.resolved_frequency_hz
    assert result.metadata["valid_up_to_hz"] == min(
        result.metadata["mesh_resolution"]["rules_hz"].values()) < sweep.resolved_frequency_hz


def test_radiated_power_positive_at_low_frequency(water):
    """At 50 Hz (ka ~ 0.1 in water) the true power is ~(ka)^3 of the reactive one; the
    sweep's power (the outgoing part of the field on the fluid/PML interface) is positive
    for every drive, where the wet-surface power was negative (-3.2e-9 W, drive x, before
    the PML's coordinate map; -7e-10 W with it): tests/test_low_frequency_power.py compares
    it with the compact-body estimate."""
    _, low, _ = water
    assert low.metadata["parameters"]["power_method"] == "outgoing"
    assert np.all(low.power["none"][0] > 0)


def test_water_changes_the_isolated_response(vacuum, water):
    """The fluid loading changes the isolated glider's response at 500 Hz by more than
    3 dB (measured two stage, drive x: +8.7 dB IL in vacuo, -12.5 dB in water): what the
    fluid does cannot be left out, as the paper says."""
    _, vac = vacuum
    _, _, wat = water
    il_vac = vac.insertion_loss_db("two_stage")[_index(vac, 500.0)]
    il_wat = wat.insertion_loss_db("two_stage")[_index(wat, 500.0)]
    assert abs(il_wat - il_vac) > 3.0


# --- field snapshots ------------------------------------------------------------------

def test_snapshot_holds_the_rigid_motion_in_vacuo(vacuum, tmp_path):
    """The VTU written at the sweep frequency nearest to the requested one (12 Hz -> 10 Hz)
    holds the solved displacement: at 10 Hz the unisolated glider moves rigidly, so every
    structural vertex has ``u = -a / omega^2`` along x with ``a = F / m`` (closed form; the
    wing acceleration of the same solve agrees to 2e-4, see the rigid-body test): 0.5 %
    allowed. A wrong DOF layout (components not interleaved, edge DOFs taken for vertices)
    scrambles the field by orders of magnitude."""
    sweep, _ = vacuum
    result = sweep.run([10.0, 500.0], progress=False, configurations=("none",),
                       snapshots_hz=[12.0], snapshot_dir=tmp_path)
    snaps = result.metadata["snapshots"]
    assert [s["drive"] for s in snaps] == ["x", "y", "z"]  # one file per drive
    snap = snaps[0]
    assert snap["frequency_hz"] == 10.0 and snap["requested_hz"] == [12.0]
    path = tmp_path / "vacuum_none_x_10Hz.vtu"
    assert snap["path"] == str(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(  # no temporary left
        f"vacuum_none_{d}_10Hz.vtu" for d in "xyz")
    back = meshio.read(path)
    u = back.point_data["displacement_real"]
    structural = np.unique(sweep.mesh.t[:, sweep.structure.elements])
    omega = 2 * math.pi * 10.0
    expected = -1.0 / (_rigid_mass(sweep, "none") * omega ** 2)
    np.testing.assert_allclose(u[structural, 0], expected, rtol=0.005)
    assert np.abs(u[structural, 1:]).max() < 0.01 * abs(expected)
    assert "pressure_abs" not in back.point_data  # in vacuo there is no pressure


def test_snapshot_in_water_has_pressure(water):
    """In water the snapshot also carries the pressure: zero on the vertices that only the
    structure touches, non-zero in the fluid, and at the vertex nearest the hull of the
    order of ``rho c |v_n|`` or less (the field near a body with ``ka ~ 0.02`` is
    mass-like, far below the plane-wave impedance): checked as bounds, not a value."""
    sweep, low, _ = water
    snap = low.metadata["snapshots"][0]
    assert snap["frequency_hz"] == 50.0 and snap["configuration"] == "none"
    assert snap["drive"] == "x"
    back = meshio.read(snap["path"])
    p = back.point_data["pressure_abs"]
    fluid = np.unique(sweep.mesh.t[:, sweep.acoustic.elements])
    solid_only = np.setdiff1d(np.unique(sweep.mesh.t[:, sweep.structure.elements]), fluid)
    assert np.all(p[solid_only] == 0.0)
    assert np.count_nonzero(p[fluid]) > 0.9 * fluid.size
    velocity = low.accel["none"][0, 0] / (2 * math.pi * 50.0)
    assert 0 < p[fluid].max() < WATER.density * WATER.sound_speed * velocity
    assert back.point_data["displacement_real"].shape == (p.size, 3)


# --- memory ----------------------------------------------------------------------------

def test_more_frequencies_than_memory_allows_are_refused(vacuum, monkeypatch):
    """With the available memory made small, a run is refused before any solve, and the
    message names the number of frequencies, the estimate and the limit (half of the
    available memory, :data:`MEMORY_FRACTION`)."""
    sweep, _ = vacuum
    estimate = sweep.estimated_run_bytes(2, 3)
    assert estimate == 2 * sweep.estimated_run_bytes(1, 3)  # results: linear in the count
    monkeypatch.setattr(glider_sweep, "available_memory_bytes", lambda: 1000)
    with pytest.raises(ValueError, match=rf"frequencies_hz with 2 frequencies is not "
                       rf"allowed: the run would keep about {estimate} bytes .* limit of "
                       rf"500 bytes"):
        sweep.run([100.0, 200.0], progress=False)


def test_available_memory_is_positive():
    assert glider_sweep.available_memory_bytes() > 0


# --- bad input -------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    ({"configuration_names": ("none", "three_stage")}, "configuration='three_stage'"),
    ({"configuration_names": ()}, "configuration_names=()"),
    ({"configuration_names": ("none", "none")}, "repeated"),
    ({"medium": "oil"}, "medium='oil'"),
    ({"sizing": "tiny"}, "sizing='tiny'"),
    ({"drives": ()}, "drives=()"),
    ({"drives": ("x", "ry")}, "drive='ry'"),
    ({"surface_average": "max"}, "surface_average='max'"),
    ({"pml_absorption": 8.0}, "pml_absorption=8.0 is not allowed with medium='vacuum'"),
    ({"pml_sublayers": 4}, "pml_sublayers=4 is not allowed with medium='vacuum'"),
])
def test_bad_construction_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match.replace("(", r"\(").replace(")", r"\)")):
        GliderSweep(**kwargs)


@pytest.mark.parametrize("frequencies, match", [
    ([], "non-empty"),
    ([100.0, 0.0], r"frequencies_hz\[1\]=0.0"),
    ([-5.0], r"frequencies_hz\[0\]=-5.0"),
    ([float("nan")], r"frequencies_hz\[0\]=nan"),
])
def test_bad_frequencies_are_refused(vacuum, frequencies, match):
    sweep, _ = vacuum
    with pytest.raises(ValueError, match=match):
        sweep.run(frequencies, progress=False)


@pytest.mark.parametrize("kwargs, match", [
    ({"snapshots_hz": [500.0]}, r"snapshot_dir=None is not allowed with snapshots_hz=\[500.0\]"),
    ({"snapshots_hz": [-1.0], "snapshot_dir": "x"}, r"snapshots_hz\[0\]=-1.0"),
    ({"snapshots_hz": [], "snapshot_dir": "x"}, r"snapshots_hz=\[\] is not allowed"),
])
def test_bad_snapshot_requests_are_refused(vacuum, kwargs, match):
    sweep, _ = vacuum
    with pytest.raises(ValueError, match=match):
        sweep.run([100.0], progress=False, **kwargs)


def test_unknown_configuration_in_result(vacuum):
    _, result = vacuum
    with pytest.raises(ValueError, match="configuration='three_stage'"):
        result.insertion_loss_db("three_stage")


def test_run_subset_of_configurations_is_checked():
    sweep = GliderSweep(("none", "two_stage"), medium="vacuum")
    with pytest.raises(ValueError, match=r"\['single_stage'\] are not in this sweep"):
        sweep.run([100.0], configurations=("single_stage",))
    with pytest.raises(ValueError, match="configuration='three_stage'"):
        sweep.run([100.0], configurations=("three_stage",))
