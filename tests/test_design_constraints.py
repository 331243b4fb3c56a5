"""Static sag and first isolator resonance of ring designs
(:mod:`vibroacoustic.models.design_constraints`) against direct solutions of the full model.

The exact answers are the held structure's own: the static solve of ``K(d) u = F_g`` with
the frame's unknowns removed (the glider's coarse mesh, the rings mixed u-p), and the
eigenvalue of ``(Re K(d, omega*), M)`` nearest the reduced one by shift-invert Arnoldi, with
the rubber's storage modulus at the reduced frequency ``omega*``. The reduced basis is grown
at other designs than those checked, so the checks test that one basis serves them.
"""

from __future__ import annotations

import numpy as np
import pytest

from geometry import names
from vibroacoustic.models.design_constraints import (
    GRAVITY,
    ConstraintLimits,
    _held_dofs,
    isolator_constraints,
)
from vibroacoustic.models.designs import RingDesign, design_grid, modulus_factor
from vibroacoustic.models.glider import GliderSweep
from vibroacoustic.solve.direct import factorize

#: One worker runs this module's tests: its module fixtures are built once, not once
#: per worker.
pytestmark = pytest.mark.xdist_group("design_constraints")

DESIGNS = design_grid([40, 60, 90])


@pytest.fixture(scope="module")
def sweep():
    return GliderSweep(("none", "two_stage"), medium="vacuum", drives=("x",))


@pytest.fixture(scope="module")
def constraints(sweep):
    return isolator_constraints(sweep, "two_stage", DESIGNS)


def _full(sweep, design):
    """The held two-stage structure of ``design``: its operator and the free unknowns."""
    materials = sweep.materials["two_stage"]
    operator = sweep.structure.design_operator(("ring1", "ring2"), materials)
    factors = {ring: modulus_factor(design.hardness[i], 0.0, materials[ring])
               for i, ring in enumerate(("ring1", "ring2"))}
    free = _held_dofs(sweep)
    return operator.at(factors).submatrix(free, free), free


def test_sag_equals_the_direct_static_solve(sweep, constraints):
    """Centre-of-mass sag of the power module and battery under gravity, vertical and lateral,
    within 1e-6 relative of the direct static solve, at a design the greedy did not expand
    at (measured: 1e-9 and below)."""
    i = next(i for i in range(len(DESIGNS)) if i not in constraints.metadata["expansion_designs"])
    operator, free = _full(sweep, DESIGNS[i])
    stiffness = operator(0.0).real
    for direction, c in (("vertical", 2), ("lateral", 1)):
        load = sweep.structure.gravity_load(GRAVITY * np.eye(3)[c],
                                            materials=sweep.materials["two_stage"])[free]
        u = np.real(factorize(stiffness).solve(load))
        for part in (names.POWER_MODULE, names.BATTERY):
            b = sweep.structure.gravity_load(np.eye(3)[c], parts=[part])
            exact = (b[free] @ u) / b.sum()
            assert constraints.sag_m[(part, direction)][i] == pytest.approx(exact, rel=1e-6)


def _storage_stiffness(operator, omega, pressure_terms):
    """``Re K(omega)`` with the rubber's storage moduli: a displacement term's weight is
    ``Re(f s)``, a pressure term (``-M_p / lambda``, weight ``1 / (g s)``) gets ``1 / Re(g s)``
    so that the condensed bulk modulus is ``lambda Re(g s)``, as in the reduced model."""
    values = operator.coefficient_values(omega)
    out = None
    for q, (c, m) in enumerate(zip(operator.coefficients, operator.matrices)):
        if c.kind == "minus_omega_squared":
            continue
        w = 1.0 / (1.0 / values[q]).real if q in pressure_terms else values[q].real
        out = w * m.real if out is None else out + w * m.real
    return out.tocsc()


def test_first_resonance_is_an_eigenvalue_of_the_full_model(sweep, constraints):
    """The reduced first isolator resonance is the lowest eigenfrequency of the full held
    model with the storage moduli at that frequency, to 1e-6 relative (measured 6e-9: the
    Krylov space of the inertial responses holds the mode), at a design the greedy did not
    expand at. The full eigenvalue is
    found by inverse iteration on the saddle-point system shifted to 0.9 times the reduced
    one (the next mode is 7 % higher, so 40 steps converge to rounding)."""
    i = next(i for i in range(len(DESIGNS)) if i not in constraints.metadata["expansion_designs"])
    f = constraints.first_resonance_hz[i]
    omega = 2 * np.pi * f
    full, free = _full(sweep, DESIGNS[i])
    design = sweep.structure.design_operator(("ring1", "ring2"), sweep.materials["two_stage"])
    masses = [q for q, c in enumerate(full.coefficients) if c.kind == "minus_omega_squared"]
    mass = sum(full.matrices[q] for q in masses).real.tocsc()
    stiffness = _storage_stiffness(full, omega, set(design.pressure_terms.values()))
    shift = 0.9 * omega ** 2
    lu = factorize((stiffness - shift * mass).tocsr())
    x = np.random.default_rng(0).standard_normal(free.size)
    for _ in range(40):
        x = np.real(lu.solve(mass @ x))
        x /= np.linalg.norm(x)
    eigenvalue = (x @ (stiffness @ x)) / (x @ (mass @ x))
    exact = np.sqrt(eigenvalue) / (2 * np.pi)
    assert f == pytest.approx(exact, rel=1e-6)


def test_softer_rings_sag_more_and_resonate_lower(constraints):
    """The battery hangs on ring 2 alone: its sag does not depend on ring 1 (to 1e-4; the
    reduced statics hold it to 2e-6) and falls as ring 2 hardens; the first resonance rises
    with either ring's hardness."""
    battery = constraints.sag_m[(names.BATTERY, "vertical")].reshape(3, 3)   # [ring1, ring2]
    np.testing.assert_allclose(battery, battery[:1].repeat(3, axis=0), rtol=1e-4)
    assert np.all(np.diff(battery, axis=1) < 0)
    first = constraints.first_resonance_hz.reshape(3, 3)
    assert np.all(np.diff(first, axis=0) > 0) and np.all(np.diff(first, axis=1) > 0)
    assert np.all(constraints.sag_m[(names.POWER_MODULE, "vertical")] > 0)


def test_violations_name_the_limit(constraints):
    limits = ConstraintLimits(max_sag_m=5e-4, min_resonance_hz=20.0)
    broken = constraints.violations(limits)
    soft = DESIGNS.index(RingDesign((40.0, 40.0)))
    assert any("power_module sags" in b and "> 0.5 mm" in b for b in broken[soft])
    assert any("first isolator resonance" in b and "< 20 Hz" in b for b in broken[soft])
    assert broken[DESIGNS.index(RingDesign((90.0, 90.0)))] == []
    with pytest.raises(ValueError, match="max_sag_m=-1"):
        ConstraintLimits(max_sag_m=-1)


def test_single_stage_condenses_the_aluminium_ring_too():
    """In single_stage ring 2 is aluminium but still mixed u-p, its pressure block in the
    constant term: the sag equals the direct static solve (1e-6) there as well. The reduced
    static residual stops at its rounding floor, 6e-6 (the aluminium ring's condensed bulk
    stiffness is about 5000 times the rubber's), hence the residual's bound of 1e-4."""
    sweep = GliderSweep(("none", "single_stage"), medium="vacuum", drives=("x",))
    designs = [RingDesign((50.0, 60.0)), RingDesign((80.0, 60.0))]
    result = isolator_constraints(sweep, "single_stage", designs)
    assert result.metadata["max_relative_residual"] < 1e-4
    materials = sweep.materials["single_stage"]
    design = sweep.structure.design_operator(("ring1",), materials)
    factor = modulus_factor(designs[1].hardness[0], 0.0, materials["ring1"])
    free = _held_dofs(sweep)
    stiffness = design.at({"ring1": factor}).submatrix(free, free)(0.0).real
    load = sweep.structure.gravity_load(GRAVITY * np.eye(3)[2], materials=materials)[free]
    u = np.real(factorize(stiffness).solve(load))
    b = sweep.structure.gravity_load(np.eye(3)[2], parts=[names.POWER_MODULE],
                                     materials=materials)
    assert result.sag_m[(names.POWER_MODULE, "vertical")][1] == pytest.approx(
        (b[free] @ u) / b.sum(), rel=1e-6)


def test_unisolated_configuration_is_refused(sweep):
    with pytest.raises(ValueError, match="configuration='none' is not allowed"):
        isolator_constraints(sweep, "none", DESIGNS)
