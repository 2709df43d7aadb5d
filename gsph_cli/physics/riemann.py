"""Exact Riemann solver for the 1D Euler equations of ideal (polytropic) gases.

Algorithm
---------
The star-region pressure ``p*`` is the root of the pressure function
(Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*, 3rd ed.,
2009, ch. 4, eq. 4.5; van Leer 1979)::

    f(p) = f_L(p) + f_R(p) + (u_R - u_L) = 0,

where each side ``K`` uses its *own* ratio of specific heats ``gamma_K``
(shock branch eq. 4.6/4.7 with constants 4.8 for ``p > p_K``, isentropic
rarefaction branch for ``p <= p_K``).  The star velocity then follows from
eq. 4.9.  Allowing ``gamma_L != gamma_R`` is exact: the contact only requires
continuity of ``p`` and ``u``.

Initial guess: Toro's adaptive choice (section 4.3.2, ``Q_user = 2``) between
the PVRS (eq. 4.47), two-rarefaction (eq. 4.46) and two-shock (eq. 4.48)
estimates.  For unequal gammas the two-rarefaction estimate uses the mean
exponent ``z = (z_L + z_R)/2``; it is only a starting value.

Iteration: a safeguarded Newton-Raphson iteration (Toro eq. 4.44) that is
globally convergent.  ``f`` is increasing and concave in ``p`` (Toro section
4.3.1), and ``g(q) = f(exp q)`` is increasing and convex in ``q = ln p``
(``p f'(p)`` is non-decreasing on both branches).  Hence

* where ``f(p) < 0`` the ordinary Newton step never overshoots the root;
* where ``f(p) > 0`` and the relative Newton step ``d = f/(p f')`` exceeds
  1/2 (far above the root, where a Newton step in ``p`` could go negative) we
  take the Newton step in ``ln p``, ``p <- p exp(-d)``, which never
  overshoots either and stays positive; for smaller steps from above the
  ordinary Newton step is used (it overshoots by at most ``d^2 p / 2``).

Iterates are additionally kept inside the bracket ``(lo, hi)`` built from the
signs of ``f`` seen so far (a geometric-bisection step replaces any step that
leaves it because of round-off), the iteration count is bounded by
``MAX_NEWTON_ITER`` and, should that ever be exhausted, a bounded bracketing
plus geometric bisection fallback finishes the job.  The solver therefore
always returns a finite answer for finite input with ``gamma > 1``.

Tolerance: the target relative accuracy of ``p*`` is ``PRESSURE_RTOL =
1e-12``.  Newton converges quadratically with a relative-error constant of at
most 1/2 here (``|p f''/f'| <= 1`` on both branches), so the iteration stops
as soon as a step's relative size ``|dp|/p`` (Toro's CHA, eq. 4.45) is below
``NEWTON_STEP_RTOL = sqrt(PRESSURE_RTOL) = 1e-6``: the updated iterate then
has a relative error ``<= PRESSURE_RTOL / 2`` (plus round-off).  This saves
one full iteration against testing the next step against 1e-12.  It also
stops when ``|f|`` has dropped to the round-off level of its terms
(``RESIDUAL_EPS``), after which further steps only chase noise; this matters
only for extremely ill-conditioned near-vacuum states (``u_R - u_L`` within
~1e-6 of the vacuum threshold), whose ``p*`` is then accurate to
``~eps * cond`` only.  ``u*`` is eq. 4.9, linearised from the last evaluation
point to the returned ``p*`` (no extra pressure-function evaluation).

Vacuum conventions (Toro section 4.6)
-------------------------------------
* A side with ``rho <= 0`` is a vacuum state (its pressure is ignored).
  - right vacuum: ``p* = 0``, ``u* = u_L + 2 c_L/(gamma_L - 1)`` (the speed
    of the front of the rarefaction into vacuum);
  - left vacuum: ``p* = 0``, ``u* = u_R - 2 c_R/(gamma_R - 1)``;
  - both sides vacuum: ``p* = 0``, ``u* = (u_L + u_R)/2``.
* Vacuum generation: if the pressure positivity condition (eq. 4.40) fails,
  i.e. ``u_R - u_L >= 2 c_L/(gamma_L - 1) + 2 c_R/(gamma_R - 1)``, then
  ``p* = 0`` and ``u*`` is the mean of the two vacuum-front velocities
  ``u_L + 2 c_L/(gamma_L - 1)`` and ``u_R - 2 c_R/(gamma_R - 1)``.
* A negative pressure is treated as zero.  ``p = 0`` with ``rho > 0`` is a
  cold gas (``c = 0``), not a vacuum: it is fully supported (the shock branch
  with ``B_K = 0``; e.g. two colliding cold slabs give the strong-shock
  answer).

Mirror symmetry
---------------
All arithmetic is arranged so that solving the mirrored problem (swap sides,
negate velocities) yields bitwise the same ``p*`` and bitwise ``-u*``: every
left/right combination is a commutative sum or product of per-side values,
and ``u_R - u_L`` is invariant under mirroring in IEEE arithmetic.

All functions are scalar ``float64`` in/out, allocation-free and exception
free, and are meant to be called from other ``@njit`` code.
"""

import math

from numba import njit

from gsph_cli.materials.ideal_gas import ideal_gas_sound_speed

#: Target relative accuracy of p* (Toro's CHA tolerance, eq. 4.45); see
#: NEWTON_STEP_RTOL for how the stopping test achieves it.
PRESSURE_RTOL = 1.0e-12

#: Newton stops once the relative step |dp|/p is below this.  Newton
#: converges quadratically with a relative-error constant <= 1/2 here
#: (|p f''/f'| <= 1 on both branches), so the returned iterate then has a
#: relative error <= PRESSURE_RTOL / 2.
NEWTON_STEP_RTOL = math.sqrt(PRESSURE_RTOL)

#: Maximum number of (safeguarded) Newton iterations before the bisection
#: fallback takes over.  With the adaptive guess 2-6 iterations are typical.
MAX_NEWTON_ITER = 60

#: Iteration cap of the bracketing/bisection fallback (never reached in
#: practice; each bisection at least halves ln(hi/lo) or (hi - lo)).
MAX_FALLBACK_ITER = 4400

#: |f| below RESIDUAL_EPS * (|f_L| + |f_R| + |u_R - u_L|) counts as converged
#: (round-off level of the pressure function).
RESIDUAL_EPS = 8.0 * 2.220446049250313e-16

_INF = math.inf
_TINY = 1.0e-300


@njit(cache=True, error_model="numpy")
def _side_function(p, pk, sa_k, b_k, ak2, zk, inv_rhoc):
    """Pressure function f_K(p) and its derivative for one side.

    sa_k = sqrt(A_K), b_k = B_K: shock constants (Toro eq. 4.8);
    ak2 = 2 c_K/(gamma_K-1);
    zk = (gamma_K - 1)/(2 gamma_K); inv_rhoc = 1/(rho_K c_K).  p > 0.
    """
    if p > pk:
        # shock branch, Toro eq. 4.6/4.7: f = (p - p_K) sqrt(A_K/(p + B_K))
        s = p + b_k
        q = sa_k / math.sqrt(s)  # no overflow for a cold gas (B_K = 0), tiny p
        f = (p - pk) * q
        # derivative, Toro eq. 4.37: f' = q (1 - (p - p_K)/(2 (p + B_K)))
        df = q * (1.0 - 0.5 * (p - pk) / s)
    else:
        # rarefaction branch, Toro eq. 4.6/4.7:
        # f = 2c_K/(gamma_K-1) ((p/p_K)^z_K - 1); log1p keeps weak waves exact
        if p > 0.5 * pk:
            lr = math.log1p((p - pk) / pk)
        else:
            lr = math.log(p / pk)
        em = math.expm1(zk * lr)
        f = ak2 * em
        # derivative, Toro eq. 4.37: f' = (p/p_K)^(-(gamma_K+1)/(2gamma_K))/(rho_K c_K)
        df = inv_rhoc * (em + 1.0) * (pk / p)
    return f, df


@njit(cache=True, error_model="numpy")
def _total_function(p, du, pl, sal, bl, al2, zl, ivl, pr, sar, br, ar2, zr, ivr):
    fl, dfl = _side_function(p, pl, sal, bl, al2, zl, ivl)
    fr, dfr = _side_function(p, pr, sar, br, ar2, zr, ivr)
    return (fl + fr) + du, fl, fr, dfl, dfr


@njit(cache=True, error_model="numpy")
def _fallback(lo, hi, du, pl, sal, bl, al2, zl, ivl, pr, sar, br, ar2, zr, ivr):
    """Bounded bracketing + geometric bisection; returns (p, fl, fr).

    Used only if the safeguarded Newton iteration failed to converge.  On entry
    either bound may be missing (lo = 0, hi = inf).
    """
    if hi == _INF:
        # f -> +inf as p -> inf (shock branch ~ sqrt(p)): double until f > 0
        p = max(lo, _TINY)
        for _ in range(MAX_FALLBACK_ITER):
            p = 2.0 * p
            f, fl, fr, dfl, dfr = _total_function(
                p, du, pl, sal, bl, al2, zl, ivl, pr, sar, br, ar2, zr, ivr)
            if f >= 0.0 or p == _INF:
                break
            lo = p
        hi = p
    if lo <= 0.0:
        # f(0+) < 0 whenever no vacuum forms: halve until f < 0 (or underflow)
        p = hi
        for _ in range(MAX_FALLBACK_ITER):
            p = 0.5 * p
            if p <= _TINY:
                p = 0.0
                break
            f, fl, fr, dfl, dfr = _total_function(
                p, du, pl, sal, bl, al2, zl, ivl, pr, sar, br, ar2, zr, ivr)
            if f <= 0.0:
                break
            hi = p
        lo = p
    for _ in range(MAX_FALLBACK_ITER):
        if lo > 0.0:
            p = math.sqrt(lo) * math.sqrt(hi)
        else:
            p = 0.5 * hi
        if not (p > lo and p < hi) or hi - lo <= PRESSURE_RTOL * hi:
            break
        f, fl, fr, dfl, dfr = _total_function(
            p, du, pl, sal, bl, al2, zl, ivl, pr, sar, br, ar2, zr, ivr)
        if f == 0.0:
            break
        if f < 0.0:
            lo = p
        else:
            hi = p
    p = 0.5 * (lo + hi)
    if not p > 0.0:
        p = _TINY
    f, fl, fr, dfl, dfr = _total_function(
        p, du, pl, sal, bl, al2, zl, ivl, pr, sar, br, ar2, zr, ivr)
    return p, fl, fr


@njit(cache=True, error_model="numpy")
def exact_ideal_gas_diag(rho_l, u_l, p_l, gamma_l, rho_r, u_r, p_r, gamma_r):
    """Like :func:`exact_ideal_gas` but returns ``(p*, u*, n_iter)``.

    ``n_iter`` is the number of pressure-function evaluations of the Newton
    stage; 0 for the closed-form vacuum cases; ``MAX_NEWTON_ITER + 1`` if the
    bisection fallback was needed.
    """
    # vacuum input states (Toro section 4.6): the rarefaction into vacuum
    # has its front at the escape speed u_K +- 2 c_K/(gamma_K - 1)
    if p_l < 0.0:
        p_l = 0.0
    if p_r < 0.0:
        p_r = 0.0
    vac_l = not rho_l > 0.0
    vac_r = not rho_r > 0.0
    if vac_l and vac_r:
        return 0.0, 0.5 * (u_l + u_r), 0
    if vac_r:
        return 0.0, u_l + 2.0 * ideal_gas_sound_speed(rho_l, p_l, gamma_l) / (gamma_l - 1.0), 0
    if vac_l:
        return 0.0, u_r - 2.0 * ideal_gas_sound_speed(rho_r, p_r, gamma_r) / (gamma_r - 1.0), 0

    c_l = ideal_gas_sound_speed(rho_l, p_l, gamma_l)
    c_r = ideal_gas_sound_speed(rho_r, p_r, gamma_r)
    al2 = 2.0 * c_l / (gamma_l - 1.0)
    ar2 = 2.0 * c_r / (gamma_r - 1.0)
    du = u_r - u_l

    # pressure positivity condition, Toro eq. 4.40; vacuum generated if it fails
    if du >= al2 + ar2:
        return 0.0, 0.5 * ((u_l + al2) + (u_r - ar2)), 0

    # shock constants A_K = 2/((gamma+1) rho_K), B_K = (gamma-1)/(gamma+1) p_K (Toro eq. 4.8)
    a_l = 2.0 / ((gamma_l + 1.0) * rho_l)
    a_r = 2.0 / ((gamma_r + 1.0) * rho_r)
    b_l = (gamma_l - 1.0) / (gamma_l + 1.0) * p_l
    b_r = (gamma_r - 1.0) / (gamma_r + 1.0) * p_r
    z_l = (gamma_l - 1.0) / (2.0 * gamma_l)
    z_r = (gamma_r - 1.0) / (2.0 * gamma_r)
    sa_l = math.sqrt(a_l)
    sa_r = math.sqrt(a_r)
    # 1/(rho c) only enters the rarefaction branch, which needs p_K > 0 (c_K > 0)
    iv_l = 1.0 / (rho_l * c_l) if c_l > 0.0 else 0.0
    iv_r = 1.0 / (rho_r * c_r) if c_r > 0.0 else 0.0

    # ---- initial guess: Toro's adaptive scheme, section 4.3.2 -------------
    # PVRS, Toro eq. 4.47
    p_pv = 0.5 * (p_l + p_r) - 0.125 * du * (rho_l + rho_r) * (c_l + c_r)
    if p_pv < 0.0:
        p_pv = 0.0
    p_min = min(p_l, p_r)
    p_max = max(p_l, p_r)
    if p_max <= 2.0 * p_min and p_pv >= p_min and p_pv <= p_max:
        p = p_pv
    elif p_pv < p_min:
        # two-rarefaction, Toro eq. 4.46 (mean exponent if gamma_L != gamma_R)
        zm = 0.5 * (z_l + z_r)
        den = al2 * math.exp(-zm * math.log(p_l)) + ar2 * math.exp(-zm * math.log(p_r))
        p = math.exp(math.log((al2 + ar2 - du) / den) / zm)
    else:
        # two-shock, Toro eq. 4.48 with g_K = sqrt(A_K/(p0 + B_K)), p0 = p_PV
        g_l = sa_l / math.sqrt(p_pv + b_l)
        g_r = sa_r / math.sqrt(p_pv + b_r)
        p = ((g_l * p_l + g_r * p_r) - du) / (g_l + g_r)
    if not (p > 0.0 and p < _INF):
        # degenerate (cold gas) data: strong-shock estimate, always > 0 here
        sq = sa_l + sa_r
        p = 0.5 * (p_l + p_r) + (du / sq) * (du / sq)
        if not p > 0.0:
            p = _TINY

    # ---- safeguarded Newton iteration (see module docstring) ---------------
    lo = 0.0
    hi = _INF
    for it in range(1, MAX_NEWTON_ITER + 1):
        f, fl, fr, dfl, dfr = _total_function(
            p, du, p_l, sa_l, b_l, al2, z_l, iv_l, p_r, sa_r, b_r, ar2, z_r, iv_r)
        df = dfl + dfr
        if abs(f) <= RESIDUAL_EPS * ((abs(fl) + abs(fr)) + abs(du)):
            # converged to round-off of f
            return p, 0.5 * (u_l + u_r) + 0.5 * (fr - fl), it
        # relative Newton step, Toro eq. 4.44: p_new = p - f/f' = p (1 - d)
        d = f / (p * df)
        if f < 0.0:
            lo = p
            # from below: never overshoots (f concave)
            p_new = p - f / df
        else:
            hi = p
            if d > 0.5:
                # large step from above: Newton step in ln p instead, never
                # overshoots (f(e^q) convex) and stays positive
                p_new = p * math.exp(-d)
            else:
                p_new = p - f / df
        if abs(d) <= NEWTON_STEP_RTOL:
            # quadratic convergence: the relative error of p_new is
            # <= 0.5 d^2 <= PRESSURE_RTOL/2 (cf. Toro's CHA test, eq. 4.45).
            # u* from Toro eq. 4.9, linearised from p to p_new.
            corr = (dfr - dfl) * (p_new - p)
            if not abs(corr) < _INF:
                # f' overflows only for p* ~ 1e-308 (deep near-vacuum)
                corr = 0.0
            return p_new, 0.5 * (u_l + u_r) + 0.5 * ((fr - fl) + corr), it
        if not (p_new > lo and p_new < hi):
            # round-off pushed the step out of the bracket: geometric bisection
            if lo > 0.0 and hi < _INF:
                p_new = math.sqrt(lo) * math.sqrt(hi)
            elif hi < _INF:
                p_new = 0.5 * hi
            else:
                p_new = 2.0 * lo
        p = p_new

    p, fl, fr = _fallback(lo, hi, du, p_l, sa_l, b_l, al2, z_l, iv_l,
                          p_r, sa_r, b_r, ar2, z_r, iv_r)
    return p, 0.5 * (u_l + u_r) + 0.5 * (fr - fl), MAX_NEWTON_ITER + 1


@njit(cache=True, error_model="numpy")
def exact_ideal_gas(rho_l, u_l, p_l, gamma_l, rho_r, u_r, p_r, gamma_r):
    """Exact star state ``(p_star, u_star)`` of the ideal-gas Riemann problem.

    Each side may have its own ``gamma`` (> 1).  See the module docstring for
    the algorithm, the tolerance (:data:`PRESSURE_RTOL`) and the vacuum
    conventions (``p_star = 0`` whenever a vacuum is present or generated).
    """
    p, u, _ = exact_ideal_gas_diag(rho_l, u_l, p_l, gamma_l, rho_r, u_r, p_r, gamma_r)
    return p, u
