"""Kernel-gradient correction (Randles & Libersky 1996; Bonet & Lok 1999).

The SPH gradient of eq (21), sum_j V_j (Q_j - Q_i) grad_i W_ij, is exact for a linear field
only when the discrete moment M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij is the identity. On
a lattice it is not (M4 at h = 1.2 dx in 1D: 1.022), and near free surfaces it is far from it.
An overestimated gradient over-shoots the MUSCL states, and the Riemann solver then
anti-dissipates (a standing elastic wave gains energy at a rate that falls only as h).
Multiplying by M_i^-1 makes the gradient exact for linear fields; a particle whose moment is
singular (too few neighbours, e.g. an isolated one) keeps the plain gradient.
"""

from numba import njit

# A moment whose determinant is below this fraction of the product of its diagonal is taken as
# singular (its particle has neighbours on one line or plane only).
_SINGULAR = 1e-3


@njit(cache=True, inline="always")
def moment_inverse(m, d, out):
    """out = m^-1 for a d x d moment (d <= 3); the identity if m is near singular. Returns
    whether m was inverted."""
    for a in range(d):
        for b in range(d):
            out[a, b] = 1.0 if a == b else 0.0
    if d == 1:
        if abs(m[0, 0]) > _SINGULAR:
            out[0, 0] = 1.0 / m[0, 0]
            return True
        return False
    if d == 2:
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        if not abs(det) > _SINGULAR * abs(m[0, 0] * m[1, 1]):
            return False
        out[0, 0] = m[1, 1] / det
        out[0, 1] = -m[0, 1] / det
        out[1, 0] = -m[1, 0] / det
        out[1, 1] = m[0, 0] / det
        return True
    c00 = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    c01 = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    c02 = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    det = m[0, 0] * c00 + m[0, 1] * c01 + m[0, 2] * c02
    if not abs(det) > _SINGULAR * abs(m[0, 0] * m[1, 1] * m[2, 2]):
        return False
    out[0, 0] = c00 / det
    out[1, 0] = c01 / det
    out[2, 0] = c02 / det
    out[0, 1] = (m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]) / det
    out[1, 1] = (m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]) / det
    out[2, 1] = (m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]) / det
    out[0, 2] = (m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]) / det
    out[1, 2] = (m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]) / det
    out[2, 2] = (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]) / det
    return True
