"""Ring dynamic stiffness (Sec. 4.1): the axial long-bush solution, locking of the pure
displacement form, and the paper's claims on hardness, thickness, width and frequency."""

import dataclasses

import numpy as np
import pytest
from scipy.special import j0, j1, y0, y1

from geometry.cache import cached_ring_mesh
from geometry.glider import GliderGeometry
from vibroacoustic.materials import rubber_from_shore
from vibroacoustic.mesh import load_mesh
from vibroacoustic.ring_stiffness import RingStiffnessModel

O_RING = GliderGeometry().ring1  # r_i = 76 mm, h = 8 mm, b = 40 mm
C_RING = GliderGeometry().ring2  # r_i = 92 mm, h = 10 mm, b = 50 mm, gap 30 deg
HS60 = rubber_from_shore(60).linearised()


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("ring-meshes")


def _model(ring, cache, fraction=1.0, mixed=True, material=HS60):
    """Ring model with elements of fraction * min(h, b) (1.0: the 'coarse' study mesh)."""
    path = cached_ring_mesh(ring, mesh_size=fraction * min(ring.thickness, ring.width),
                            cache_dir=cache)
    return RingStiffnessModel(load_mesh(path), material, mixed=mixed)


def _long_bush_axial(ring, material, f):
    """Infinitely long bonded bush in axial shear (no end effects): u_x(r) = A J0(kr) +
    B Y0(kr), k = omega / c_s, u(r_i) = 1, u(r_o) = 0; K_D = -2 pi r_i b G u'(r_i). Its
    static limit is 2 pi G b / ln(r_o / r_i)."""
    g = material.shear_modulus.real
    k = 2 * np.pi * f / np.sqrt(g / material.density)
    a, b = ring.inner_radius, ring.outer_radius
    coef = np.linalg.solve([[j0(k * a), y0(k * a)], [j0(k * b), y0(k * b)]], [1.0, 0.0])
    du = -k * (coef[0] * j1(k * a) + coef[1] * y1(k * a))
    return -2 * np.pi * a * ring.width * g * du


def test_axial_stiffness_follows_the_long_bush_solution(cache):
    """Re K_D of the O-ring over 10-600 Hz against the Bessel long-bush solution. The free
    ring ends let the rubber relax, so the ring is softer: measured ratios 0.974-0.981
    (coarse) and 0.955-0.969 (reference mesh). The energy principle bounds the exact
    static ratio by 1; 0.94-1.0 brackets both meshes."""
    f = np.array([10.0, 200.0, 400.0, 600.0])
    kd = _model(O_RING, cache).dynamic_stiffness(f, ("axial",)).stiffness["axial"]
    exact = np.array([_long_bush_axial(O_RING, HS60, x) for x in f])
    ratio = kd.real / exact
    assert np.all((ratio > 0.94) & (ratio < 1.0))
    # The dynamic trend itself: from 10 to 600 Hz the bush loses 28 %; so does the ring.
    assert kd.real[-1] / kd.real[0] == pytest.approx(exact[-1] / exact[0], rel=0.02)
    assert np.all(np.abs(kd.imag) < 1e-9 * np.abs(kd.real))  # lossless rubber: K_D real


def test_displacement_form_locks_mixed_form_does_not(cache):
    """Radial K_D (10 Hz) of a thin bonded ring (h = 5 mm, b = 20 mm, nu = 0.49) on meshes
    of h and 0.7 h. Measured: mixed P2/P1 17.96 and 17.86 MN/m (0.6 % apart; 17.40 at
    h/2); pure P2 displacement 25.5 and 22.9 MN/m (10 % apart, 47 % above the mixed
    value). The test asserts the mixed form is mesh-stable to 2 % and the displacement
    form is > 20 % stiffer on the coarse mesh."""
    ring = dataclasses.replace(O_RING, inner_radius=0.07, thickness=0.005, width=0.02)
    f = [10.0]
    kd = {(frac, mixed): abs(_model(ring, cache, frac, mixed)
                             .dynamic_stiffness(f, ("radial",)).stiffness["radial"][0])
          for frac in (1.0, 0.7) for mixed in (True, False)}
    assert kd[(1.0, True)] == pytest.approx(kd[(0.7, True)], rel=0.02)
    assert kd[(1.0, False)] > 1.2 * kd[(1.0, True)]


@pytest.fixture(scope="module")
def claims(cache):
    """|K_D| (radial, axial) at 10 and 500 Hz and radial at 1000 Hz for HS 50/70,
    h -25/+25 %, b -25/+25 % about the glider's O-ring, on the coarse study mesh."""
    f = np.array([10.0, 500.0, 1000.0])
    out = {}
    base = _model(O_RING, cache)
    for hs in (50.0, 70.0):
        res = base.dynamic_stiffness(f, ("radial", "axial"),
                                     material=rubber_from_shore(hs).linearised())
        out[("HS", hs)] = {d: res.magnitude(d) for d in ("radial", "axial")}
    for key, field, values in (("h", "thickness", (0.006, 0.010)),
                               ("b", "width", (0.03, 0.05))):
        for v in values:
            res = _model(dataclasses.replace(O_RING, **{field: v}), cache).dynamic_stiffness(
                f, ("radial", "axial"))
            out[(key, v)] = {d: res.magnitude(d) for d in ("radial", "axial")}
    return out


@pytest.mark.parametrize("direction", ["radial", "axial"])
def test_stiffness_rises_with_hardness_and_width_falls_with_thickness(claims, direction):
    """Sec. 4.1: K_D increases with HS and b and decreases with h, at 10 and 500 Hz."""
    for i in (0, 1):
        assert claims[("HS", 70.0)][direction][i] > 1.5 * claims[("HS", 50.0)][direction][i]
        assert claims[("b", 0.05)][direction][i] > 1.2 * claims[("b", 0.03)][direction][i]
        assert claims[("h", 0.006)][direction][i] > 1.2 * claims[("h", 0.010)][direction][i]


def test_stiffness_falls_with_frequency(claims):
    """Sec. 4.1: K_D decreases with frequency (the rubber's own inertia, -omega^2 M). Radial
    over 10-500-1000 Hz for every ring; axial up to 500 Hz only: the axial stiffness dips
    to ~0 near the layer's quarter-wave frequency c_s / (4 h) (830-1380 Hz here) and
    rises again beyond it, which the paper's band does not show."""
    for curves in claims.values():
        assert np.all(np.diff(curves["radial"]) < 0)
        assert curves["axial"][1] < curves["axial"][0]


def test_spread_with_hardness_constant_with_width_shrinking(claims):
    """Sec. 4.1: between 10 and 1000 Hz (radial) the spread of K_D between hardnesses stays
    about constant and the spread between widths shrinks. Why: K_D ~ E k - omega^2 m, so
    an E change shifts the curve by a constant, whereas k and m both scale with b.
    Measured (coarse): HS spread +1.6 %, b spread -13 %; the spread between thicknesses
    grows by 7 % (k ~ 1/h, m ~ h), 'basically unchanged' in the paper's words. Bounds:
    |HS| < 5 %, b < -5 %, |h| < 15 %."""
    def spread_change(key, low, high):
        lo, hi = claims[(key, low)]["radial"], claims[(key, high)]["radial"]
        return (abs(hi[2] - lo[2]) / abs(hi[0] - lo[0])) - 1.0

    assert abs(spread_change("HS", 50.0, 70.0)) < 0.05
    assert spread_change("b", 0.03, 0.05) < -0.05
    assert abs(spread_change("h", 0.006, 0.010)) < 0.15


def test_c_ring_gap_direction_is_softer(cache):
    """A C-ring is softer when pushed along its gap's centre line than across it: the
    rubber that would be compressed there is missing. At 10 Hz, coarse mesh: measured
    28.8 vs 35.8 MN/m."""
    res = _model(C_RING, cache).dynamic_stiffness([10.0], ("radial", "radial_gap"))
    assert res.magnitude("radial_gap")[0] < 0.9 * res.magnitude("radial")[0]


def test_bad_ring_input(cache):
    model = _model(O_RING, cache)
    with pytest.raises(ValueError, match=r"direction='tangential' is not allowed"):
        model.dynamic_stiffness([10.0], ("tangential",))
    with pytest.raises(ValueError, match=r"frequencies_hz\[0\]=0.0 is not allowed"):
        model.dynamic_stiffness([0.0, 10.0])
    with pytest.raises(ValueError, match=r"boundary='inside' is not in the mesh"):
        RingStiffnessModel(model.structure.mesh, HS60, inner="inside")
    with pytest.raises(ValueError, match=r"subdomain\(s\) \['rubber'\] given in materials"):
        RingStiffnessModel(model.structure.mesh, HS60, volume="rubber")
    with pytest.raises(ValueError, match=r"inner_radius=-0.01 is not allowed"):
        dataclasses.replace(O_RING, inner_radius=-0.01)
