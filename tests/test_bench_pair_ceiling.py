"""tools/bench_pair_ceiling.py: the bare gather visits every entry of every list and sums
what it reads at i and j (else its rate is not the ceiling of a pair loop)."""

import importlib.util
from pathlib import Path

import numpy as np

TOOL = Path(__file__).resolve().parents[1] / "tools" / "bench_pair_ceiling.py"


def _tool():
    spec = importlib.util.spec_from_file_location("bench_pair_ceiling", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_bare_gather_sums_every_entry():
    rng = np.random.default_rng(3)
    n, d, rows = 30, 2, 40  # rows n.. are ghosts, read at j only
    v, rho, p, c, vol = rng.random((rows, d)), rng.random(rows), rng.random(rows), rng.random(rows), rng.random(rows)
    mat = rng.integers(0, 3, rows)
    count = rng.integers(0, 7, n)
    first = np.concatenate([[0], np.cumsum(count)[:-1]]) + 5  # with a gap before the first list
    nbr = rng.integers(0, rows, first[-1] + count[-1]).astype(np.int32)
    geo = rng.random((nbr.shape[0], 2 + d))
    acc, de, drho = np.zeros((n, d)), np.zeros(n), np.zeros(n)
    _tool()._kernels()(n, v, rho, p, c, vol, mat, first, count, nbr, geo, acc, de, drho)
    for i in range(n):
        a0 = a1 = s_e = s_r = 0.0
        for e in range(first[i], first[i] + count[i]):
            j = nbr[e]
            w = vol[j] * geo[e, 0]
            a0 += w * (p[j] + p[i]) * geo[e, 2]
            a1 += w * (v[j, 1] - rho[i]) * geo[e, 3]
            s_e += w * (v[j, 0] - v[i, 0]) * (c[j] + c[i])
            s_r += w * (rho[j] - rho[i]) * (mat[j] - mat[i] + vol[i])
        np.testing.assert_allclose([acc[i, 0], acc[i, 1], de[i], drho[i]], [a0, a1, s_e, s_r], rtol=1e-13, atol=0)
