"""Kernel-gradient correction (physics/gradient_correction.py): the inverse moment, and the
corrected SPH gradient exact for a linear field on a disordered lattice."""

import numpy as np
import pytest

from gsph_cli.core.hydro import Gradients, correct_gradients, sph_gradients
from gsph_cli.core.neighbours import NeighbourSearch
from gsph_cli.core.state import State
from gsph_cli.physics.gradient_correction import moment_inverse
from gsph_cli.physics.kernels import KERNEL_CODES, support_radius


@pytest.mark.parametrize("d", [1, 2, 3])
def test_moment_inverse_inverts_and_refuses_singular(d):
    rng = np.random.default_rng(d)
    m = np.eye(3)
    m[:d, :d] = np.eye(d) + 0.3 * rng.standard_normal((d, d))
    out = np.empty((3, 3))
    assert moment_inverse(m, d, out)
    assert np.allclose(out[:d, :d] @ m[:d, :d], np.eye(d), atol=1e-12)
    singular = np.zeros((3, 3))
    singular[0, 0] = 1.0  # neighbours on one line only
    assert moment_inverse(singular, d, out) == (d == 1)
    if d > 1:
        assert np.array_equal(out[:d, :d], np.eye(d))  # the plain gradient is kept


def test_corrected_gradient_is_exact_for_a_linear_field():
    """2D lattice jittered by 20% of a spacing, M4 at h = 1.2 dx: the plain gradient of
    rho = 2 + 3x - 5y is off by percents, the corrected one exact to round-off (interior)."""
    rng = np.random.default_rng(7)
    dx = 0.1
    g = (np.arange(20) + 0.5) * dx
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    x += 0.2 * dx * rng.uniform(-1, 1, x.shape)
    n = len(x)
    h = np.full(n, 1.2 * dx)
    kernel = KERNEL_CODES["m4"]
    pairs = NeighbourSearch(2, support_radius(kernel), kernel).build(x, h, n)
    rho = 2.0 + 3.0 * x[:, 0] - 5.0 * x[:, 1]
    z = np.zeros(n)
    st = State(x, np.zeros((n, 2)), rho, rho.copy(), z, z, h, np.zeros(n, np.int32), np.zeros((n, 3, 3)),
               np.full(n, dx * dx), z[:1], z, z, z, z)
    grads = Gradients(np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2, 2)))
    minv = np.zeros((n, 2, 2))
    sph_gradients(n, st, pairs, True, minv, grads)
    inner = np.all((x > 0.4) & (x < 1.6), axis=1)
    assert np.abs(grads[0][inner] - [3.0, -5.0]).max() > 0.05  # plain: the lattice's error
    correct_gradients(n, minv, grads)
    assert np.abs(grads[0][inner] - [3.0, -5.0]).max() < 1e-10
    assert np.abs(grads[1][inner] - [3.0, -5.0]).max() < 1e-10
