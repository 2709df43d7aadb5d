"""Smoothing kernels W(r, h) and dW/dr in 1, 2 and 3 dimensions.

Each kernel is selected in the hot loops by a small integer code; every kernel is
normalised so that it integrates to exactly 1 over its support in its dimension
(tests/test_kernels.py checks this numerically). q = r / h.
"""

import math

from numba import njit

GAUSSIAN = 0
M4 = 1
QUADRATIC = 2
WENDLAND_C2 = 3

KERNEL_CODES = {"gaussian": GAUSSIAN, "m4": M4, "quadratic": QUADRATIC, "wendland_c2": WENDLAND_C2}

# Support radius kappa (W = 0 for q >= kappa). The Gaussian is truncated at q = 3.
SUPPORT = {GAUSSIAN: 3.0, M4: 2.0, QUADRATIC: 2.0, WENDLAND_C2: 2.0}

_GAUSS_CUT = 3.0
# Fraction of the untruncated Gaussian's mass inside q < 3, per dimension: the
# truncated kernel is renormalised by it so that it integrates to 1.
_GAUSS_INSIDE = (
    math.erf(_GAUSS_CUT),
    1.0 - math.exp(-_GAUSS_CUT**2),
    math.erf(_GAUSS_CUT) - 2.0 * _GAUSS_CUT / math.sqrt(math.pi) * math.exp(-_GAUSS_CUT**2),
)
_GAUSS_SIGMA = tuple(math.pi ** (-0.5 * d) / _GAUSS_INSIDE[d - 1] for d in (1, 2, 3))
_M4_SIGMA = (2.0 / 3.0, 10.0 / (7.0 * math.pi), 1.0 / math.pi)
_QUAD_SIGMA = (1.0, 2.0 / math.pi, 5.0 / (4.0 * math.pi))  # Johnson, Stryk & Beissel 1996
_WEND_SIGMA = (5.0 / 8.0, 7.0 / (4.0 * math.pi), 21.0 / (16.0 * math.pi))


@njit(cache=True, inline="always")
def _sigma(code, d):
    if code == GAUSSIAN:
        return _GAUSS_SIGMA[d - 1]
    if code == M4:
        return _M4_SIGMA[d - 1]
    if code == QUADRATIC:
        return _QUAD_SIGMA[d - 1]
    return _WEND_SIGMA[d - 1]


@njit(cache=True)
def support_radius(code):
    """kappa: the kernel vanishes for r >= kappa * h."""
    if code == GAUSSIAN:
        return _GAUSS_CUT
    return 2.0


@njit(cache=True)
def kernel_w(code, r, h, d):
    """W(r, h) in d dimensions."""
    q = r / h
    s = _sigma(code, d) / h**d
    if code == GAUSSIAN:
        return s * math.exp(-q * q) if q < _GAUSS_CUT else 0.0
    if code == M4:
        # Both pieces, then a select: q is random from pair to pair, a branch mispredicts.
        t = 2.0 - q
        inner = s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        outer = s * 0.25 * t * t * t
        w = inner if q < 1.0 else outer
    elif code == QUADRATIC:
        w = s * (0.1875 * q * q - 0.75 * q + 0.75)
    else:
        # Wendland C2: the 1D form differs from the 2D/3D one.
        t = 1.0 - 0.5 * q
        w = s * t * t * t * (1.5 * q + 1.0) if d == 1 else s * t * t * t * t * (2.0 * q + 1.0)
    return w if q < 2.0 else 0.0


@njit(cache=True)
def kernel_dwdr(code, r, h, d):
    """dW/dr at (r, h) in d dimensions (<= 0 for every kernel here)."""
    h_inv = 1.0 / h  # one division per pair in the neighbour search; the rest products
    q = r * h_inv
    s = _sigma(code, d) * h_inv * h_inv
    if d > 1:
        s *= h_inv
    if d > 2:
        s *= h_inv
    if code == GAUSSIAN:
        return -2.0 * q * s * math.exp(-q * q) if q < _GAUSS_CUT else 0.0
    if code == M4:
        t = 2.0 - q
        inner = s * (-3.0 * q + 2.25 * q * q)
        outer = -0.75 * s * t * t
        dw = inner if q < 1.0 else outer  # a select, as in kernel_w
    elif code == QUADRATIC:
        dw = s * (0.375 * q - 0.75)
    else:
        t = 1.0 - 0.5 * q
        # 1D: d/dq [t^3 (1.5 q + 1)] = -1.5 t^2 (1.5 q + 1) + 1.5 t^3 = -3 q t^2
        # 2D/3D: d/dq [t^4 (2 q + 1)] = -2 t^3 (2 q + 1) + 2 t^4 = -5 q t^3
        dw = -3.0 * s * q * t * t if d == 1 else -5.0 * s * q * t * t * t
    return dw if q < 2.0 else 0.0
