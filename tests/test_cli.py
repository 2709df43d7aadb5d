"""`gsph run` end to end on a small deck: outputs, summary, resolved deck, folder safety."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from gsph_cli.cli import main
from gsph_cli.output import read_snapshot

CHECK_OUTPUTS = Path(__file__).resolve().parents[1] / "tools" / "check_outputs.py"


@pytest.fixture
def finished_run(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 0
    return tmp_path / "out"


def test_run_writes_snapshots_series_and_summary(finished_run):
    out = finished_run
    # initial, t = 0.025 and the final t = 0.05
    assert sorted(p.name for p in out.glob("snap_*.h5")) == ["snap_00000.h5", "snap_00001.h5", "snap_00002.h5"]
    assert len(list(out.glob("snap_*.vtu"))) == 3
    assert (out / "series.xdmf").exists() and (out / "series.pvd").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["exit_code"] == 0
    assert summary["time"] == pytest.approx(0.05, rel=1e-12)
    assert summary["particles"] == 120
    assert summary["conservation"]["energy_relative"] < 1e-12
    assert set(summary["wall_seconds"]) >= {"setup", "jit_compile", "stepping", "output", "total"}
    times = [read_snapshot(out / f"snap_0000{k}.h5")["time"] for k in range(3)]
    assert times == pytest.approx([0.0, 0.025, 0.05], rel=1e-12)


def test_history_has_every_step(finished_run):
    rows = np.genfromtxt(finished_run / "history.csv", delimiter=",", names=True)
    summary = json.loads((finished_run / "summary.json").read_text())
    assert len(rows) == summary["steps"] + 1
    assert rows["time"][-1] == pytest.approx(0.05, rel=1e-12)
    np.testing.assert_allclose(rows["total_energy"], rows["total_energy"][0], rtol=1e-12)
    assert rows["max_pressure"][0] == pytest.approx(1.0)


def test_snapshot_holds_fields_units_and_deck(finished_run):
    with h5py.File(finished_run / "snap_00002.h5") as f:
        for name in ("position", "velocity", "density", "pressure", "internal_energy", "sound_speed",
                     "smoothing_length", "mass", "material_id", "body_id", "particle_id"):
            assert name in f, name
        assert f["density"].attrs["units"] == "kg/m^3"
        assert f["position"].shape == (120, 3)
        assert "[case]" in f.attrs["deck"]
        assert f.attrs["step"] > 0


def test_resolved_deck_reruns_to_the_same_state(finished_run, tmp_path):
    resolved = finished_run / "deck.toml"
    assert main(["run", "--quiet", "--out", str(tmp_path / "again"), str(resolved)]) == 0
    a = read_snapshot(finished_run / "snap_00002.h5")
    b = read_snapshot(tmp_path / "again" / "snap_00002.h5")
    for name in ("density", "pressure", "velocity"):
        np.testing.assert_array_equal(a["fields"][name], b["fields"][name])


def test_existing_run_is_not_overwritten(finished_run, small_deck, capsys):
    before = {p.name: p.stat().st_mtime_ns for p in finished_run.iterdir()}
    assert main(["run", "--quiet", str(small_deck)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert {p.name: p.stat().st_mtime_ns for p in finished_run.iterdir()} == before
    assert main(["run", "--quiet", "--overwrite", "--set", "output.every=0", str(small_deck)]) == 0
    assert sorted(p.name for p in finished_run.glob("snap_*.h5")) == ["snap_00000.h5", "snap_00001.h5"]


def test_every_steps_cadence(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--set", "output.every=0", "--set", "output.every_steps=10",
                 "--set", "output.formats=['hdf5']", str(small_deck)]) == 0
    steps = [read_snapshot(p)["step"] for p in sorted((tmp_path / "out").glob("snap_*.h5"))]
    assert steps[0] == 0 and all(s % 10 == 0 for s in steps[1:-1]) and len(steps) >= 3
    assert not list((tmp_path / "out").glob("*.vtu"))


def test_bad_thread_count(small_deck, capsys):
    assert main(["run", "--quiet", "--threads", "0", str(small_deck)]) == 2
    assert "--threads must be between 1" in capsys.readouterr().err


def test_console_script_plain_progress(small_deck, tmp_path):
    """Not a terminal: plain lines and a summary, no control codes; exit 0."""
    exe = shutil.which("gsph") or sys.executable
    cmd = [exe] if exe.endswith("gsph") else [exe, "-m", "gsph_cli.cli"]
    proc = subprocess.run(cmd + ["run", str(small_deck)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "gsph run summary" in proc.stdout and "\x1b[" not in proc.stdout


@pytest.mark.skipif(shutil.which("pvpython") is None and
                    __import__("importlib").util.find_spec("vtkmodules") is None,
                    reason="neither ParaView (pvpython) nor the vtk wheel")
def test_paraview_opens_the_run(finished_run):
    cmd = [sys.executable, str(CHECK_OUTPUTS), "--min-steps", "3", "--require", "density:1",
           "--require", "velocity:3", "--require", "pressure:1",
           str(finished_run / "series.xdmf"), str(finished_run / "series.pvd")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
