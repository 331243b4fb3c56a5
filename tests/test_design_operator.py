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
