"""Natural frequencies of a uniform Timoshenko beam (shear deformation and rotary inertia).

Equations (Timoshenko 1921; e.g. Han, Benaroya & Wei, J. Sound Vib. 225 (1999) 935-988),
harmonic at ``omega``, deflection ``w`` and cross-section rotation ``psi``:

    kappa G A (w'' - psi') + rho A omega^2 w = 0,
    E I psi'' + kappa G A (w' - psi) + rho I omega^2 psi = 0.

With ``w, psi ~ exp(s x)``: ``kGA EI S^2 + omega^2 (kGA rho I + rho A EI) S
+ rho A omega^2 (rho I omega^2 - kGA) = 0`` for ``S = s^2``, and ``psi/w =
(kGA s^2 + rho A omega^2) / (kGA s)``. The four roots ``s`` span the solution; the
boundary conditions (clamped: ``w = psi = 0``; free: ``EI psi' = 0``,
``kGA (w' - psi) = 0``) give a 4 x 4 matrix that is singular at a natural frequency.
Roots are bracketed on a grid by minima of its smallest normalised singular value and
refined by bounded minimisation.

Shear coefficient of a rectangular section: Cowper (1966), ``kappa = 10 (1 + nu) /
(12 + 11 nu)``.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar


def cowper_rectangle(nu: float) -> float:
    """Cowper's shear coefficient of a rectangular cross-section."""
    return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


def _bc_matrix(omega, length, E, G, rho, area, inertia, kappa, ends):
    kga, ei = kappa * G * area, E * inertia
    a = kga * ei
    b = omega**2 * (kga * rho * inertia + rho * area * ei)
    c = rho * area * omega**2 * (rho * inertia * omega**2 - kga)
    disc = np.sqrt(complex(b * b - 4 * a * c))
    roots_sq = [(-b + disc) / (2 * a), (-b - disc) / (2 * a)]
    s = np.array([r for sq in roots_sq for r in (np.sqrt(sq), -np.sqrt(sq))])
    psi = (kga * s**2 + rho * area * omega**2) / (kga * s)
    rows = []
    for x, kind in zip((0.0, length), ends):
        # exp(s (x - x_ref)) with x_ref = L for growing roots keeps entries bounded.
        ref = np.where(s.real > 0, length, 0.0)
        e = np.exp(s * (x - ref))
        if kind == "clamped":
            rows += [e, psi * e]
        elif kind == "free":
            rows += [s * psi * e, (s - psi) * e]
        else:
            raise ValueError(f"end condition {kind!r}: 'clamped' or 'free'")
    m = np.array(rows)
    m /= np.linalg.norm(m, axis=0, keepdims=True)
    sv = np.linalg.svd(m, compute_uv=False)
    return sv[-1] / sv[0]


def natural_frequencies(length, E, nu, rho, width, height, ends, count, f_max):
    """First ``count`` bending natural frequencies (Hz) below ``f_max`` of a rectangular
    beam bending about the axis parallel to ``width`` (``I = width height^3 / 12``).

    ``ends`` is a pair of "clamped" / "free".
    """
    G = E / (2 * (1 + nu))
    area, inertia = width * height, width * height**3 / 12
    kappa = cowper_rectangle(nu)
    grid = np.linspace(f_max * 1e-3, f_max, 4000)
    vals = np.array([_bc_matrix(2 * np.pi * f, length, E, G, rho, area, inertia, kappa, ends)
                     for f in grid])
    found = []
    for i in range(1, grid.size - 1):
        if vals[i] < vals[i - 1] and vals[i] <= vals[i + 1]:
            res = minimize_scalar(
                lambda f: _bc_matrix(2 * np.pi * f, length, E, G, rho, area, inertia, kappa,
                                     ends),
                bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                options={"xatol": 1e-9 * f_max})
            if res.fun < 1e-6:
                found.append(res.x)
        if len(found) == count:
            break
    return np.array(found)
