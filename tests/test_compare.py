"""tools/compare.py runs a family with this interpreter and says what has not been run; its
panels (gsph_cli.post.panels) are equal, on one colour scale taken from the GSPH panels."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gsph_cli.post.panels import colour_scale, draw_panels

REPO = Path(__file__).resolve().parents[1]

COMPARE = [sys.executable, str(REPO / "tools" / "compare.py")]
NO_VENV = {"PATH": "/usr/bin:/bin"}  # gsph is not on PATH, as outside an activated venv


def test_a_family_not_yet_run_is_named_without_a_traceback(tmp_path):
    proc = subprocess.run(COMPARE + ["taylor"], cwd=tmp_path, capture_output=True, text=True, env=NO_VENV)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "not run yet: taylor_bar_avsph_11" in proc.stderr and "--run" in proc.stderr


def test_run_coarse_outside_a_venv(tmp_path):
    proc = subprocess.run(COMPARE + ["taylor", "--run", "--coarsen", "4", "--set", "case.t_end=2e-6"],
                          cwd=tmp_path, capture_output=True, text=True, env=NO_VENV, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "out" / "compare" / "taylor_bar_gsph_coarse4" / "summary.json").exists()
    assert "taylor_bar_gsph | completed" in proc.stdout
    assert (tmp_path / "out" / "compare_taylor.png").exists()


def test_colour_scale_comes_from_the_gsph_panels():
    rng = np.random.default_rng(1)
    x, dx = np.zeros((200, 3)), np.ones(200)
    gsph = ("taylor_bar_gsph", x, dx, rng.uniform(-1.0, 2.0, 200))
    noisy = ("taylor_bar_avsph_11", x, dx, rng.uniform(-50.0, 50.0, 200))
    lo, hi, cmap = colour_scale([noisy, gsph])
    assert hi == pytest.approx(2.0, rel=0.05) and lo == -hi and cmap == "RdBu_r"
    lo, hi, cmap = colour_scale([("gsph", x, dx, rng.uniform(1.0, 2.0, 200))])
    assert 1.0 < lo < hi < 2.0 and cmap == "viridis"


def test_panels_are_equal_on_the_same_axes(tmp_path):
    rng = np.random.default_rng(2)
    panels = []
    for k, name in enumerate(("avsph", "gsph_a", "gsph_b")):
        x = rng.uniform(0.0, 1e-2 * (k + 1), (100, 3))  # different extents
        panels.append((name, x, np.full(100, 1e-4), rng.normal(size=100)))
    axes = draw_panels(panels, "P [GPa]", tmp_path / "p.png")
    boxes = {(round(a.get_position().width, 6), round(a.get_position().height, 6)) for a in axes}
    assert len(boxes) == 1
    assert len({(a.get_xlim(), a.get_ylim()) for a in axes}) == 1
