r"""Closed forms for spheres in an unbounded fluid, time convention ``exp(+i omega t)``.

Radiation from a sphere of radius ``a`` whose surface moves with normal velocity
``U P_n(cos theta)`` (Morse & Ingard, *Theoretical Acoustics*, 1968, Sec. 7.2; Junger &
Feit, *Sound, Structures and Their Interaction*, 2nd ed. 1986, Ch. 6): with outgoing
``h_n = h_n^{(2)} = j_n - i y_n`` (``~ i^{n+1} exp(-ix) / x``),

.. math::

    p(r, \theta) = -i\rho c\, U\, \frac{h_n(kr)}{h_n'(ka)}\, P_n(\cos\theta),\qquad
    W = \tfrac12 \mathrm{Re}\oint p\,\overline{v_n}\,dS
      = \tfrac12 |U|^2\, \mathrm{Re}\Big[-i\rho c \frac{h_n(ka)}{h_n'(ka)}\Big]
        \frac{4\pi a^2}{2n + 1}.

``n = 0``: the pulsating sphere, ``p(a)/U = rho c\, ika / (1 + ika)``; ``n = 1``: the rigid
sphere oscillating along ``z`` with velocity ``U`` (a dipole; the fluid's reaction, not the
body's motion, is what the FE model sees, so the "rigid" body is just the prescribed
velocity ``U cos theta``).

Submerged elastic spherical shell, inner radius ``b``, outer ``a``, uniform internal
pressure ``P``: the exact spherically symmetric elastodynamic solution (Graff, *Wave Motion
in Elastic Solids*, 1975, Sec. 8.4.1 for the radial modes of a sphere) ``u_r = A j_1(k_L r)
+ B y_1(k_L r)``, ``k_L = omega / c_L``, ``c_L^2 = (lambda + 2 mu) / rho_s``, radial stress
``sigma_rr = (lambda + 2 mu) u_r' + 2 lambda u_r / r``, with ``sigma_rr(b) = -P`` and
``sigma_rr(a) = -p(a)``, ``p(a) = z_0 i omega u_r(a)``, ``z_0 = rho c ika / (1 + ika)`` the
specific radiation impedance above. Its thin-shell (membrane) limit is the breathing
(``n = 0``) mode of a fluid-loaded spherical shell (Junger & Feit, chapter on fluid-loaded
shells): ``(K_m - omega^2 m_s + i omega z_0) u = P`` with ``K_m = 2 E h / ((1 - nu) a^2)``,
``m_s = rho_s h``.

Rigid rectangular cavity ``Lx x Ly x Lz``: ``f = c/2 sqrt((l/Lx)^2 + (m/Ly)^2 +
(n/Lz)^2)`` (Morse & Ingard Sec. 9.4).
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.special import eval_legendre, spherical_jn, spherical_yn


def hankel2(n: int, x, derivative: bool = False):
    """Outgoing spherical Hankel function ``h_n^(2)(x) = j_n - i y_n`` (or its derivative)."""
    return spherical_jn(n, x, derivative) - 1j * spherical_yn(n, x, derivative)


def radiating_sphere_pressure(r, theta, *, n: int, radius: float, omega: float,
                              density: float, sound_speed: float, velocity: complex = 1.0):
    """Pressure of mode ``n`` (surface velocity ``velocity P_n(cos theta)``), Pa."""
    k = omega / sound_speed
    amp = -1j * density * sound_speed * velocity / hankel2(n, k * radius, True)
    return amp * hankel2(n, k * np.asarray(r)) * eval_legendre(n, np.cos(theta))


def radiating_sphere_power(*, n: int, radius: float, omega: float, density: float,
                           sound_speed: float, velocity: complex = 1.0) -> float:
    """Radiated power of mode ``n``, W (amplitudes, the 1/2 included)."""
    k = omega / sound_speed
    z = -1j * density * sound_speed * hankel2(n, k * radius) / hankel2(n, k * radius, True)
    return 0.5 * abs(velocity) ** 2 * z.real * 4 * np.pi * radius ** 2 / (2 * n + 1)


def pulsating_sphere_impedance(*, radius, omega, density, sound_speed) -> complex:
    """``p(a) / v_n = rho c ika / (1 + ika)``, Pa s/m."""
    ka = omega / sound_speed * radius
    return density * sound_speed * 1j * ka / (1 + 1j * ka)


def elastic_shell_response(*, inner_radius, outer_radius, omega, internal_pressure,
                           solid_density, youngs_modulus, poisson_ratio,
                           fluid_density, sound_speed):
    """Exact radial displacement ``u_r(a)`` and surface pressure ``p(a)`` of a thick
    elastic spherical shell in fluid under internal pressure. Returns ``(u_a, p_a)``."""
    e, nu = youngs_modulus, poisson_ratio
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    mu = e / (2 * (1 + nu))
    kl = omega / np.sqrt((lam + 2 * mu) / solid_density)
    a, b = outer_radius, inner_radius
    z0 = pulsating_sphere_impedance(radius=a, omega=omega, density=fluid_density,
                                    sound_speed=sound_speed)

    def funcs(r):
        u = np.array([spherical_jn(1, kl * r), spherical_yn(1, kl * r)])
        du = kl * np.array([spherical_jn(1, kl * r, True), spherical_yn(1, kl * r, True)])
        return u, (lam + 2 * mu) * du + 2 * lam * u / r

    ub, sb = funcs(b)
    ua, sa = funcs(a)
    matrix = np.array([sb, sa + 1j * omega * z0 * ua], dtype=complex)
    coef = np.linalg.solve(matrix, np.array([-internal_pressure, 0.0], dtype=complex))
    u_a = ua @ coef
    return u_a, z0 * 1j * omega * u_a


def membrane_shell_response(*, radius, thickness, omega, internal_pressure, solid_density,
                            youngs_modulus, poisson_ratio, fluid_density, sound_speed):
    """Thin-shell breathing mode: ``(u_a, p_a)`` from ``(K_m - w^2 m_s + i w z0) u = P``."""
    km = 2 * youngs_modulus * thickness / ((1 - poisson_ratio) * radius ** 2)
    z0 = pulsating_sphere_impedance(radius=radius, omega=omega, density=fluid_density,
                                    sound_speed=sound_speed)
    u = internal_pressure / (km - omega ** 2 * solid_density * thickness + 1j * omega * z0)
    return u, z0 * 1j * omega * u


def rigid_box_frequencies(lengths, sound_speed, count: int) -> np.ndarray:
    """The lowest ``count`` eigenfrequencies (Hz, with multiplicity, 0 first) of a rigid box."""
    lx, ly, lz = lengths
    vals = sorted(sound_speed / 2 * np.sqrt((l / lx) ** 2 + (m / ly) ** 2 + (n / lz) ** 2)
                  for l, m, n in itertools.product(range(8), repeat=3))
    return np.asarray(vals[:count])
