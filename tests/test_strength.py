"""Strength physics of the deviatoric stage: Jaumann rate (eq 31), stress update (eq 32),
von Mises radial return, longitudinal wave speed. Tolerances are round-off or scale with dt."""

import math

import numpy as np
import pytest
from numba import njit

from gsph_cli.physics.strength import (
    cauchy_stress,
    deviatoric_stress_rate,
    double_dot,
    j2,
    jaumann_stress_rate,
    longitudinal_wave_speed,
    strain_and_spin_rates,
    stress_update,
    von_mises_stress,
)
from gsph_cli.materials.von_mises import flow_stress, radial_return

G_IRON = 80e9
Y_IRON = 0.6e9


def _rotation_z(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _spin_z(w):
    """L of a rigid anticlockwise rotation about z at rate w: v = (-w y, w x, 0)."""
    return np.array([[0.0, -w, 0.0], [w, 0.0, 0.0], [0.0, 0.0, 0.0]])


def _deviator(a):
    a = 0.5 * (a + a.T)
    return a - np.trace(a) / 3.0 * np.eye(3)


# A general pre-stress (all components non-zero, distinct eigenvalues, trace zero).
TAU0 = _deviator(np.array([[3.0, 1.0, 0.5], [1.0, -1.0, 0.2], [0.5, 0.2, -2.0]])) * 1e8


def _rate(L, tau, G=G_IRON):
    eps, om, out = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    deviatoric_stress_rate(L, tau, G, eps, om, out)
    return out


# --- strain rate and spin ---------------------------------------------------------------


def test_strain_and_spin_split_and_sign():
    rng = np.random.default_rng(1)
    L = rng.normal(size=(3, 3))
    eps, om = np.empty((3, 3)), np.empty((3, 3))
    strain_and_spin_rates(L, eps, om)
    np.testing.assert_array_equal(eps, eps.T)
    np.testing.assert_array_equal(om, -om.T)
    np.testing.assert_allclose(eps + om, L, rtol=0, atol=1e-15)
    # Sign convention: omega = (L - L^T)/2, so an anticlockwise rigid rotation has
    # omega_yx = +w and no strain rate.
    strain_and_spin_rates(_spin_z(2.5), eps, om)
    assert om[1, 0] == 2.5 and om[0, 1] == -2.5
    np.testing.assert_array_equal(eps, np.zeros((3, 3)))


# --- objectivity --------------------------------------------------------------------------


def _integrate_euler(L, tau0, theta, w, n):
    """The scheme's own update: n steps of eq (32) with the eq (31) rate."""
    dt = theta / w / n
    tau = tau0.copy()
    eps, om, td = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for _ in range(n):
        deviatoric_stress_rate(L, tau, G_IRON, eps, om, td)
        stress_update(tau, td, dt, tau)
    return tau


def _integrate_rk4(omega, tau0, theta, w, n):
    dt = theta / w / n
    zero = np.zeros((3, 3))
    tau = tau0.copy()

    def f(t):
        out = np.empty((3, 3))
        jaumann_stress_rate(t, zero, omega, G_IRON, out)
        return out

    for _ in range(n):
        k1 = f(tau)
        k2 = f(tau + 0.5 * dt * k1)
        k3 = f(tau + 0.5 * dt * k2)
        k4 = f(tau + dt * k3)
        tau = tau + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return tau


def test_rigid_rotation_turns_stress_with_body_rk4():
    w, theta = 3.0, 2.0  # 2 rad: R tau0 R^T and R^T tau0 R differ by O(|tau0|)
    R = _rotation_z(theta)
    expected = R @ TAU0 @ R.T
    counter = R.T @ TAU0 @ R
    scale = np.abs(TAU0).max()
    assert np.abs(expected - counter).max() > 0.5 * scale
    omega = np.empty((3, 3))
    strain_and_spin_rates(_spin_z(w), np.empty((3, 3)), omega)
    errors = []
    for n in (100, 200):
        tau = _integrate_rk4(omega, TAU0, theta, w, n)
        errors.append(np.abs(tau - expected).max() / scale)
    # RK4 global error ~ (2 w dt)^4 theta: 1e-7 at n = 100, and fourth order.
    assert errors[0] < 2e-7
    assert 12.0 < errors[0] / errors[1] < 20.0
    # A sign slip in the spin terms is the same as integrating with omega^T: it ends at
    # the counter-rotated R^T tau0 R, far outside the tolerance above.
    slipped = _integrate_rk4(np.ascontiguousarray(omega.T), TAU0, theta, w, 100)
    assert np.abs(slipped - counter).max() / scale < 2e-7
    assert np.abs(slipped - expected).max() / scale > 0.5


def test_rigid_rotation_forward_euler_invariants_first_order():
    """Eqs (31)-(32) as the scheme uses them (explicit step): invariants and tensor O(dt)."""
    w, theta = 3.0, 2.0
    L = _spin_z(w)
    R = _rotation_z(theta)
    expected = R @ TAU0 @ R.T
    scale = np.abs(TAU0).max()
    tt0, det0 = double_dot(TAU0, TAU0), np.linalg.det(TAU0)
    err_tt, err_det, err_tau = [], [], []
    for n in (400, 800):
        dt = theta / w / n
        tau = _integrate_euler(L, TAU0, theta, w, n)
        assert abs(np.trace(tau)) < 1e-14 * scale  # round-off
        np.testing.assert_array_equal(tau, tau.T)
        rel_tt = (double_dot(tau, tau) - tt0) / tt0
        rel_det = (np.linalg.det(tau) - det0) / abs(det0)
        # Explicit Euler amplifies a component turning at angular rate 2w by
        # sqrt(1 + (2 w dt)^2) per step: tau:tau grows by at most exp(4 w theta dt) - 1,
        # det (cubic) by 3/2 of that.
        assert 0.0 < rel_tt <= math.expm1(4.0 * w * dt * theta)
        assert abs(rel_det) <= 1.5 * math.expm1(4.0 * w * dt * theta)
        err_tt.append(rel_tt)
        err_det.append(abs(rel_det))
        err_tau.append(np.abs(tau - expected).max() / scale)
        assert err_tau[-1] < 2.0 * w * dt * theta  # first order in dt
    for e in (err_tt, err_det, err_tau):
        assert 1.9 < e[0] / e[1] < 2.1


def test_jaumann_spin_terms_hand_value():
    """tau0 = diag(s, -s, 0) under anticlockwise spin w: d/dt (R tau0 R^T) = 2 s w in xy."""
    s, w = 2e8, 5.0
    tau = np.diag([s, -s, 0.0])
    td = _rate(_spin_z(w), tau)
    expected = np.zeros((3, 3))
    expected[0, 1] = expected[1, 0] = 2.0 * s * w
    np.testing.assert_allclose(td, expected, rtol=0, atol=1e-15 * s * w)


# --- elastic rates ------------------------------------------------------------------------


def test_uniaxial_strain_rate():
    e = 1.3e4
    L = np.zeros((3, 3))
    L[0, 0] = e
    td = _rate(L, np.zeros((3, 3)))
    expected = 2.0 * G_IRON * e * np.diag([2.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0])
    np.testing.assert_allclose(td, expected, rtol=0, atol=1e-15 * G_IRON * e)


def test_pure_shear_rate():
    g = 7.0e3
    L = np.zeros((3, 3))
    L[0, 1] = L[1, 0] = g
    td = _rate(L, np.zeros((3, 3)))
    expected = np.zeros((3, 3))
    expected[0, 1] = expected[1, 0] = 2.0 * G_IRON * g
    np.testing.assert_allclose(td, expected, rtol=0, atol=1e-15 * G_IRON * g)


def test_rate_trace_free_and_symmetric_general():
    rng = np.random.default_rng(7)
    for _ in range(20):
        L = rng.normal(size=(3, 3)) * 1e4
        tau = _deviator(rng.normal(size=(3, 3))) * 1e8
        td = _rate(L, tau)
        size = G_IRON * np.abs(L).max() + np.abs(tau).max() * np.abs(L).max()
        assert abs(np.trace(td)) < 1e-14 * size
        np.testing.assert_allclose(td, td.T, rtol=0, atol=1e-14 * size)
        # and it is the Jaumann rate 2G dev(D) + W tau - tau W
        D, W = 0.5 * (L + L.T), 0.5 * (L - L.T)
        ref = 2.0 * G_IRON * _deviator(D) + W @ tau - tau @ W
        np.testing.assert_allclose(td, ref, rtol=0, atol=1e-14 * size)


# --- plane strain -------------------------------------------------------------------------


def test_plane_strain_compression_carries_tau_zz():
    e, dt = -2.0e4, 1e-8  # 2D uniaxial compression: only L_xx
    L = np.zeros((3, 3))
    L[0, 0] = e
    tau = np.zeros((3, 3))
    stress_update(tau, _rate(L, tau), dt, tau)
    a = 2.0 * G_IRON * e * dt
    assert tau[2, 2] == pytest.approx(-a / 3.0, rel=1e-14)
    assert tau[2, 2] != 0.0
    # J2 with the full 3x3 block = a^2 (4/9 + 1/9 + 1/9)/2 = a^2/3; the 2x2 block alone
    # would give a^2 (4/9 + 1/9)/2 = 5 a^2 / 18 -- a different number.
    j2_full = j2(tau)
    j2_block = 0.5 * float(np.sum(tau[:2, :2] ** 2))
    assert j2_full == pytest.approx(a * a / 3.0, rel=1e-14)
    assert j2_block == pytest.approx(5.0 * a * a / 18.0, rel=1e-14)
    assert j2_full / j2_block == pytest.approx(6.0 / 5.0, rel=1e-14)
    # sigma_eq is the uniaxial-strain value |tau_xx - tau_yy| = 2G |e| dt
    assert von_mises_stress(tau) == pytest.approx(abs(a), rel=1e-14)


# --- invariants, update, eq 27 -----------------------------------------------------------


def test_invariants_hand_values():
    tau = np.diag([2.0, -1.0, -1.0]) * 1e8
    assert j2(tau) == pytest.approx(3e16, rel=1e-15)
    assert von_mises_stress(tau) == pytest.approx(3e8, rel=1e-15)  # uniaxial: |s1 - s2|
    shear = np.zeros((3, 3))
    shear[0, 1] = shear[1, 0] = 1e8
    assert von_mises_stress(shear) == pytest.approx(math.sqrt(3.0) * 1e8, rel=1e-15)


def test_stress_update_symmetric_trace_free_in_place():
    rng = np.random.default_rng(3)
    tau = _deviator(rng.normal(size=(3, 3))) * 1e8
    td = rng.normal(size=(3, 3)) * 1e15  # not symmetric, not trace-free
    dt = 1e-8
    out = np.empty((3, 3))
    stress_update(tau, td, dt, out)
    np.testing.assert_array_equal(out, out.T)
    assert abs(np.trace(out)) < 1e-15 * np.abs(out).max() * 4
    np.testing.assert_allclose(out, tau + dt * _deviator(td), rtol=0, atol=1e-15 * 1e8 * 4)
    inplace = tau.copy()
    stress_update(inplace, td, dt, inplace)
    np.testing.assert_array_equal(inplace, out)


def test_cauchy_stress():
    tau = TAU0.copy()
    out = np.empty((3, 3))
    cauchy_stress(tau, 3e9, out)
    np.testing.assert_array_equal(out, TAU0 - 3e9 * np.eye(3))


# --- radial return ------------------------------------------------------------------------


def test_radial_return_perfectly_plastic():
    tau = TAU0 * (2.0 * Y_IRON / von_mises_stress(TAU0))  # sigma_eq = 2Y
    before = tau.copy()
    d = radial_return(tau, Y_IRON, G_IRON, 0.0)
    assert von_mises_stress(tau) <= Y_IRON * (1.0 + 4e-16)
    assert von_mises_stress(tau) == pytest.approx(Y_IRON, rel=1e-15)
    np.testing.assert_allclose(tau, 0.5 * before, rtol=0, atol=1e-15 * np.abs(before).max())
    np.testing.assert_allclose(
        tau / np.linalg.norm(tau), before / np.linalg.norm(before), rtol=0, atol=1e-15
    )
    assert d == pytest.approx(Y_IRON / (3.0 * G_IRON), rel=1e-14)


def test_radial_return_elastic_untouched():
    tau = TAU0 * (0.9 * Y_IRON / von_mises_stress(TAU0))
    before = tau.copy()
    assert radial_return(tau, Y_IRON, G_IRON, 0.0) == 0.0
    assert radial_return(tau, Y_IRON, G_IRON, 5e9) == 0.0
    np.testing.assert_array_equal(tau, before)


def test_radial_return_linear_hardening_closed_form():
    H, eps_p = 2.0e9, 0.05
    y = flow_stress(Y_IRON, H, eps_p)
    assert y == Y_IRON + H * eps_p
    trial = 1.7 * y
    tau = TAU0 * (trial / von_mises_stress(TAU0))
    before = tau.copy()
    d = radial_return(tau, y, G_IRON, H)
    assert d > 0.0
    assert d == pytest.approx((trial - y) / (3.0 * G_IRON + H), rel=1e-14)
    assert von_mises_stress(tau) == pytest.approx(flow_stress(Y_IRON, H, eps_p + d), rel=1e-14)
    # elastic predictor minus plastic corrector: sigma_eq = trial - 3G d_eps_p
    assert von_mises_stress(tau) == pytest.approx(trial - 3.0 * G_IRON * d, rel=1e-14)
    np.testing.assert_allclose(
        tau / np.linalg.norm(tau), before / np.linalg.norm(before), rtol=0, atol=1e-15
    )


@pytest.mark.parametrize("H", [0.0, 8e9])
def test_uniaxial_strain_loading_history(H):
    """Eqs (31)-(32) + return along uniaxial strain: exact against the analytic history.

    Before yield sigma_eq = 2G eps; after, sigma_eq = 2G eps - 3G eps_p = Y0 + H eps_p,
    so eps_p = (2G eps - Y0)/(3G + H); unloading is elastic.
    """
    G, y0, rate, dt = G_IRON, Y_IRON, 1e5, 1e-9  # d eps = 1e-4 per step
    L = np.zeros((3, 3))
    L[0, 0] = rate
    tau, eps_p, eps = np.zeros((3, 3)), 0.0, 0.0
    e_s, o_s, td = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    plastic_steps = 0
    for k in range(1, 101):
        deviatoric_stress_rate(L, tau, G, e_s, o_s, td)
        stress_update(tau, td, dt, tau)
        eps_p += radial_return(tau, flow_stress(y0, H, eps_p), G, H)
        eps = k * rate * dt
        seq = von_mises_stress(tau)
        if 2.0 * G * eps <= y0:
            assert eps_p == 0.0
            assert seq == pytest.approx(2.0 * G * eps, rel=1e-12)
        else:
            plastic_steps += 1
            assert eps_p == pytest.approx((2.0 * G * eps - y0) / (3.0 * G + H), rel=1e-12)
            assert seq == pytest.approx(y0 + H * eps_p, rel=1e-12)
        np.testing.assert_allclose(
            tau, seq * np.diag([2.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0]), rtol=0, atol=1e-12 * seq
        )
    assert plastic_steps > 50
    # Elastic unloading over a strain range smaller than 2Y/(2G): eps_p frozen.
    y_now, eps_p_now, eps_top = von_mises_stress(tau), eps_p, eps
    L[0, 0] = -rate
    for k in range(1, 21):
        deviatoric_stress_rate(L, tau, G, e_s, o_s, td)
        stress_update(tau, td, dt, tau)
        assert radial_return(tau, flow_stress(y0, H, eps_p), G, H) == 0.0
        unload = k * rate * dt
        assert tau[0, 0] - tau[1, 1] == pytest.approx(y_now - 2.0 * G * unload, rel=1e-11)
    assert eps_p == eps_p_now and eps_top > 0.0


# --- wave speed ---------------------------------------------------------------------------


def test_longitudinal_wave_speed_iron():
    rho, c0 = 7850.0, 3630.0
    K = rho * c0 * c0
    expected = math.sqrt((K + 4.0 * G_IRON / 3.0) / rho)
    assert longitudinal_wave_speed(rho, c0, G_IRON) == pytest.approx(expected, rel=1e-15)
    assert longitudinal_wave_speed(rho, c0, G_IRON) == pytest.approx(5173.49, abs=0.01)
    assert longitudinal_wave_speed(rho, c0, 0.0) == c0


# --- use from a jitted particle loop on views of an (N, 3, 3) array ----------------------


@njit
def _particle_loop(L, tau, eps_p, G, y0, H, dt):
    eps, om, td = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for i in range(tau.shape[0]):
        deviatoric_stress_rate(L[i], tau[i], G, eps, om, td)
        stress_update(tau[i], td, dt, tau[i])
        eps_p[i] += radial_return(tau[i], flow_stress(y0, H, eps_p[i]), G, H)


def test_functions_on_particle_views_in_jitted_loop():
    n = 4
    L = np.zeros((n, 3, 3))
    L[:, 0, 0] = np.array([1e4, 1e6, 1e7, 1e8])  # last two yield in one step of 1e-9 s
    tau, eps_p = np.zeros((n, 3, 3)), np.zeros(n)
    _particle_loop(L, tau, eps_p, G_IRON, Y_IRON, 0.0, 1e-9)
    for i in range(n):
        strain = L[i, 0, 0] * 1e-9
        seq = min(2.0 * G_IRON * strain, Y_IRON)
        assert von_mises_stress(tau[i]) == pytest.approx(seq, rel=1e-13)
        d_eps_p = max(2.0 * G_IRON * strain - Y_IRON, 0.0) / (3.0 * G_IRON)
        assert eps_p[i] == pytest.approx(d_eps_p, rel=1e-13, abs=0.0)
    assert eps_p[1] == 0.0 and eps_p[2] > 0.0
