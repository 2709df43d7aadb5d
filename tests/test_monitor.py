"""Probes and observables over time: observables.csv beside history.csv."""

from pathlib import Path

import numpy as np
import pytest

from gsph_cli.cli import main

REPO = Path(__file__).resolve().parents[1]
# the cubic lattice: 25 rows of 1 mm cells (the fitted one, the default, pitches 25.4 mm / 25)
BAR = ["--set", "bodies.0.spacing=1e-3", "--set", "bodies.0.lattice=cubic", "--set", "case.t_end=6e-6",
       "--set", "output.every=3e-6"]
MONITOR = """
[[probes]]
name = "face"
point = [0.0, 0.5e-3]
fields = ["pressure", "velocity"]

[[probes]]
name = "outside"
point = [0.0, 0.1]

[observables]
names = ["bar_length", "face_radius", "wall_force", "max_pressure"]
"""


@pytest.fixture(scope="module")
def bar_rows(tmp_path_factory):
    folder = tmp_path_factory.mktemp("monitor")
    deck = folder / "bar.toml"
    deck.write_text((REPO / "decks" / "taylor_bar_gsph.toml").read_text() + MONITOR)
    assert main(["run", "--quiet", "--out", str(folder / "run"), *BAR, str(deck)]) == 0
    rows = np.genfromtxt(folder / "run" / "observables.csv", delimiter=",", names=True)
    history = np.genfromtxt(folder / "run" / "history.csv", delimiter=",", names=True)
    return rows, history


def test_a_row_per_step_with_named_columns(bar_rows):
    rows, history = bar_rows
    assert rows.dtype.names == ("time", "step", "facepressure", "facevelocity_x", "facevelocity_y",
                                "outsidepressure", "bar_lengthbar", "face_radiusbar", "wall_force_x",
                                "wall_force_y", "max_pressurebar")
    np.testing.assert_array_equal(rows["step"], history["step"])


def test_the_bar_shortens_its_face_widens_and_the_wall_pushes_back(bar_rows):
    rows, _ = bar_rows
    assert rows["bar_lengthbar"][0] == pytest.approx(25e-3)  # 25 rows of 1 mm cells
    assert rows["bar_lengthbar"][-1] < rows["bar_lengthbar"][0] - 6e-6 * 150
    assert rows["face_radiusbar"][-1] > rows["face_radiusbar"][0]
    assert np.all(rows["wall_force_y"][1:] >= 0) and rows["wall_force_y"][1:].max() > 0
    assert np.isnan(rows["outsidepressure"]).all()  # no particle covers that point


def test_the_probe_sees_the_impact_pressure(bar_rows):
    rows, _ = bar_rows
    assert np.nanmax(rows["facepressure"]) > 1e9  # the 1D estimate is 6.3 GPa, elastic precursor aside
    assert np.nanmax(rows["facepressure"]) <= rows["max_pressurebar"].max() * (1 + 1e-9)


def test_every_n_steps_and_the_last(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    small_deck.write_text(small_deck.read_text() + '\n[observables]\nnames = ["max_pressure"]\nevery_steps = 7\n')
    assert main(["run", "--quiet", str(small_deck)]) == 0
    steps = np.genfromtxt(tmp_path / "out" / "observables.csv", delimiter=",", names=True)["step"]
    last = np.genfromtxt(tmp_path / "out" / "history.csv", delimiter=",", names=True)["step"][-1]
    assert list(steps[:-1]) == list(range(0, int(last), 7)) and steps[-1] == last


def test_restart_continues_the_rows(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    small_deck.write_text(small_deck.read_text() + '\n[observables]\nnames = ["min_pressure"]\n')
    assert main(["run", "--quiet", str(small_deck)]) == 0
    whole = (tmp_path / "out" / "observables.csv").read_text()
    assert main(["run", "--quiet", "--restart", "out/snap_00001.h5", str(small_deck)]) == 0
    assert (tmp_path / "out" / "observables.csv").read_text() == whole


@pytest.mark.parametrize("text, expected", [
    ('[observables]\nnames = ["wall_force"]', "observables.names: wall_force needs [[walls]]"),
    ('[observables]\nnames = ["face_radius"]', "observables.names: face_radius needs case.dimension 2 or 3"),
    ('[observables]\nnames = ["bar_lenght"]', "observables.names:"),
    ('[[probes]]\npoint = [0.0, 1.0]', "probes.0.point: must have 1 component"),
    ('[[probes]]\npoint = [0.0]\nfields = ["presure"]', "probes.0.fields:"),
])
def test_bad_monitor_keys_are_named(small_deck, text, expected, capsys):
    small_deck.write_text(small_deck.read_text() + "\n" + text + "\n")
    assert main(["check", str(small_deck)]) == 2
    assert expected in capsys.readouterr().err
