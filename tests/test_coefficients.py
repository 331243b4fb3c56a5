"""Frequency coefficients as data, and affine loads.

The reference for every coefficient kind is the lambda the package used before the
coefficients became data, written out here as it was (``h = pml.stretch_frequency``,
``alpha = pml.alpha``, ``sigma_j`` the NumPy scalars of ``pml.sublayer_sigma`` or the
interpolation nodes ``q_k`` of the radial factor). They must
agree bit for bit (compared as IEEE bit patterns, signed zeros included) at real and
complex ``omega`` of Python and NumPy types: the direct solve passes real ``omega``, the
reduced sweep samples the coefficients on circles in the complex plane
(:func:`vibroacoustic.solve.reduced.taylor_coefficients`), with NumPy complex scalars.
"""

from __future__ import annotations

import pickle
import struct

import numpy as np
import pytest

from geometry import names
from geometry.spheres import ABSORBING_BOUNDARY, FLUID_INNER, build_sphere_mesh, sphere_normal_from
from vibroacoustic.checkpoint import fingerprint
from vibroacoustic.materials import AIR, WATER
from vibroacoustic.mesh.loader import load_mesh
from vibroacoustic.physics.acoustics import PMLProfile
from vibroacoustic.system import AcousticModel
from vibroacoustic.system import acoustic as acoustic_module
from vibroacoustic.system.affine import (
    COEFFICIENT_KINDS,
    I_OMEGA,
    MINUS_OMEGA_SQUARED,
    ONE,
    AffineLoad,
    Coefficient,
)

FLUID = [names.FLUID, FLUID_INNER]

_REAL = [7.389, 100.0, 2 * np.pi * 1000.0, 12345.6, 101234.5, 0.0]
_COMPLEX = [100.0 + 30j, 628.3 - 500j, 3000.0 + 3000j, -50.0 + 1e-3j, 1e-9j]
OMEGAS = (_REAL + [np.float64(w) for w in _REAL] + _COMPLEX
          + [np.complex128(w) for w in _COMPLEX]
          # as the Taylor expansion forms them: omega0 + r * exp(2 pi i k / n), NumPy scalars
          + list(6283.0 + 900.0 * np.exp(2j * np.pi * np.arange(8) / 8)))


def _bits(value) -> tuple[bytes, bytes]:
    value = complex(value)
    return struct.pack("<d", value.real), struct.pack("<d", value.imag)


def _outcome(f, w):
    """The value's bits, or the exception's type (``omega = 0`` is a pole of some terms
    without a frequency shift: both versions must fail alike there)."""
    try:
        with np.errstate(all="ignore"):  # NumPy scalars give inf/nan there instead
            return _bits(f(w))
    except ArithmeticError as err:
        return type(err)


def _assert_bit_identical(new, old, what):
    for w in OMEGAS:
        assert _outcome(new, w) == _outcome(old, w), f"{what} at omega={w!r}"


def _old_pml_lambdas(pml, nodes):
    """``(name, f)`` of the PML and its outer Bayliss-Turkel condition as the package built
    them with lambdas (the 4 volume terms, 3 per interpolation node ``q_k`` of the radial
    factor, then the 2 termination terms)."""
    alpha = pml.alpha
    h = pml.stretch_frequency
    out = [("alpha/omega^", lambda w: alpha / h(w)),
           ("-omega^2 alpha/omega^", lambda w: -w * w * alpha / h(w)),
           ("-omega^2 alpha^2/omega^^2", lambda w: -w * w * alpha ** 2 / h(w) ** 2),
           ("-omega^2 alpha^3/omega^^3", lambda w: -w * w * alpha ** 3 / h(w) ** 3)]
    for j, sj in enumerate(nodes):
        out += [(f"omega^/(omega^+alpha q_{j})",
                 lambda w, s=float(sj): h(w) / (h(w) + alpha * s)),
                (f"2 alpha/(omega^+alpha q_{j})",
                 lambda w, s=float(sj): 2 * alpha / (h(w) + alpha * s)),
                (f"alpha^2/(omega^(omega^+alpha q_{j}))",
                 lambda w, s=float(sj): alpha * alpha / (h(w) * (h(w) + alpha * s)))]
    r_out = pml.inner_radius + pml.thickness
    tau = float(pml.integrated_sigma(r_out)) / r_out
    a, c = pml.alpha, pml.sound_speed

    def st(w):
        return 1.0 + a * tau / pml.stretch_frequency(w)

    out += [("i k s~^2 + s~/R_o", lambda w: 1j * w / c * st(w) ** 2 + st(w) / r_out),
            ("r~/(2(1+i k r~))",
             lambda w: r_out * st(w) / (2.0 * (1.0 + 1j * w / c * r_out * st(w))))]
    return out


def _termination_lambdas(pml):
    """The outer wall's terms with the local radius (``_assemble_pml_termination``)."""
    alpha, h = pml.alpha, pml.stretch_frequency
    r_out = pml.inner_radius + pml.thickness
    tau = float(pml.integrated_sigma(r_out)) / r_out
    c = pml.sound_speed

    def st(w):
        return 1.0 + alpha * tau / h(w)

    return [("i omega", lambda w: 1j * w),
            ("i omega 2 alpha/omega^", lambda w: 1j * w * (alpha / h(w)) ** 1),
            ("i omega (alpha/omega^)^2", lambda w: 1j * w * (alpha / h(w)) ** 2),
            ("1", lambda w: 1.0),
            ("alpha/omega^", lambda w: alpha / h(w)),
            ("r~/(2(1+i k r~))",
             lambda w: r_out * st(w) / (2.0 * (1.0 + 1j * w / c * r_out * st(w)))),
            ("1/(2(1+i k r~)^2)",
             lambda w: 1.0 / (2.0 * (1.0 + 1j * w / c * r_out * st(w)) ** 2))]


def _old_abc_lambda(radius, c):
    return lambda w, r=radius: r / (2.0 * (1.0 + 1j * w * r / c))


PROFILES = [
    PMLProfile(0.2, 0.1, WATER.sound_speed, sublayers=6),  # default shift 2 c / R
    PMLProfile(0.2, 0.1, WATER.sound_speed, sublayers=4, frequency_shift=0.0),
    PMLProfile(0.35, 0.15, AIR.sound_speed, absorption=6.0, power=3.0, sublayers=3,
               frequency_shift=1234.5),
    PMLProfile(0.2, 0.1, WATER.sound_speed, sublayers=2, convention="exp(-iwt)"),
]


def test_the_fixed_coefficients_equal_the_old_lambdas_bit_for_bit():
    _assert_bit_identical(ONE, lambda omega: 1.0, "1")
    _assert_bit_identical(MINUS_OMEGA_SQUARED, lambda omega: -omega * omega, "-omega^2")
    _assert_bit_identical(I_OMEGA, lambda omega: 1j * omega, "i omega")
    eta = 0.02
    _assert_bit_identical(Coefficient.constant(1.0 + 1j * eta), lambda w: 1.0 + 1j * eta,
                          "constant")


@pytest.mark.parametrize("pml", PROFILES, ids=lambda p: f"R{p.inner_radius}-{p.convention}")
def test_pml_coefficients_equal_the_old_lambdas_bit_for_bit(pml):
    """Built as the model builds them (``_pml_coefficient``), against the old lambdas."""
    make = acoustic_module._pml_coefficient
    new = [make("alpha/omega^", "pml_tangential", pml)]
    new += [make(f"-omega^2 (alpha/omega^)^{n}", "pml_mass", pml, n) for n in (1, 2, 3)]
    for sj in pml.sublayer_sigma:
        new += [make("radial", "pml_radial", pml, sj, m) for m in (0, 1, 2)]
    r_out = pml.inner_radius + pml.thickness
    tau = float(pml.integrated_sigma(r_out)) / r_out
    new += [make(n, k, pml, tau, pml.sound_speed, r_out)
            for n, k in (("bgt", "pml_bgt_mass"), ("bgt2", "pml_bgt_curvature"))]
    old = _old_pml_lambdas(pml, pml.sublayer_sigma)
    assert len(new) == len(old)
    for coefficient, (name, reference) in zip(new, old):
        assert coefficient.is_data
        _assert_bit_identical(coefficient, reference, name)


@pytest.mark.parametrize("radius, c", [(0.2, WATER.sound_speed), (3.7, AIR.sound_speed),
                                       (1, 1500)])
def test_bgt_coefficient_equals_the_old_lambda_bit_for_bit(radius, c):
    new = Coefficient("R/(2(1+i omega R/c))", kind="bgt_curvature", parameters=(radius, c))
    _assert_bit_identical(new, _old_abc_lambda(radius, c), "bgt")


@pytest.fixture(scope="module")
def sphere_meshes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("coefficients")
    meshes = {}
    for kind, pml_thickness in (("pml", 0.1), ("abc", 0.0)):
        path = folder / f"{kind}.msh"
        build_sphere_mesh(path, radius=0.1, fluid_radius=0.2, surface_size=1.0,
                          fluid_layers=2, pml_thickness=pml_thickness, pml_layers=2)
        meshes[kind] = load_mesh(path, normal_from=sphere_normal_from())
    return meshes


def _pml_model(mesh, **profile):
    options = {"sublayers": 2, **profile}
    pml = PMLProfile(0.2, 0.1, WATER.sound_speed, **options)
    return AcousticModel(mesh, WATER, FLUID, pml_subdomains=[names.PML], pml=pml,
                         pml_outer=names.PML_OUTER, element_order=1, intorder=2)


def test_every_coefficient_a_model_builds_is_data_and_equals_the_old_one(sphere_meshes):
    """The PML model's and the absorbing-boundary model's coefficients, in their order."""
    model = _pml_model(sphere_meshes["pml"])
    op = model.operator()
    assert all(c.is_data for c in op.coefficients)
    old = [("1", lambda omega: 1.0), ("-omega^2", lambda omega: -omega * omega)]
    old += _old_pml_lambdas(model.pml, model.pml_stretch.nodes)[:-2]
    old += _termination_lambdas(model.pml)
    assert op.labels == tuple(name for name, _ in old)
    for coefficient, (name, reference) in zip(op.coefficients, old):
        _assert_bit_identical(coefficient, reference, name)
    abc = AcousticModel(sphere_meshes["abc"], WATER, FLUID,
                        absorbing_boundary=ABSORBING_BOUNDARY, element_order=1, intorder=2)
    coefficients = abc.operator().coefficients
    assert all(c.is_data for c in coefficients)
    assert coefficients[:4] == (ONE, MINUS_OMEGA_SQUARED, I_OMEGA, ONE)
    _assert_bit_identical(coefficients[4], _old_abc_lambda(abc.abc_radius,
                                                           WATER.sound_speed), "bgt")


def test_model_fingerprints_follow_the_pml_parameters(sphere_meshes):
    """Two models assembled alike fingerprint alike; a frequency shift changes the
    coefficients and the radial factor's interpolation (its variable is scaled by
    ``omega_s``), not the other matrices (bit for bit the same), and the fingerprint sees it."""
    first = _pml_model(sphere_meshes["pml"]).operator()
    again = _pml_model(sphere_meshes["pml"]).operator()
    assert again.coefficients == first.coefficients
    assert fingerprint(again) == fingerprint(first)
    shifted = _pml_model(sphere_meshes["pml"], frequency_shift=1234.5).operator()
    assert all((a != b).nnz == 0 for a, b in zip(shifted.matrices[:6], first.matrices[:6]))
    assert fingerprint(shifted) != fingerprint(first)


def test_data_coefficients_are_values():
    """Equal kind and parameters: equal, same hash, pickled without code; NumPy scalars
    are stored as Python numbers."""
    a = Coefficient("pml", kind="pml_radial", parameters=(-1j, 15000.0, np.float64(2.5), 1))
    b = Coefficient("pml", kind="pml_radial", parameters=(-1j, 15000, 2.5, np.int64(1)))
    assert a == b and hash(a) == hash(b) and a is not b
    assert a.parameters == (-1j, 15000.0, 2.5, 1)
    assert [type(p) for p in b.parameters] == [complex, float, float, int]
    assert pickle.loads(pickle.dumps(a)) == a
    assert a != Coefficient("other", kind="pml_radial", parameters=a.parameters)
    assert a != Coefficient("pml", kind="pml_radial", parameters=(-1j, 15000.0, 2.5, 2))
    assert ONE == Coefficient.constant(1.0, "1") and ONE.function(3.0) == 1.0
    with pytest.raises(AttributeError):
        a.name = "changed"


def test_callable_coefficients_still_work():
    f = Coefficient("1+i eta", lambda w: 1.0 + 0.02j)
    assert not f.is_data and f.kind == "callable" and f.parameters == ()
    assert f(10.0) == 1.0 + 0.02j and f.function(3.0) == 1.0 + 0.02j
    assert f == f and f != Coefficient("1+i eta", lambda w: 1.0 + 0.02j)  # by identity


@pytest.mark.parametrize("kwargs, match", [
    ({}, "either a function or a kind"),
    ({"function": lambda w: w, "kind": "constant"}, "not both"),
    ({"kind": "bessel"}, "kind='bessel' is not allowed"),
    ({"kind": "pml_mass", "parameters": (-1j, 0.0)}, "must be 3 numbers"),
    ({"kind": "pml_mass", "parameters": (-1j, 0.0, 4)}, "power=4 is not allowed"),
    ({"kind": "pml_radial", "parameters": (-1j, 0.0, 1.0, True)}, "term=True"),
    ({"kind": "constant", "parameters": ("1",)}, "value='1' is not allowed"),
    ({"function": 3.0}, "must be callable"),
    ({"function": lambda w: w, "parameters": (1.0,)}, "only for a coefficient of a regi"),
])
def test_bad_coefficients_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Coefficient("c", **kwargs)


def test_every_kind_accepts_real_and_complex_omega():
    samples = {"value": 2.0 - 1j, "alpha": -1j, "frequency_shift": 1500.0, "power": 2,
               "sigma": 300.0, "term": 2, "radius": 0.3, "sound_speed": 1500.0, "tau": 40.0,
               "high_frequency_ratio": 5.0, "relaxation_time_s": 2.5e-6, "order": 0.3}
    for kind in COEFFICIENT_KINDS.values():
        c = Coefficient(kind.name, kind=kind.name,
                        parameters=[samples[p] for p in kind.parameters])
        for w in (628.3, np.float64(628.3), 628.3 + 40j, np.complex128(628.3 - 40j)):
            assert np.isfinite(c(w)) and isinstance(c(w), complex), (kind.name, w)


def test_fractional_zener_kinds_are_the_material_factor():
    """The ``fractional_zener`` kinds compute g of :class:`FractionalZener` and 1/g, bit for
    bit (one implementation, :func:`fractional_zener_factor`) at the real and complex omega
    of the sweeps, Python and NumPy scalars; equal models give equal coefficients (one
    fingerprint), other parameters other ones."""
    from vibroacoustic.materials import RUBBER_VISCOELASTIC, FractionalZener
    from vibroacoustic.system.structure import viscoelastic_coefficients

    g, inverse = viscoelastic_coefficients(RUBBER_VISCOELASTIC)
    assert (g.kind, inverse.kind) == ("fractional_zener", "fractional_zener_inverse")
    assert g.parameters == (5.0, 2.5e-6, 0.3)
    for w in [w for w in OMEGAS if w != 0.0]:
        value = RUBBER_VISCOELASTIC.factor(w)
        assert _bits(g(w)) == _bits(value), w
        assert _bits(inverse(w)) == _bits(1.0 / value), w
    assert complex(g(0.0)) == 1.0 and complex(inverse(0.0)) == 1.0
    same = viscoelastic_coefficients(FractionalZener(5.0, 2.5e-6, 0.3))
    other = viscoelastic_coefficients(FractionalZener(5.0, 2.5e-6, 0.31))
    assert same == (g, inverse) and fingerprint(g) == fingerprint(same[0])
    assert other[0] != g and fingerprint(other[0]) != fingerprint(g)
    assert pickle.loads(pickle.dumps(g)) == g


# --- affine loads ---------------------------------------------------------------------


def test_affine_load_of_several_cases_restricted_and_embedded():
    rng = np.random.default_rng(3)
    b0, b1 = rng.standard_normal((6, 2)), rng.standard_normal((6, 2))
    load = AffineLoad([(ONE, b0), (I_OMEGA, b1)])
    assert load.shape == (6, 2) and load.labels == ("1", "i omega")
    omega = 2 * np.pi * 50.0
    np.testing.assert_array_equal(load(omega), b0 + 1j * omega * b1)
    np.testing.assert_array_equal(load.coefficient_values(omega), [1.0, 1j * omega])
    rows = np.array([4, 0, 2])
    np.testing.assert_array_equal(load.restricted(rows)(omega), load(omega)[rows])
    mask = np.array([True, False, True, False, False, True])
    np.testing.assert_array_equal(load.restricted(mask)(omega), load(omega)[mask])
    big = load.embedded(10, 3)
    assert big.shape == (10, 2)
    np.testing.assert_array_equal(big(omega)[3:9], load(omega))
    assert not big(omega)[:3].any() and not big(omega)[9:].any()
    one_case = AffineLoad.constant(b0[:, 0])
    assert one_case.coefficients == (ONE,) and one_case.shape == (6,)
    np.testing.assert_array_equal(one_case.embedded(8, 2)(omega)[2:], b0[:, 0])
    np.testing.assert_array_equal((one_case + one_case)(omega), 2 * b0[:, 0])


def test_bad_affine_loads_are_named():
    with pytest.raises(ValueError, match="share one shape"):
        AffineLoad([(ONE, np.ones(3)), (ONE, np.ones(4))])
    with pytest.raises(ValueError, match=r"must be \(n,\) or \(n, k\)"):
        AffineLoad([(ONE, np.ones((2, 2, 2)))])
    with pytest.raises(ValueError, match="does not fit"):
        AffineLoad.constant(np.ones(3)).embedded(4, 2)
    with pytest.raises(ValueError, match="rows of dtype"):
        AffineLoad.constant(np.ones(3)).restricted(np.array([0.5]))


def test_affine_load_is_importable_where_it_was():
    from vibroacoustic.system import AffineLoad as from_package
    from vibroacoustic.system.acoustic import AffineLoad as from_acoustic

    assert from_package is AffineLoad and from_acoustic is AffineLoad
