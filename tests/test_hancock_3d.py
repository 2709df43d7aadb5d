"""The 3D pieces of time_integration = "hancock" against closed forms: the half-step stress
(half_step_stress: eqs 31-32 over dt/2 and the trial return), the deviator divergence of the
half-step velocity (deviator_divergence) and the half-step states (half_step_states), and the
half-step stress of an axisymmetric flow in 3D against the same flow in (r, z), where the hoop
slot is tau[2, 2]. Each would fail with a component in the wrong slot or a factor lost."""

import numpy as np

from gsph_cli.core.deviatoric import deviator_divergence, half_step_stress
from gsph_cli.core.hydro import Gradients, HalfStep, half_step_states
from gsph_cli.core.neighbours import GEO_DWDR, GEO_N, NeighbourSearch
from gsph_cli.core.state import Materials, State
from gsph_cli.materials.mie_gruneisen import CODE as MIE_GRUNEISEN
from gsph_cli.materials.von_mises import CODE as VON_MISES
from gsph_cli.physics.kernels import KERNEL_CODES, support_radius

G, Y0, H = 43.33e9, 400e6, 100e6  # copper (decks/taylor_bar_copper_*.toml)
RHO = 8930.0


def _materials() -> Materials:
    par = np.zeros((1, 4))
    par[0] = (RHO, 3815.0, 1.49, 2.0)
    spar = np.zeros((1, 2))
    spar[0] = (Y0, H)
    return Materials(np.array([MIE_GRUNEISEN]), par, np.array([VON_MISES]), spar, np.array([G]))


def _state(x: np.ndarray, v: np.ndarray, tau: np.ndarray, eps_p: np.ndarray, dx: float) -> State:
    n, d = x.shape
    z = np.zeros(n)
    return State(x, v, np.full(n, RHO), np.full(n, 1e8), np.full(n, 3815.0), np.full(n, RHO * dx ** d),
                 np.full(n, 1.2 * dx), np.zeros(n, np.int32), tau, np.full(n, dx ** d), np.abs(x[:, 0]), z,
                 eps_p, z.copy(), z.copy())


def _dev(a: np.ndarray) -> np.ndarray:
    return a - np.trace(a) / 3.0 * np.eye(3)


def test_half_step_stress_3d_elastic_and_returned():
    """tau_h = tau + (dt/2) 2G dev(D) for a symmetric L (no spin) with every component set;
    beyond the yield surface the trial return scales it onto Y0 + H (eps_p + de), de = (s_eq -
    Y) / (3G + H), with eps_p itself untouched."""
    L = np.array([[-3.0, 1.0, 0.5], [1.0, 2.0, -0.7], [0.5, -0.7, -1.5]]) * 1e4  # 1/s, symmetric
    tau0 = _dev(np.array([[1.0, 0.2, -0.3], [0.2, -0.4, 0.1], [-0.3, 0.1, 0.6]])) * 5e7
    x = np.zeros((2, 3))
    st = _state(x, np.zeros((2, 3)), np.stack([tau0, tau0]), np.array([0.0, 0.1]), 1e-3)
    out = np.zeros((2, 3, 3))
    for dt, yielded in ((1e-9, False), (4e-6, True)):
        half_step_stress(2, np.stack([L, L]), st, _materials(), dt, False, out)
        trial = tau0 + 0.5 * dt * 2.0 * G * _dev(L)
        seq = np.sqrt(1.5 * np.sum(trial * trial))
        for i, eps in enumerate(st.eps_p):
            y = Y0 + H * eps
            assert (seq > y) == yielded
            want = trial if seq <= y else trial * (y + H * (seq - y) / (3 * G + H)) / seq
            assert np.allclose(out[i], want, rtol=1e-12, atol=1e-3)
    assert np.array_equal(st.eps_p, [0.0, 0.1]) and not st.w_p.any()


def test_half_step_stress_axisymmetric_flow_3d_equals_rz():
    """The flow v = (a r, b z) (radial expansion, axial compression): in 3D at phi = 0, L =
    diag(a, a, b) with y the hoop direction; in rz, L = diag(a, b) and L_tt = v_r / r = a. The
    half-step stress must be the same tensor with the hoop slot moved (3D y <-> rz [2, 2])."""
    a, b, dt, r = 2e4, -4e4, 2e-8, 3e-3
    tau0_3d = np.diag([1e7, 3e7, -4e7])  # (r, theta, z)
    tau0_rz = np.diag([1e7, -4e7, 3e7])  # (r, z, theta)
    st3 = _state(np.array([[r, 0.0, 1e-3]]), np.array([[a * r, 0.0, b * 1e-3]]), tau0_3d[None].copy(),
                 np.zeros(1), 1e-3)
    strz = _state(np.array([[r, 1e-3]]), np.array([[a * r, b * 1e-3]]), tau0_rz[None].copy(), np.zeros(1), 1e-3)
    out3, outrz = np.zeros((1, 3, 3)), np.zeros((1, 3, 3))
    half_step_stress(1, np.diag([a, a, b])[None], st3, _materials(), dt, False, out3)
    half_step_stress(1, np.diag([a, b])[None], strz, _materials(), dt, True, outrz)
    perm = [0, 2, 1]
    assert np.allclose(out3[0][np.ix_(perm, perm)], outrz[0], rtol=1e-13, atol=1e-3)
    assert np.allclose(out3[0], tau0_3d + dt * G * _dev(np.diag([a, a, b])), rtol=1e-13, atol=1e-3)


def _lattice(k: int, dx: float) -> np.ndarray:
    g = (np.arange(k) + 0.5) * dx
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)


def test_deviator_divergence_3d_linear_field():
    """tau_ab(x) = T0_ab + T_abc x_c, every component linear in every coordinate: the sum
    (1/rho_i) sum_j V_j (tau_j - tau_i) . grad_i W_ij equals (1/rho) T_abc M_cb exactly, with
    M_cb = sum_j V_j (x_j - x_i)_c (grad_i W_ij)_b the sum's own moment (computed here from the
    pairs), and the true div tau / rho to the lattice's gradient factor in the interior."""
    rng = np.random.default_rng(3)
    dx = 1e-3
    x = _lattice(9, dx)
    n = len(x)
    t3 = rng.standard_normal((3, 3, 3)) * 1e11  # Pa/m
    t3 = 0.5 * (t3 + t3.transpose(1, 0, 2))  # symmetric in (a, b)
    tau = np.einsum("abc,ic->iab", t3, x) + rng.standard_normal((3, 3)) * 1e6
    kernel = KERNEL_CODES["m4"]
    pairs = NeighbourSearch(3, support_radius(kernel), kernel).build(x, np.full(n, 1.2 * dx), n)
    vol = np.full(n, dx ** 3)
    acc = np.zeros((n, 3))
    deviator_divergence(n, np.full(n, RHO), vol, pairs, tau, acc)
    m = np.zeros((n, 3, 3))
    for i in range(n):
        ks = range(pairs.first[i], pairs.first[i] + pairs.count[i])
        for k in ks:
            j = pairs.nbr[k]
            nvec = pairs.geo[k, GEO_N:GEO_N + 3]
            grad_w = pairs.geo[k, GEO_DWDR] * nvec
            m[i] += vol[j] * np.outer(-pairs.geo[k, GEO_N + 3] * nvec, grad_w)
    want = np.einsum("abc,icb->ia", t3, m) / RHO
    assert np.allclose(acc, want, rtol=1e-10, atol=1e-9 * np.abs(want).max())
    inner = np.all((x > 2.5 * dx) & (x < 6.5 * dx), axis=1)
    exact = np.einsum("abb->a", t3) / RHO
    assert np.abs(acc[inner] - exact).max() < 0.05 * np.abs(exact).max()


def test_half_step_states_3d():
    """rho_h = rho - (dt/2) rho div v, P_h = P - (dt/2) rho c^2 div v, v_h = v + (dt/2) (a_dev -
    grad P / rho) with div v = tr(grad v), per particle from given gradients."""
    n, dt = 3, 1e-8
    rng = np.random.default_rng(5)
    x = rng.standard_normal((n, 3))
    v = rng.standard_normal((n, 3)) * 100
    st = _state(x, v, np.zeros((n, 3, 3)), np.zeros(n), 1e-3)
    gv = rng.standard_normal((n, 3, 3)) * 1e4
    gp = rng.standard_normal((n, 3)) * 1e12
    acc_dev = rng.standard_normal((n, 3)) * 1e6
    hs = HalfStep(np.zeros(n), np.zeros(n), np.zeros((n, 3)))
    half_step_states(n, dt, st, Gradients(np.zeros((n, 3)), gp, gv), acc_dev, False, hs)
    div = np.einsum("iaa->i", gv)
    assert np.allclose(hs.rho, RHO * (1 - 0.5 * dt * div), rtol=1e-14)
    assert np.allclose(hs.p, 1e8 - 0.5 * dt * RHO * 3815.0 ** 2 * div, rtol=1e-12)
    assert np.allclose(hs.v, v + 0.5 * dt * (acc_dev - gp / RHO), rtol=1e-13)
