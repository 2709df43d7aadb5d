"""The energy budget (gsph_cli.analysis.energy) in history.csv and summary.json: the parts add
up as the scheme sums them, the plastic work is the integral of Y d eps_p, and the second-order
update dissipates far less than the paper's first order on the copper Taylor bar."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from gsph_cli.cli import main
from gsph_cli.output import read_snapshot

# The paper's 2D iron Taylor bar (perfectly plastic, Y = 0.6 GPa), coarse: 19 x 63 particles.
BAR = Path(__file__).resolve().parent.parent / "decks" / "taylor_bar_gsph.toml"
COARSE = ["bodies.*.spacing=0.4e-3", "case.t_end=10e-6", "output.every=10e-6", 'output.formats=["hdf5"]']


def _run(tmp_path, overrides, name):
    """gsph run of the coarse bar: its folder and its summary.json."""
    out = tmp_path / name
    args = ["run", "--quiet", "--threads", "1", "--out", str(out)]
    for item in COARSE + overrides:
        args += ["--set", item]
    assert main(args + [str(BAR)]) == 0
    return out, json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("budget")
    return {"hancock": _run(tmp, ["scheme.reconstruction=2", "scheme.time_integration=hancock"], "hancock"),
            "paper o1": _run(tmp, ["scheme.reconstruction=1", "scheme.time_integration=euler"], "o1")}


def test_history_parts_add_up(runs):
    out, _ = runs["hancock"]
    rows = list(csv.DictReader((out / "history.csv").open()))
    first = {k: float(v) for k, v in rows[0].items()}
    for row in rows[1:]:
        r = {k: float(v) for k, v in row.items()}
        assert r["total_energy"] == pytest.approx(r["kinetic_energy"] + r["internal_energy"], rel=1e-14)
        rest = (r["internal_energy"] - first["internal_energy"]) - r["plastic_work"] - r["elastic_shear_energy"]
        assert r["numerical_dissipation"] == pytest.approx(rest, abs=1e-12 * first["total_energy"])
    assert float(rows[-1]["plastic_work"]) > 0.2 * first["total_energy"]  # 10 us: the bar still moves


def test_summary_budget_adds_up(runs):
    f = runs["hancock"][1]["energy_budget"]["fractions"]
    gained = f["internal"] - 0.0  # the bar starts cold
    assert f["kinetic"] + f["internal"] == pytest.approx(1.0, abs=1e-12)
    assert f["plastic_work"] + f["elastic_shear_energy"] + f["numerical_dissipation"] == pytest.approx(gained, abs=1e-12)
    assert f["deviatoric_work"] + f["hydrodynamic_heat"] == pytest.approx(gained, abs=1e-12)


def test_plastic_work_is_the_integral_of_the_flow_stress(runs):
    """Perfect plasticity: sum m Y eps_p / rho, with the final rho (which moves by well under 1%
    in the bar)."""
    out, summary = runs["hancock"]
    f = read_snapshot(sorted(out.glob("snap_*.h5"))[-1])["fields"]
    eps = f["plastic_strain"]
    closed = np.sum(f["mass"] * 0.6e9 * eps / f["density"])
    assert summary["energy_budget"]["plastic_work"] == pytest.approx(closed, rel=1e-2)


def test_second_order_dissipates_far_less(runs):
    """The numerical dissipation, a share of the initial energy: the paper's first order
    against second order in space and time (measured 0.26 and 0.042 at 10 us). It fails with
    the paper's first-order update in place of "hancock"."""
    high = runs["paper o1"][1]["energy_budget"]["fractions"]["numerical_dissipation"]
    low = runs["hancock"][1]["energy_budget"]["fractions"]["numerical_dissipation"]
    assert 0.0 < low < high / 3.0


def test_energy_parts_are_the_plain_sums_on_any_thread_count():
    """The jitted one-pass sums against the definitions, over several blocks, a gas and a
    solid mixed (the gas's tau carries no shear energy), the same bits on 1 and 2 threads."""
    import numba

    from gsph_cli.analysis.energy import energy_parts
    from gsph_cli.core.state import BLOCK, Particles

    rng = np.random.default_rng(7)
    n, d = 2 * BLOCK + 37, 3
    tau = rng.normal(size=(n, 3, 3)) * 1e8
    tau = 0.5 * (tau + tau.transpose(0, 2, 1))
    p = Particles(x=rng.random((n, d)), v=rng.normal(size=(n, d)) * 100.0, rho=rng.uniform(1e3, 9e3, n),
                  e=rng.uniform(0.0, 1e5, n), h=np.full(n, 1e-3), m=rng.uniform(1e-6, 2e-6, n),
                  p=np.zeros(n), c=np.ones(n), mat=rng.integers(0, 2, n).astype(np.int32),
                  body=np.zeros(n, np.int32), pid=np.arange(n, dtype=np.int64), h0=np.full(n, 1e-3), tau=tau,
                  eps_p=np.zeros(n), w_p=rng.uniform(0.0, 1e3, n), w_dev=rng.uniform(-10.0, 10.0, n))
    g_of = np.array([0.0, 45e9])  # material 0 a gas, 1 a solid
    g = g_of[p.mat]
    solid = g > 0.0
    want = (0.5 * np.sum(p.m * (p.v ** 2).sum(axis=1)), np.sum(p.m * p.e), np.sum(p.m * p.w_p),
            np.sum((p.m * (tau ** 2).sum(axis=(1, 2)))[solid] / (4.0 * g[solid] * p.rho[solid])),
            np.sum(p.m * p.w_dev))
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = energy_parts(p, g_of)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = energy_parts(p, g_of)
    finally:
        numba.set_num_threads(threads)
    assert one == two
    np.testing.assert_allclose(one, want, rtol=1e-13)
    assert want[3] > 0.0 and abs(want[3] - np.sum(p.m * (tau ** 2).sum(axis=(1, 2)) / (4.0 * 45e9 * p.rho))) > 0.1 * want[3]
