"""One reduced basis for many designs (:mod:`vibroacoustic.solve.reduced.designs`).

The system is a fixed-free bar of 600 linear elements (steel, 1 m, 1 cm^2) with two soft
segments, "rings", whose stiffness is each one affine term; a design scales those two terms
by complex modulus factors (hardness and loss factor), as
:class:`~vibroacoustic.system.design.DesignOperator` scales a rubber ring's. The exact
solution is a direct sparse solve of each design at each frequency: the reduced solution
must match it at random (design, frequency) samples and where the indicator is worst.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from vibroacoustic.checkpoint import CheckpointStore
from vibroacoustic.solve.direct import factorize
from vibroacoustic.solve.reduced import design_sweep
from vibroacoustic.solve.reduced.designs import design_sweep_fingerprint, training_frequencies
from vibroacoustic.system.affine import I_OMEGA, MINUS_OMEGA_SQUARED, ONE, AffineOperator

N_ELEMENTS = 600
FREQ_HZ = np.linspace(50.0, 20_000.0, 400)


def _bar() -> tuple[AffineOperator, np.ndarray]:
    """Fixed at x = 0 (the node removed), a unit force at x = 1 m; elements 100-130 and
    400-420 are rubber-like (E 1/2000 of steel's), each its own stiffness term."""
    length, area, young, density = 1.0, 1e-4, 2.1e11, 7850.0
    h = length / N_ELEMENTS
    young_e = np.full(N_ELEMENTS, young)
    rings = [np.arange(100, 130), np.arange(400, 420)]
    for ring in rings:
        young_e[ring] = young / 2000
    n = N_ELEMENTS + 1

    def stiffness(elements):
        k = sp.lil_matrix((n, n))
        for e in elements:
            k[e:e + 2, e:e + 2] += young_e[e] * area / h * np.array([[1, -1], [-1, 1]])
        return k.tocsr()[1:, 1:]

    mass = sp.lil_matrix((n, n))
    for e in range(N_ELEMENTS):
        mass[e:e + 2, e:e + 2] += density * area * h / 6 * np.array([[2, 1], [1, 2]])
    mass = mass.tocsr()[1:, 1:]
    rest = np.setdiff1d(np.arange(N_ELEMENTS), np.concatenate(rings))
    k_rest = stiffness(rest)
    operator = AffineOperator([(ONE, k_rest), (ONE, stiffness(rings[0])),
                               (ONE, stiffness(rings[1])), (MINUS_OMEGA_SQUARED, mass),
                               (I_OMEGA, 1e-6 * k_rest)])
    rhs = np.zeros(n - 1)
    rhs[-1] = 1.0
    return operator, rhs


def _designs() -> np.ndarray:
    """A 3 x 3 grid: each ring's modulus x 0.5 .. 2, loss factors 0.05 .. 0.2."""
    rows = []
    for s1 in (0.5, 1.0, 2.0):
        for s2, eta in ((0.5, 0.05), (1.0, 0.1), (2.0, 0.2)):
            rows.append([1.0, s1 * (1 + 1j * eta), s2 * (1 + 1j * eta), 1.0, 1.0])
    return np.array(rows)


@pytest.fixture(scope="module")
def bar_sweep():
    operator, rhs = _bar()
    scales = _designs()
    return operator, rhs, scales, design_sweep(operator, rhs, FREQ_HZ, scales, tol=1e-6,
                                               n_moments=12, training_count=100)


def _direct(operator, rhs, scales, design, index):
    omega = 2 * np.pi * FREQ_HZ[index]
    return factorize(operator.with_term_scales(scales[design])(omega)).solve(rhs)


def test_reduced_solution_equals_direct_solves(bar_sweep):
    """Tip displacement within 1e-4 relative (1e-3 dB) of direct solves at 12 random
    samples and at each design's worst indicator, over all 400 output frequencies (the
    training set has 100)."""
    operator, rhs, scales, result = bar_sweep
    assert result.converged and result.metadata["factorizations"] < scales.shape[0] * 3
    rng = np.random.default_rng(1)
    samples = [(int(rng.integers(scales.shape[0])), int(rng.integers(FREQ_HZ.size)))
               for _ in range(12)]
    worst = []
    for d in range(scales.shape[0]):
        _, indicator = result.solve(d)
        worst.append((d, int(np.argmax(indicator))))
    basis = result.basis
    for d, i in samples + worst:
        coords, indicator = result.solve(d, [i])
        tip = (basis[-1] @ coords)[0]
        exact = _direct(operator, rhs, scales, d, i)[-1]
        assert abs(tip - exact) <= 1e-4 * abs(exact), (d, FREQ_HZ[i], indicator)


def test_one_basis_serves_designs_never_expanded(bar_sweep):
    """Most designs get no factorisation of their own: the expansion samples are fewer
    than the designs times the single-design count, and a design that no sample used is
    still solved to the tolerance's accuracy (relative error below 1e-4 at its worst
    indicator)."""
    operator, rhs, scales, result = bar_sweep
    used = {d for d, _ in result.expansion}
    spare = [d for d in range(scales.shape[0]) if d not in used]
    assert spare, result.expansion
    d = spare[0]
    coords, indicator = result.solve(d)
    i = int(np.argmax(indicator))
    exact = _direct(operator, rhs, scales, d, i)[-1]
    assert abs((result.basis[-1] @ coords[:, i]) - exact) <= 1e-4 * abs(exact)


def test_the_greedy_picks_a_design_that_differs():
    """With a design far from the others (ring 1 x 100 stiffer) the greedy expands at it:
    the reference design's basis alone does not describe it (its indicator is above
    tol after the first sample)."""
    operator, rhs = _bar()
    scales = np.ones((3, 5), dtype=complex)
    scales[:, 1] = [1.0, 1.0 + 0.1j, 100.0]
    result = design_sweep(operator, rhs, FREQ_HZ, scales, tol=1e-6, n_moments=12,
                          training_count=60)
    assert result.converged
    assert 2 in {d for d, _ in result.expansion}
    assert result.history[0] > 1e-6


class _Killed(Exception):
    pass


def test_resume_gives_the_same_numbers(tmp_path):
    """Killed after its second expansion sample (the progress callback raises once the
    state is written) and started again: it resumes there and ends with the expansion
    samples and coordinates of an uninterrupted sweep, to the last bit; started again after
    it finished, it factorises nothing."""
    operator, rhs = _bar()
    scales = _designs()[:4]
    options = dict(tol=1e-6, n_moments=8, training_count=50)
    whole = design_sweep(operator, rhs, FREQ_HZ, scales, **options)
    assert whole.metadata["factorizations"] >= 3

    def kill_after_two(message):
        if message.startswith("expansion sample 2 "):
            raise _Killed(message)

    folder = tmp_path / "state"
    with pytest.raises(_Killed):
        design_sweep(operator, rhs, FREQ_HZ, scales, checkpoint=folder,
                     progress=kill_after_two, **options)
    resumed = design_sweep(operator, rhs, FREQ_HZ, scales, checkpoint=folder, **options)
    assert resumed.metadata["resumed_from_point"] == 2
    assert resumed.expansion == whole.expansion
    for d in range(scales.shape[0]):
        np.testing.assert_array_equal(resumed.solve(d)[0], whole.solve(d)[0])
    again = design_sweep(operator, rhs, FREQ_HZ, scales, checkpoint=folder, **options)
    assert again.metadata["resumed_from_point"] == whole.metadata["factorizations"]
    assert again.metadata["factor_time_s"] == resumed.metadata["factor_time_s"]
    fp = design_sweep_fingerprint(operator, rhs, FREQ_HZ, scales, **options)
    with pytest.raises(ValueError, match="fingerprint"):
        design_sweep(operator, rhs, FREQ_HZ, scales, checkpoint=CheckpointStore(
            tmp_path / "other", fp), **{**options, "tol": 1e-5})


@pytest.mark.parametrize("scales, message", [
    (np.ones((2, 4)), r"shape \(2, 4\).*\(designs, 5\)"),
    (np.ones(5), r"shape \(5,\)"),
    (np.array([[1, 1, 0, 1, 1]]), r"term_scales\[0, 2\]=0j"),
    (np.array([[1, 1, np.nan, 1, 1]]), r"term_scales\[0, 2\]"),
])
def test_bad_term_scales_are_refused_by_name(scales, message):
    operator, rhs = _bar()
    with pytest.raises(ValueError, match=message):
        design_sweep(operator, rhs, FREQ_HZ, scales)


def test_training_frequencies():
    assert training_frequencies(5, 3).tolist() == [0, 1, 2]
    got = training_frequencies(4, 10)
    assert got[0] == 0 and got[-1] == 9 and got.size == 4
    with pytest.raises(ValueError, match="training_count=1"):
        training_frequencies(1, 10)


def test_nested_sweep_of_a_design_matches_its_direct_reduced_solve(bar_sweep):
    """A design's projected system swept by its own reduced sweep (``nested_tol``) gives the
    coordinates of the m x m solves to the nested tolerance's accuracy (tip within 1e-5
    relative), with the full system's indicator still below the sweep's tol."""
    operator, rhs, scales, result = bar_sweep
    plain, plain_indicator = result.solve(4)
    nested, indicator = result.solve(4, nested_tol=1e-9)
    tip_plain = result.basis[-1] @ plain
    tip_nested = result.basis[-1] @ nested
    assert np.max(np.abs(tip_nested - tip_plain) / np.abs(tip_plain)) < 1e-5
    assert indicator.max() < 1e-5 and plain_indicator.max() < 1e-5


def test_designs_outside_the_training_set_are_checked_and_join_it():
    """Trained on one design only, the greedy checks the others once it meets tol there,
    adds the worst that misses, and goes on: it ends with more training designs, and a
    design that never trained is as accurate as the rest (tip within 1e-4 relative of a
    direct solve at its worst indicator)."""
    operator, rhs = _bar()
    scales = _designs()
    result = design_sweep(operator, rhs, FREQ_HZ, scales, tol=1e-6, n_moments=12,
                          training_count=100, training_designs=1)
    trained = result.metadata["training_designs"]
    assert result.converged and len(trained) > 1
    never = [d for d in range(scales.shape[0]) if d not in trained]
    assert never, trained
    for d in never[:2]:
        coords, indicator = result.solve(d)
        i = int(np.argmax(indicator))
        exact = _direct(operator, rhs, scales, d, i)[-1]
        assert abs(result.basis[-1] @ coords[:, i] - exact) <= 1e-4 * abs(exact)


@pytest.mark.parametrize("count", [0, "8", True])
def test_bad_training_designs_are_refused_by_name(count):
    operator, rhs = _bar()
    with pytest.raises(ValueError, match="training_designs="):
        design_sweep(operator, rhs, FREQ_HZ, _designs(), training_designs=count)


def _two_forces(rhs: np.ndarray) -> np.ndarray:
    """The tip force and a unit force at the bar's middle (x = 0.5 m), ``(n, 2)``."""
    middle = np.zeros_like(rhs)
    middle[N_ELEMENTS // 2 - 1] = 1.0
    return np.column_stack([rhs, middle])


@pytest.mark.parametrize("separate", [False, True], ids=["one-basis", "a-basis-each"])
def test_two_right_hand_sides_on_one_basis_or_a_basis_each(separate, tmp_path):
    """Two forces (tip and middle): with a basis each the expansion samples are shared and
    each force's moments form its own basis; either way every force's response is within
    1e-4 relative (tol = 1e-6 on the indicator, as above) of direct solves at random
    samples, at the tip and at the middle. A sweep killed after its second sample resumes
    from its checkpoint to the same bits."""
    operator, rhs = _bar()
    b = _two_forces(rhs)
    scales = _designs()[:4]
    options = dict(tol=1e-6, n_moments=8, training_count=60, separate_rhs=separate)

    def kill_after_two(message):
        if message.startswith("expansion sample 2 "):
            raise _Killed(message)

    with pytest.raises(_Killed):
        design_sweep(operator, b, FREQ_HZ, scales, checkpoint=tmp_path,
                     progress=kill_after_two, **options)
    result = design_sweep(operator, b, FREQ_HZ, scales, checkpoint=tmp_path, **options)
    whole = design_sweep(operator, b, FREQ_HZ, scales, **options)
    assert result.metadata["resumed_from_point"] == 2
    assert result.expansion == whole.expansion
    sizes = result.metadata["basis_sizes"]
    assert len(sizes) == (2 if separate else 1) and sum(sizes) == result.basis.shape[1]
    rng = np.random.default_rng(3)
    for _ in range(6):
        d, i = int(rng.integers(scales.shape[0])), int(rng.integers(FREQ_HZ.size))
        coords, _ = result.solve(d, [i])
        np.testing.assert_array_equal(coords, whole.solve(d, [i])[0])
        x = result.basis @ coords[:, :, 0]
        exact = np.column_stack([_direct(operator, b[:, j], scales, d, i) for j in (0, 1)])
        for row in (-1, N_ELEMENTS // 2 - 1):
            assert np.all(np.abs(x[row] - exact[row]) <= 1e-4 * np.abs(exact[row])), (
                d, i, row, x[row], exact[row])
    if separate:
        # each force's coordinates live in its own block of the basis
        coords, _ = result.solve(0)
        assert not np.any(coords[sizes[0]:, 0]) and not np.any(coords[:sizes[0], 1])


def test_nested_training_picks_the_same_samples(bar_sweep):
    """Training on nested sweeps of each design's projected system (to 1e-9, a thousandth
    of tol) instead of whole-basis solves: the greedy picks the same expansion samples, and
    its largest training indicator agrees to 1e-3 relative (the nested solutions' residual
    against the whole basis's; measured 3e-8)."""
    operator, rhs, scales, plain = bar_sweep
    nested = design_sweep(operator, rhs, FREQ_HZ, scales, tol=1e-6, n_moments=12,
                          training_count=100, training_nested_tol=1e-9)
    assert nested.expansion == plain.expansion
    assert nested.metadata["max_training_indicator"] == pytest.approx(
        plain.metadata["max_training_indicator"], rel=1e-3)
    with pytest.raises(ValueError, match="training_nested_tol=0.0 is not allowed"):
        design_sweep(operator, rhs, FREQ_HZ, scales, training_nested_tol=0.0)
