"""A part's stiffness split into terms of its own (StructuralModel.design_operator): the
same operator as the materials-summed one, and a design by modulus factors equal to the
operator assembled with the changed material.

The reference is exact: the split only regroups the same sums (``mu K_mu + lambda
K_lambda`` and ``-M_p / lambda`` per part), and a factor ``s`` on the complex Young's modulus
multiplies ``mu`` and ``lambda`` by ``s``. The operators differ by rounding, a few ulps of
the largest entry; ``1e-12`` of it leaves room for that and catches any term put in the
wrong place or scaled wrongly (an O(1) error).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.meshes import box
from vibroacoustic.materials import ALUMINIUM, DAMPED_RUBBER, RUBBER
from vibroacoustic.system import StructuralModel

ROUNDING = 1e-12
OMEGAS = 2 * np.pi * np.array([0.0, 120.0, 1500.0])


@pytest.fixture(scope="module")
def mesh():
    """A bar of aluminium (x < 0.5) and of rubber (the rest)."""
    bar = box((1.0, 0.3, 0.2), (4, 2, 2))
    x = bar.p[0, bar.t].mean(axis=0)
    return bar.with_subdomains({"solid": np.flatnonzero(x < 0.5),
                                "rubber": np.flatnonzero(x >= 0.5)})


def _deviation(a, b) -> float:
    return float(abs(a - b).max() / abs(b).max())


@pytest.mark.parametrize("rubber", [RUBBER, DAMPED_RUBBER], ids=["constant", "viscoelastic"])
@pytest.mark.parametrize("mixed", [("rubber",), ()], ids=["mixed", "displacement"])
def test_a_design_is_the_operator_of_its_material(mesh, rubber, mixed):
    materials = {"solid": ALUMINIUM, "rubber": rubber}
    model = StructuralModel(mesh, materials, mixed=mixed)
    design = model.design_operator(["rubber"])
    assert set(design.pressure_terms) == set(mixed)
    stiffer = dataclasses.replace(rubber, youngs_modulus=2.7 * rubber.youngs_modulus,
                                  loss_factor=0.3)
    factor = 2.7 * (1 + 0.3j) / (1 + 1j * rubber.loss_factor)
    for omega in OMEGAS:
        assert _deviation(design.operator(omega), model.operator()(omega)) < ROUNDING
        assert _deviation(design.at({"rubber": factor})(omega),
                          model.operator({"rubber": stiffer})(omega)) < ROUNDING


def test_bad_designs_are_named(mesh):
    model = StructuralModel(mesh, {"solid": ALUMINIUM, "rubber": RUBBER}, mixed=("rubber",))
    with pytest.raises(ValueError, match=r"designable=\['ring9'\] is not allowed"):
        model.design_operator(["ring9"])
    design = model.design_operator(["rubber"])
    with pytest.raises(ValueError, match=r"factors\['solid'\] is not allowed"):
        design.term_scales({"solid": 2.0})
    with pytest.raises(ValueError, match=r"factors\['rubber'\]=0 is not allowed"):
        design.term_scales({"rubber": 0})


def test_coupled_design_operator_is_the_coupled_operator_of_the_material():
    """Two rubber layers (viscoelastic, mixed) between an aluminium block and water: the
    coupled design operator equals the coupled operator to rounding, the designable layer's
    two terms stay terms of their own (not merged with the other layer's of the same
    coefficients ``g`` and ``1/g``), and a design by a modulus factor equals the coupled
    operator assembled with the changed rubber (the fluid and coupling untouched)."""
    from vibroacoustic.materials import WATER
    from vibroacoustic.system import AcousticModel, CoupledModel

    block = box((1.0, 0.5, 0.5), (16, 2, 2)).with_subdomains(
        {"solid": lambda x: x[0] < 0.125, "rubber": lambda x: (x[0] > 0.125) & (x[0] < 0.1875),
         "other": lambda x: (x[0] > 0.1875) & (x[0] < 0.25), "water": lambda x: x[0] > 0.25})
    block = block.with_boundaries({"wet": lambda x: np.isclose(x[0], 0.25),
                                   "end": lambda x: np.isclose(x[0], 1.0)},
                                  boundaries_only=False)
    structure = StructuralModel(block, {"solid": ALUMINIUM, "rubber": DAMPED_RUBBER,
                                        "other": DAMPED_RUBBER}, mixed=["rubber", "other"])
    fluid = AcousticModel(block, WATER, ["water"], absorbing_boundary="end", abc_order=1,
                          abc_radius=10.0)
    coupled = CoupledModel(structure, fluid, "wet")
    design = coupled.design_operator(["rubber"])
    assert len(design.operator.matrices) == len(coupled.operator().matrices) + 2
    stiffer = dataclasses.replace(DAMPED_RUBBER, youngs_modulus=0.4e7, loss_factor=0.1)
    factor = 0.4 * (1 + 0.1j)
    for omega in OMEGAS[1:]:
        assert _deviation(design.operator(omega), coupled.operator()(omega)) < ROUNDING
        assert _deviation(design.at({"rubber": factor})(omega),
                          coupled.operator({"rubber": stiffer})(omega)) < ROUNDING
