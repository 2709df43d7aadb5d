"""gsph check describes the case and estimates its steps and wall time from a trial of its first
steps through the run loop."""

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.cli import main
from gsph_cli.runner import estimate
from gsph_cli.runner.estimate import PREVIEW_COARSENING, PREVIEW_SECONDS, preview_coarsening, snapshot_count, steps_after

DECKS = Path(__file__).resolve().parent.parent / "decks"


def test_check_describes_the_model(tmp_path, capsys):
    deck = tmp_path / "sod.toml"
    shutil.copy(DECKS / "sod.toml", deck)
    assert main(["check", "--set", "case.t_end=0.01", str(deck)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    for part in ("geometry 1D cartesian", "stages: hydrodynamic only", "materials: gas (ideal_gas)",
                 "ghost layers: 2 wall(s)", "pair lists: a new search every step"):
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
    assert "pair lists: kept between searches, Verlet skin 0.1 of the support" in out


def test_steps_after_follow_the_preview_dt_in_proportion():
    """A preview at twice the spacing whose dt halves at t = 1 (0.02 until then, 0.01 after,
    to t = 2): a run at dt0 = 0.01 at t0 = 0.5 has 0.5 / 0.01 + 1 / 0.005 = 250 steps left."""
    t = np.concatenate([np.arange(1, 51) * 0.02, 1.0 + np.arange(1, 101) * 0.01])
    dt = np.diff(t, prepend=0.0)
    assert steps_after(t, dt, 0.5, 0.01) == pytest.approx(250.0)


def test_preview_coarsening_keeps_the_preview_short():
    assert preview_coarsening(1.0, 2) == PREVIEW_COARSENING
    # Cost ~ spacing^-(d + 1): 81 PREVIEW_SECONDS of 3D stepping are previewed at 3x.
    assert preview_coarsening(81 * PREVIEW_SECONDS, 3) == pytest.approx(3.0)


SLAB = """
[case]
name = "slab"
dimension = 1
t_end = 0.3

[scheme]
riemann = "exact"
reconstruction = 1
kernel = "gaussian"

[materials.gas]
eos = { kind = "ideal_gas", gamma = 1.4 }

[[bodies]]
name = "slab"
material = "gas"
shape = { kind = "box", min = [0.1], max = [0.6] }
spacing = 0.005
density = 1.0
pressure = 0.007142857142857143  # c0 = 0.1
velocity = [-1.0]

[[walls]]
point = [0.0]
normal = [1.0]

[output]
dir = "out"
every = 0.0
"""


def test_estimate_sees_the_time_step_fall_after_the_trial(tmp_path, monkeypatch):
    """A gas slab at u = 10 c0 flies to a wall for 0.1 and is stopped by it: behind the
    reflected shock (Rankine-Hugoniot: shock Mach M with M - 1/M = (gamma + 1) u / (2 c0)) the
    gas is 5.8 times as dense and 5.4 times as hot in c, and the CFL step falls from
    cfl h / (c0 + u) to cfl h (rho0 / rho1) / c1, 0.35 of it, long after a 20-step trial. The
    estimate follows the preview to within 10% of that count; the trial's dt alone says half."""
    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck

    monkeypatch.setattr(estimate, "TRIAL_SECONDS", 0.0)  # the 20 steps only
    path = tmp_path / "slab.toml"
    path.write_text(SLAB)
    deck = load_deck(path)
    case = build_case(deck)
    stepper = case.stepper(case.initial_particles(), reorder=False)
    stepper.refresh_eos()
    est = estimate.estimate_run(deck, stepper.stable_dt())

    gamma, c0, u, h, cfl, t_hit, t_end = 1.4, 0.1, 1.0, 1.2 * 0.005, 0.3, 0.1, 0.3
    m = 0.5 * (gamma + 1) * u / c0
    mach = 0.5 * (m + math.sqrt(m * m + 4.0))
    compression = (gamma + 1) * mach**2 / ((gamma - 1) * mach**2 + 2)
    c1 = c0 * math.sqrt((2 * gamma * mach**2 - (gamma - 1)) * ((gamma - 1) * mach**2 + 2)) / ((gamma + 1) * mach)
    steps = t_hit / (cfl * h / (c0 + u)) + (t_end - t_hit) / (cfl * h / (compression * c1))
    assert est.preview_coarsening == PREVIEW_COARSENING and not est.no_preview
    assert abs(est.steps / steps - 1.0) < 0.1
    assert est.trial_steps < 0.6 * steps


def test_check_reports_a_preview_the_deck_refuses(tmp_path, monkeypatch, capsys):
    """At 200x the spacing the slab (0.5 long) would hold no particle: the deck refuses the
    preview and the time left is taken at the trial's last dt, as the check says."""
    monkeypatch.setattr(estimate, "TRIAL_SECONDS", 0.0)
    monkeypatch.setattr(estimate, "PREVIEW_COARSENING", 200.0)
    path = tmp_path / "slab.toml"
    path.write_text(SLAB)
    assert main(["check", str(path)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert ("the trial's last dt for the time left (no preview at 2e+02x the spacing: the deck refuses "
            "that spacing (bodies.0.spacing: is larger than the box") in out
