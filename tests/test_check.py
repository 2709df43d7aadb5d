"""gsph check describes the case and estimates its steps and wall time from a trial of its first
steps through the run loop."""

import re
import shutil
from pathlib import Path

import pytest

from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.cli import main
from gsph_cli.runner.estimate import snapshot_count

DECKS = Path(__file__).resolve().parent.parent / "decks"


def test_check_describes_the_model(tmp_path, capsys):
    deck = tmp_path / "sod.toml"
    shutil.copy(DECKS / "sod.toml", deck)
    assert main(["check", "--set", "case.t_end=0.01", str(deck)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    for part in ("geometry 1D cartesian", "stages: hydrodynamic only", "materials: gas (ideal_gas)",
                 "ghost layers: 2 wall(s)"):
        assert part in out


def test_check_estimates_steps_and_wall_time_of_the_run(tmp_path, capsys):
    """Sod's tube with a snapshot in three formats every 25 steps, so that writing costs about
    as much as stepping: the estimate of steps (the dt the trial ends with; the first dt alone
    said 263 against 1106) and of the wall time after compiling (setup, stepping and output:
    stepping alone is half of it) within 1.5x of the run that follows in this process, on the
    thread count the run uses. Another process's load moves both alike; a burst of it between
    the two is given one more try."""
    deck = tmp_path / "sod.toml"
    shutil.copy(DECKS / "sod.toml", deck)
    sets = ["--set", "output.every_steps=25", "--set", 'output.formats = ["hdf5", "xdmf", "vtu"]']
    for attempt in range(2):
        assert main(["check", *sets, str(deck)]) == 0
        out = " ".join(capsys.readouterr().out.split())
        found = re.search(r"about ([0-9.e+]+) steps and ([0-9.e+]+) s on (\d+) thread\(s\)", out)
        steps, seconds, threads = float(found[1]), float(found[2]), int(found[3])
        assert main(["run", "--quiet", "--overwrite", "--out", str(tmp_path / "run"), *sets, str(deck)]) == 0
        summary = RunReader(tmp_path / "run").summary()
        wall = summary["wall_seconds"]
        actual = wall["setup"] + wall["stepping"] + wall["output"]
        assert threads == summary["threads"] == 1  # 800 particles: one thread, as gsph run chooses
        assert summary["steps"] / 1.5 < steps < 1.5 * summary["steps"]
        assert wall["output"] > 0.3 * actual  # the output is a real share of the run
        if actual / 1.5 < seconds < 1.5 * actual:
            break
    else:
        pytest.fail(f"estimated {seconds:g} s, the run took {actual:g} s")


def test_snapshot_count_follows_the_cadences():
    # t_end 0.2 every 0.05: the initial state, 0.05, 0.1, 0.15 and the final one; every 25 of 110 steps adds 4.
    assert snapshot_count(0.2, 0.05, 0, 110) == 5
    assert snapshot_count(0.2, 0.05, 25, 110) == 9
    assert snapshot_count(0.2, 0.0, 0, 110) == 2
    assert snapshot_count(0.2, 0.07, 0, 110) == 4  # 0.07, 0.14


def test_check_names_an_rz_solid_and_its_stages(tmp_path, capsys):
    deck = tmp_path / "bar.toml"
    shutil.copy(DECKS / "taylor_bar_copper_rz.toml", deck)
    assert main(["check", "--set", "bodies.*.spacing=0.8e-3", str(deck)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "geometry axisymmetric (r, z)" in out and "time integration hancock" in out
    assert "stages: hydrodynamic + deviatoric (strength)" in out and "the axis mirror" in out
    assert "copper (mie_gruneisen, von_mises)" in out
