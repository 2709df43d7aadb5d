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
