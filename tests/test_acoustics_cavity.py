"""Rigid-walled box cavity: P2 Helmholtz eigenfrequencies against the closed form
f = c/2 sqrt((l/Lx)^2 + (m/Ly)^2 + (n/Lz)^2) (Morse & Ingard, Theoretical Acoustics, 9.4),
and the eigenvalue convergence rate (h^4 for P2: twice the energy-norm order)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from exact.spheres import rigid_box_frequencies
from meshes import box
from vibroacoustic.materials import AIR
from vibroacoustic.system import AcousticModel
from vibroacoustic.system.affine import MINUS_OMEGA_SQUARED, ONE

LENGTHS = (1.0, 0.75, 0.5)
COUNT = 10


def cavity_frequencies(divisions_per_metre: int) -> np.ndarray:
    divisions = [max(1, round(divisions_per_metre * length)) for length in LENGTHS]
    model = AcousticModel(box(LENGTHS, divisions), AIR, ["all"])
    terms = dict((c, m) for c, m in model.terms)
    stiffness, mass = terms[ONE], terms[MINUS_OMEGA_SQUARED]
    # K x = omega^2 M x (M carries 1/c^2); shift-invert below the zero mode.
    vals = spla.eigsh(stiffness, k=COUNT, M=mass, sigma=-1.0, which="LM",
                      return_eigenvectors=False)
    return np.sqrt(np.abs(np.sort(vals))) / (2 * np.pi)


def test_rigid_box_eigenfrequencies():
    """8 divisions per metre (4 at the shortest side): the first ten modes (0 to 446 Hz,
    0.77 m wavelength, 6 P2 elements per wavelength) within 0.2 %; measured 0.11 %."""
    fe = cavity_frequencies(8)
    exact = rigid_box_frequencies(LENGTHS, AIR.sound_speed, COUNT)
    assert fe[0] < 1e-3  # the constant-pressure mode
    assert np.max(np.abs(fe[1:] / exact[1:] - 1)) < 2e-3


def test_eigenfrequency_convergence_rate_is_four():
    """Relative error of the tenth mode (446 Hz) for 4, 8, 16 divisions per metre: P2
    eigenvalues converge as h^4 (Babuska & Osborn 1991). Measured errors 1.28e-2, 1.11e-3,
    7.9e-5: local slopes 3.53 then 3.82, approaching 4 from below (pre-asymptotic at 3
    elements per wavelength). Asserted: the finest slope within 4 +- 0.3 and growing."""
    exact = rigid_box_frequencies(LENGTHS, AIR.sound_speed, COUNT)
    sizes = np.array([4, 8, 16])
    errors = np.array([abs(cavity_frequencies(n)[-1] / exact[-1] - 1) for n in sizes])
    slopes = -np.diff(np.log(errors)) / np.diff(np.log(sizes))
    assert slopes[-1] == pytest.approx(4.0, abs=0.3)
    assert slopes[-1] > slopes[0]
