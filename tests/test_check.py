"""gsph check describes the case and estimates its steps from a trial of its first steps."""

import json
import re
import shutil
from pathlib import Path

from gsph_cli.cli import main

DECKS = Path(__file__).resolve().parent.parent / "decks"


def test_check_describes_the_model_and_estimates_the_steps(tmp_path, capsys):
    """Sod's tube: the estimate (from the dt the trial ends with) within 1.5x of the run's
    steps; the first dt alone said 263 against 1106."""
    deck = tmp_path / "sod.toml"
    shutil.copy(DECKS / "sod.toml", deck)
    assert main(["check", str(deck)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    for part in ("geometry 1D cartesian", "stages: hydrodynamic only", "materials: gas (ideal_gas)",
                 "ghost layers: 2 wall(s)"):
        assert part in out
    estimate = float(re.search(r"about ([0-9.e+]+) steps", out).group(1))
    assert main(["run", "--quiet", "--threads", "1", "--out", str(tmp_path / "run"), str(deck)]) == 0
    steps = json.loads((tmp_path / "run" / "summary.json").read_text())["steps"]
    assert steps / 1.5 < estimate < 1.5 * steps


def test_check_names_an_rz_solid_and_its_stages(tmp_path, capsys):
    deck = tmp_path / "bar.toml"
    shutil.copy(DECKS / "taylor_bar_copper_rz.toml", deck)
    assert main(["check", "--set", "bodies.*.spacing=0.8e-3", str(deck)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "geometry axisymmetric (r, z)" in out and "time integration hancock" in out
    assert "stages: hydrodynamic + deviatoric (strength)" in out and "the axis mirror" in out
    assert "copper (mie_gruneisen, von_mises)" in out
