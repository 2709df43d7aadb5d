"""Total Lagrangian SPH for solids (scheme.kind = "tlsph"): the loops and the stepper.

The mathematics is in physics/total_lagrangian.py. The neighbour lists, the kernel
gradients, the correction matrices and the ghost rows are those of the reference state,
built once when the stepper is made; a step moves the particles and recomputes F from the
reference neighbourhood. Walls and the symmetry planes are mirror images of the reference
state, whose current positions, velocities and tensors follow their sources each step: a
wall is a symmetry plane, so a body in contact with it cannot leave it (for the Taylor bar,
whose face stays on the target, that is the frictionless wall). In rz the axis needs no
images: the gradient correction makes F exact for the linear fields of the axis region,
and the hoop stretch r / R keeps particles off it.

Time integration: kick-drift-kick (velocity Verlet), one force evaluation a step (the end
of one step is the start of the next). Since F is linear in the positions, dF/dt over the
step is exactly (F^{n+1} - F^n) / dt, and the energy takes the trapezoid of the stress
power with the stresses the two kicks used, so total energy is conserved to round-off in a
step (tests/test_tlsph.py). The deviatoric stress takes the Jaumann rate of the step's
velocity gradient l = dF/dt F^-1 (F at mid-step) and the material's return map at its end.

Not available: a restart (a snapshot does not hold the reference state), gases (their flow
leaves any reference neighbourhood).
"""

import time
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.neighbours import GEO_DWDR, GEO_N
from gsph_cli.core.state import BLOCK
from gsph_cli.core.stepper import Stepper
from gsph_cli.physics.eos import eos_pressure, eos_sound_speed
from gsph_cli.physics.gradient_correction import moment_inverse
from gsph_cli.physics.kernels import kernel_w
from gsph_cli.physics.plasticity import plastic_return
from gsph_cli.physics.strength import deviatoric_stress_rate, double_dot, stress_update
from gsph_cli.physics.total_lagrangian import (bulk_viscosity, det3, first_piola, hourglass_magnitude,
                                               hourglass_mismatch, inverse3, p_wave_modulus, pad_out_of_plane,
                                               smallest_stretch, velocity_gradient_of)


class Reference(NamedTuple):
    """The reference state, fixed when the stepper is made (rows: particles, then ghosts where
    marked): the volumes w (per radian in rz) and stress scales s (R in rz, 1 otherwise) and
    the correction matrices L of every row; per real particle the reference radius R (rz; a
    single 1 otherwise), density, spacing and smoothing length; per reference entry the kernel
    value W0 of the hourglass springs."""

    w: np.ndarray
    s: np.ndarray
    L: np.ndarray
    R: np.ndarray
    rho0: np.ndarray
    spacing0: np.ndarray
    h0: np.ndarray
    W0: np.ndarray


class Tensors(NamedTuple):
    """The deformation and stress of a step: F and P at its start (F0, P0) and end (rows with
    ghosts for F, SPL = s P L and the hourglass modulus), and the bulk viscosity q."""

    F0: np.ndarray
    F: np.ndarray
    P0: np.ndarray
    P: np.ndarray
    SPL: np.ndarray
    modulus: np.ndarray
    q: np.ndarray


class Springs(NamedTuple):
    """The hourglass control: Ganzenmüller's alpha, each reference entry's last spring force
    and the particles' heating rate."""

    alpha: float
    force: np.ndarray
    heating: np.ndarray


@njit(cache=True, parallel=True)
def correction_matrices(n, w, pr, d, L):
    """L_i = B_i^-T, B_i = sum_j w_j (X_j - X_i) (x) g_ij over the reference pairs (the identity
    where B_i is singular), padded to 3x3 with the identity."""
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    for blk in prange((n + BLOCK - 1) // BLOCK):
        B = np.zeros((3, 3))
        Binv = np.zeros((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            B[:, :] = 0.0
            for k in range(first[i], first[i] + count[i]):
                f = -w[nbr[k]] * geo[k, GEO_N + d] * geo[k, GEO_DWDR]  # (X_j - X_i) = -r n, g = dW/dr n
                for a in range(d):
                    for b in range(d):
                        B[a, b] += f * geo[k, GEO_N + a] * geo[k, GEO_N + b]
            moment_inverse(B, d, Binv)
            for a in range(3):
                for b in range(3):
                    L[i, a, b] = Binv[b, a] if a < d and b < d else (1.0 if a == b else 0.0)


@njit(cache=True, parallel=True)
def deformation_gradients(n, x, pr, ref, rz, F):
    """F_i = sum_j w_j (x_j - x_i) (x) L_i g_ij = G_i L_i^T, padded (pad_out_of_plane)."""
    w = ref.w
    L = ref.L
    R = ref.R
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    d = x.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        G = np.zeros((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            G[:, :] = 0.0
            for k in range(first[i], first[i] + count[i]):
                j = nbr[k]
                f = w[j] * geo[k, GEO_DWDR]
                for a in range(d):
                    dxa = f * (x[j, a] - x[i, a])
                    for b in range(d):
                        G[a, b] += dxa * geo[k, GEO_N + b]
            for a in range(d):
                for b in range(d):
                    s = 0.0
                    for c in range(d):
                        s += G[a, c] * L[i, b, c]
                    F[i, a, b] = s
            pad_out_of_plane(F[i], d, x[i, 0] / R[i] if rz else 0.0)


@njit(cache=True, inline="always")
def _in_plane_jacobian(F, d, rz):
    """det of F's d x d block: the meridian-plane or planar area or volume ratio."""
    J = det3(F)
    return J / F[2, 2] if rz else J


@njit(cache=True, parallel=True)
def stress_states(n, dt, st, mt, ref, ts, q_coef, rz, drho_dt):
    """The end of a step at every particle, from F^n (F0) and F^{n+1} (F): the Jaumann stress
    update with l = dF/dt F_mid^-1 and the return map, rho = rho0 / J, the energy's stress
    power (the trapezoid of P^n and P^{n+1}; the predictor e* = e^n + dt P^n : dF/dt / rho0
    gives the EOS its energy), p and c, the bulk viscosity, P^{n+1}, s P L for the pair forces,
    the hourglass modulus, h = h0 times the smallest stretch (the time step's spacing) and the
    density rate -rho tr l; q_i keeps the bulk viscosity. st.e holds e^n on entry."""
    L = ref.L
    s = ref.s
    rho0 = ref.rho0
    spacing0 = ref.spacing0
    h0 = ref.h0
    F0 = ts.F0
    F = ts.F
    P0 = ts.P0
    P = ts.P
    SPL = ts.SPL
    modulus = ts.modulus
    q = ts.q
    v = st.v
    rho = st.rho
    p = st.p
    c = st.c
    e = st.e
    h = st.h
    tau = st.tau
    mat = st.mat
    eps_p = st.eps_p
    w_p = st.w_p
    w_dev = st.w_dev
    mat_eos = mt.eos
    mat_par = mt.par
    strength = mt.strength
    strength_par = mt.strength_par
    shear_modulus = mt.shear_modulus
    q_linear, q_quadratic = q_coef
    d = v.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        Fd = np.zeros((3, 3))
        Fm = np.zeros((3, 3))
        Fi = np.zeros((3, 3))
        lv = np.zeros((3, 3))
        eps = np.zeros((3, 3))
        om = np.zeros((3, 3))
        rate = np.zeros((3, 3))
        t_old = np.zeros((3, 3))
        Pi = np.zeros((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            for a in range(3):
                for b in range(3):
                    Fd[a, b] = (F[i, a, b] - F0[i, a, b]) / dt
                    Fm[a, b] = 0.5 * (F[i, a, b] + F0[i, a, b])
            J_mid = inverse3(Fm, Fi)
            velocity_gradient_of(Fd, Fi, lv)
            div = lv[0, 0] + lv[1, 1] + lv[2, 2]
            k = mat[i]
            G = shear_modulus[k]
            J = det3(F[i])
            rho[i] = rho0[i] / J
            if G > 0.0:
                for a in range(3):
                    for b in range(3):
                        t_old[a, b] = tau[i, a, b]
                deviatoric_stress_rate(lv, t_old, G, eps, om, rate)
                stress_update(t_old, rate, dt, tau[i])
                d_eps_p, work = plastic_return(strength[k], strength_par[k], G, tau[i], eps_p[i], w_p[i], rho[i], dt)
                eps_p[i] += d_eps_p
                w_p[i] += work
                dev = 0.0  # the deviatoric stress power at mid-step, tau_mid : D
                for a in range(3):
                    for b in range(3):
                        dev += 0.5 * (t_old[a, b] + tau[i, a, b]) * eps[a, b]
                w_dev[i] += dt * dev * J_mid / rho0[i]
            power0 = double_dot(P0[i], Fd) / rho0[i]
            e_star = e[i] + dt * power0
            p[i] = eos_pressure(mat_eos[k], mat_par[k], rho[i], e_star)
            c[i] = eos_sound_speed(mat_eos[k], mat_par[k], rho[i], e_star, p[i])
            length = spacing0[i] * _in_plane_jacobian(F[i], d, rz) ** (1.0 / d)
            q[i] = bulk_viscosity(rho[i], c[i], length, div, q_linear, q_quadratic)
            inverse3(F[i], Fi)
            first_piola(J, tau[i], p[i] + q[i], Fi, Pi)
            for a in range(3):
                for b in range(3):
                    P[i, a, b] = Pi[a, b]
            e[i] += 0.5 * dt * (power0 + double_dot(Pi, Fd) / rho0[i])
            _scaled_stress_times_correction(Pi, L[i], s[i], SPL[i])
            modulus[i] = p_wave_modulus(rho[i], c[i], G)
            h[i] = h0[i] * smallest_stretch(F[i], d)
            drho_dt[i] = -rho[i] * div


@njit(cache=True, inline="always")
def _scaled_stress_times_correction(P, L, s, out):
    """out = s P L (3x3)."""
    for a in range(3):
        for b in range(3):
            t = 0.0
            for c in range(3):
                t += P[a, c] * L[c, b]
            out[a, b] = s * t


@njit(cache=True, parallel=True)
def current_stresses(n, st, mt, ref, ts):
    """P, s P L, the hourglass modulus and h of the state as it stands (the stress of the
    particles' tau, p and bulk viscosity q): the start of a run or of a step after the state
    was set from outside."""
    L = ref.L
    s = ref.s
    h0 = ref.h0
    F = ts.F
    P = ts.P
    SPL = ts.SPL
    modulus = ts.modulus
    q = ts.q
    rho = st.rho
    p = st.p
    c = st.c
    h = st.h
    tau = st.tau
    mat = st.mat
    shear_modulus = mt.shear_modulus
    d = st.x.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        Fi = np.zeros((3, 3))
        Pi = np.zeros((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            J = inverse3(F[i], Fi)
            first_piola(J, tau[i], p[i] + q[i], Fi, Pi)
            for a in range(3):
                for b in range(3):
                    P[i, a, b] = Pi[a, b]
            _scaled_stress_times_correction(Pi, L[i], s[i], SPL[i])
            modulus[i] = p_wave_modulus(rho[i], c[i], shear_modulus[mat[i]])
            h[i] = h0[i] * smallest_stretch(F[i], d)


@njit(cache=True, parallel=True)
def pair_forces(n, st, pr, ref, ts, springs, rz, acc, heat):
    """a_i = (sum_j w_i w_j (s_i P_i L_i + s_j P_j L_j) g_ij + hourglass - [rz] w_i P_tt e_r) / m_i
    over the reference pairs; hg[k] keeps each entry's hourglass force. With heat, e_hg[i] is
    the hourglass heating rate per unit mass, -1/2 sum_j (f_ij^n + f_ij^{n+1})/2 . (v_i - v_j)
    / m_i, at the velocities given (the mid-step ones): the work the pair springs take from
    the motion, so that total energy is kept."""
    w = ref.w
    s = ref.s
    W0 = ref.W0
    F = ts.F
    P = ts.P
    SPL = ts.SPL
    modulus = ts.modulus
    alpha = springs.alpha
    hg = springs.force
    e_hg = springs.heating
    x = st.x
    v = st.v
    m = st.m
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    d = x.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        X_ij = np.zeros(3)
        x_ij = np.zeros(3)
        f = np.zeros(3)
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            f[:] = 0.0
            heating = 0.0
            for k in range(first[i], first[i] + count[i]):
                j = nbr[k]
                dwdr = geo[k, GEO_DWDR]
                r0 = geo[k, GEO_N + d]
                ww = w[i] * w[j]
                for a in range(d):
                    t = 0.0
                    for b in range(d):
                        t += (SPL[i, a, b] + SPL[j, a, b]) * geo[k, GEO_N + b]
                    f[a] += ww * dwdr * t
                if alpha > 0.0:
                    for a in range(d):
                        X_ij[a] = -r0 * geo[k, GEO_N + a]
                        x_ij[a] = x[j, a] - x[i, a]
                    delta, r = hourglass_mismatch(F[i], F[j], X_ij, x_ij, d)
                    if r > 0.0:
                        mag = hourglass_magnitude(alpha, w[i], w[j], 0.5 * (s[i] + s[j]), W0[k],
                                                  r0, 0.5 * (modulus[i] + modulus[j]), delta)
                        for a in range(d):
                            fa = -mag * x_ij[a] / r
                            f[a] += fa
                            if heat:
                                heating -= 0.25 * (hg[k, a] + fa) * (v[i, a] - v[j, a])
                            hg[k, a] = fa
            if rz:
                f[0] -= w[i] * P[i, 2, 2]
            for a in range(d):
                acc[i, a] = f[a] / m[i]
            if heat:
                e_hg[i] = heating / m[i]


@njit(cache=True)
def reference_kernel_values(n, pr, h, kernel, d, W0):
    """W(r0, h0_ij) of every reference entry (the hourglass springs' weights)."""
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    for i in range(n):
        for k in range(first[i], first[i] + count[i]):
            W0[k] = kernel_w(kernel, geo[k, GEO_N + d], 0.5 * (h[i] + h[nbr[k]]), d)


@njit(cache=True, parallel=True)
def advance(n, dt, y, rate):
    """y += dt rate over the first n rows: a kick (v, a, dt/2) or the drift (x, v at mid-step)."""
    d = y.shape[1]
    for i in prange(n):
        for a in range(d):
            y[i, a] += dt * rate[i, a]


@njit(cache=True, parallel=True)
def add_heat(n, dt, e, e_hg):
    """e += dt (the hourglass heating)."""
    for i in prange(n):
        e[i] += dt * e_hg[i]


class TotalLagrangianStepper(Stepper):
    """Advances Particles by one kick-drift-kick step of total Lagrangian SPH (see the module
    docstring). The reference state is the particles as the stepper is made, put in cell
    order first unless `reorder` is False; later re-sorts would break the reference lists,
    so `reorder` does nothing after that. hourglass: Ganzenmüller's alpha; bulk_viscosity:
    (linear, quadratic) coefficients of q, in spacings (h0 / smoothing_factor)."""

    def __init__(self, particles, materials, scheme, boundaries=None, hourglass=0.1, bulk_viscosity=(0.06, 1.5),
                 reorder=True):
        self.alpha = float(hourglass)
        self.q_coef = (float(bulk_viscosity[0]), float(bulk_viscosity[1]))
        # The reference lists are made once: no Verlet skin (scheme.neighbour_skin) to keep.
        super().__init__(particles, materials, scheme._replace(neighbour_skin=0.0), boundaries, reorder)
        self._build_reference()

    def _allocate(self, n: int, d: int) -> None:
        self._built = False
        self._fresh = False  # the forces in rates.acc and hg belong to the state as it stands
        self.F0 = np.zeros((n, 3, 3))
        self.P0 = np.zeros((n, 3, 3))
        self.P = np.zeros((n, 3, 3))
        self.e_hg = np.zeros(n)
        self.q = np.zeros(n)  # the bulk viscosity of the last step

    def _build_reference(self) -> None:
        p, n, d = self.p, self.p.n, self.p.dimension
        b = self._buf
        m = n
        if self.boundaries is not None:
            _, m = self.boundaries.lay_out(b["x"], n, self.kappa * float(p.h.max()), self._reserve)
            for name in ("m", "h", "mat", "rho"):
                self._refresh(b[name], EXTENDED_KIND[name])
        x = b["x"]
        self.rows_used = m
        self._work("X", (d,))
        self._work("w")
        self._work("s")
        self._work("L", (3, 3))
        self._work("F", (3, 3))
        self._work("SPL", (3, 3))
        self._work("modulus")
        b = self._buf
        self.X = b["X"]
        self.X[:m] = x[:m]
        if self.rz:
            R = self.X[:, 0].copy()
            R[m:] = 1.0
            b["w"][:m] = b["m"][:m] / (b["rho"][:m] * R[:m])
            b["s"][:m] = R[:m]
        else:
            R = np.ones(1)
            b["w"][:m] = b["m"][:m] / b["rho"][:m]
            b["s"][:m] = 1.0
        self.pairs = self.lists.build(np.ascontiguousarray(x[:m]), np.ascontiguousarray(b["h"][:m]), n)
        self.pair_count = self.lists.pairs
        entries = self.pairs.nbr.shape[0]
        W0 = np.zeros(entries)
        reference_kernel_values(n, self.pairs, b["h"][:m], self.scheme.kernel, d, W0)
        correction_matrices(n, b["w"], self.pairs, d, b["L"])
        self._refresh(b["L"], "deviator")
        self.ref = Reference(b["w"], b["s"], b["L"], R, p.rho.copy(), p.h / self.scheme.smoothing_factor,
                             p.h.copy(), W0)
        self.tensors = Tensors(self.F0, b["F"], self.P0, self.P, b["SPL"], b["modulus"], self.q)
        self.springs = Springs(self.alpha, np.zeros((entries, d)), self.e_hg)
        self._built = True

    @property
    def F(self) -> np.ndarray:
        """The deformation gradients of the real particles (3x3, padded)."""
        return self._buf["F"][:self.p.n]

    def reorder(self) -> None:
        """Cell order once, before the reference lists exist; they fix the order after."""
        if not self._built:
            super().reorder()

    def refresh_eos(self) -> None:
        super().refresh_eos()
        self._fresh = False  # the state was set from outside (a start, a rolled-back step)
        self.q[:] = 0.0

    def _ghosts(self, names) -> None:
        for name in names:
            self._refresh(self._buf[name], EXTENDED_KIND.get(name, "deviator"))

    def _forces(self, st, heat: bool) -> None:
        self._ghosts(("x", "v", "F", "SPL", "modulus"))
        pair_forces(self.p.n, st, self.pairs, self.ref, self.tensors, self.springs, self.rz, self.rates.acc, heat)

    def evaluate(self) -> None:
        """F, P and the forces (rates.acc) of the state as it stands."""
        st, n = self.state(), self.p.n
        self._ghosts(("x",))
        deformation_gradients(n, st.x, self.pairs, self.ref, self.rz, self.tensors.F)
        current_stresses(n, st, self.mt, self.ref, self.tensors)
        self._ghosts(("c", "rho"))
        self._forces(st, heat=False)
        self._fresh = True

    def step(self, dt: float) -> None:
        t0 = time.perf_counter()
        st, n, ts = self.state(), self.p.n, self.tensors
        if not self._fresh:
            self.evaluate()
        self.F0[:] = ts.F[:n]
        self.P0[:] = self.P
        self.rates.v_old[:] = st.v[:n]
        advance(n, 0.5 * dt, st.v, self.rates.acc)
        advance(n, dt, st.x, st.v)
        self._ghosts(("x",))
        deformation_gradients(n, st.x, self.pairs, self.ref, self.rz, ts.F)
        stress_states(n, dt, st, self.mt, self.ref, ts, self.q_coef, self.rz, self.rates.drho_dt)
        self._ghosts(("c", "rho"))
        self._forces(st, heat=True)
        add_heat(n, dt, st.e, self.e_hg)
        advance(n, 0.5 * dt, st.v, self.rates.acc)
        t0 = self.times.add("tlsph", t0)
        self._finish(dt, t0)


# Ghost-row kinds of the stepper's buffers read at a neighbour (the rest are 3x3 tensors).
EXTENDED_KIND = {"x": "position", "v": "vector", "m": "scalar", "h": "scalar", "mat": "scalar", "rho": "scalar",
                 "c": "scalar", "modulus": "scalar"}
