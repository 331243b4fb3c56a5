"""The PML's coordinate map and the interpolation of its one non-affine factor.

The layer is the map ``x~ = x + beta Sigma(rho) e_r`` (:mod:`vibroacoustic.physics.acoustics`)
with ``rho`` the element-wise linear interpolant of the nodal radii. Its tensor ``Lambda =
det J J^-1 J^-T`` and ``det J`` are assembled from the real fields of
:meth:`PMLProfile.map_weights`; here they are compared with the same quantities computed
from a central-difference Jacobian of the map itself, on a straight-sided tetrahedron that
crosses the layer obliquely (``grad rho`` not along ``e_r``): exact up to the difference
step, ``O(h^2) ~ 1e-9`` relative. The interpolant of ``1 / (1 + beta q)`` is checked
against its tolerance on frequencies and ``q`` values it was not fitted on.
"""

from __future__ import annotations

import numpy as np
import pytest

from vibroacoustic.physics.acoustics import PMLProfile, StretchInterpolant

R, L, C = 0.2, 0.1, 1500.0


def _tetrahedron():
    """Vertices at radii 0.21 .. 0.29, tilted against the radial direction."""
    return np.array([[0.21, 0.0, 0.0], [0.25, 0.07, 0.01], [0.23, -0.02, 0.09],
                     [0.27, 0.05, -0.1]]).T


def _rho_linear(vertices):
    """The linear interpolant of the vertex radii: ``rho(x) = a + g . x``."""
    radii = np.linalg.norm(vertices, axis=0)
    system = np.vstack([np.ones(4), vertices]).T
    coef = np.linalg.solve(system, radii)
    return lambda x: coef[0] + coef[1:] @ x, coef[1:]


@pytest.mark.parametrize("sublayers", [None, 3])
@pytest.mark.parametrize("omega", [2 * np.pi * 10.0, 2 * np.pi * 700.0])
def test_map_weights_give_the_jacobian_of_one_map(sublayers, omega):
    """Lambda and det J from the weights equal those of the finite-difference Jacobian
    of x -> x + beta Sigma(rho(x)) e_r at interior points (relative 1e-6: the difference
    step 1e-6 m gives ~1e-9; sub-layer edges are avoided by the points chosen)."""
    prof = PMLProfile(R, L, C, sublayers=sublayers)
    beta = prof.alpha / prof.stretch_frequency(omega)
    vertices = _tetrahedron()
    rho, grad_rho = _rho_linear(vertices)

    def mapped(x):
        r = np.linalg.norm(x)
        return x + beta * prof.integrated_sigma(rho(x)) * x / r

    bary = np.array([[0.25, 0.25, 0.25, 0.25], [0.4, 0.3, 0.2, 0.1], [0.1, 0.2, 0.6, 0.1]])
    for lam in bary:
        x = vertices @ lam
        if sublayers is not None:
            edges = prof.sublayer_edges
            assert np.min(np.abs(edges - rho(x))) > 1e-4
        step = 1e-6
        jac = np.column_stack([(mapped(x + step * e) - mapped(x - step * e)) / (2 * step)
                               for e in np.eye(3)])
        det = np.linalg.det(jac)
        lam_fd = det * np.linalg.inv(jac) @ np.linalg.inv(jac).T
        w = prof.map_weights(x[:, None], np.array([rho(x)]), grad_rho[:, None])
        e = w.rhat[:, 0]
        proj = np.eye(3) - np.outer(e, e)
        tau, q = w.tau[0], w.q[0]
        det_w = (1 + beta * tau) ** 2 * (1 + beta * q)
        lam_w = ((1 + beta * q) * proj
                 - beta * (np.outer(w.cross[:, 0], e) + np.outer(e, w.cross[:, 0]))
                 + (1 + 2 * beta * tau + beta ** 2 * w.radial2[0]) / (1 + beta * q)
                 * np.outer(e, e))
        assert abs(det_w - det) < 1e-6 * abs(det)
        assert np.abs(lam_w - lam_fd).max() < 1e-6 * np.abs(lam_fd).max()
        # the textbook tensor at rho (e_r and rho are not one map here) differs by far more
        s = 1 + beta * prof.sigma(np.array([rho(x)]))[0]
        s_t = 1 + beta * tau
        textbook = s * proj + s_t ** 2 / s * np.outer(e, e)
        assert np.abs(textbook - lam_fd).max() > 1e-3 * np.abs(lam_fd).max()


@pytest.mark.parametrize("q_max_over_scale, shift", [(12.0, 1.0), (60.0, 1.0), (12.0, 0.0)])
def test_stretch_interpolant_meets_its_tolerance_off_its_fitting_grid(q_max_over_scale, shift):
    """max |z / (z + q) - sum_k L_k(q) z / (z + q_k)| <= 1.5 tol on 2000 random
    (q, omega) pairs, omega up to 1e4 z_0, q down to -0.5 z_0 (fitted on a 400 x 240 grid;
    1.5 allows for points between the grid's)."""
    scale = 3000.0
    tol = 1e-7
    interp = StretchInterpolant.fit(-0.5 * scale, q_max_over_scale * scale, shift * scale,
                                    scale, tol)
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.5 * scale, q_max_over_scale * scale, 2000)
    lowest = 0.0 if shift else scale
    omega = lowest + scale * 10 ** rng.uniform(-3, 4, 2000)
    z = shift * scale + 1j * omega
    approx = np.sum(interp.weights(q) * (z / (z[None, :] + interp.nodes[:, None])), axis=0)
    assert np.abs(approx - z / (z + q)).max() <= 1.5 * tol
    assert interp.max_error <= tol


def test_a_folding_map_is_refused():
    """q <= -0.9 z_0 would make 1 + beta q vanish near omega = 0: the map folds."""
    with pytest.raises(ValueError, match="folds"):
        StretchInterpolant.fit(-0.95, 10.0, 1.0, 1.0, 1e-6)


def test_profile_integrates_to_the_absorption():
    """Sigma(R + L) / c = absorption for the continuous and piecewise profiles."""
    for sub in (None, 1, 4):
        prof = PMLProfile(R, L, C, absorption=3.5, sublayers=sub)
        assert prof.attenuation_nepers() == pytest.approx(3.5, rel=1e-12)


def test_weighted_radial_form_equals_the_form_assembly():
    """The PML's many-weight radial assembly equals scikit-fem's assembly of
    ``radial_stiffness_form`` with the same weight (round-off, 1e-13 relative)."""
    from skfem import Basis, ElementTetP2, MeshTet

    from vibroacoustic.physics.acoustics import radial_stiffness_form
    from vibroacoustic.system.acoustic import _WeightedRadialForm

    mesh = MeshTet.init_tensor(*(np.linspace(0.2, 0.3, 4),) * 3)
    basis = Basis(mesh, ElementTetP2(), intorder=4)
    x = np.asarray(basis.global_coordinates())
    rhat = x / np.linalg.norm(x, axis=0)
    weight = np.cos(40 * x[0]) + x[1] ** 2
    reference = radial_stiffness_form.assemble(basis, weight=weight, rhat=rhat)
    fast = _WeightedRadialForm(basis, rhat).assemble(weight)
    assert abs(fast - reference).max() < 1e-13 * abs(reference).max()
