"""`gsph run` end to end on a small deck: outputs, summary, resolved deck, folder safety."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from gsph_cli import source_id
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


# -- the output folder: only the run's own files are ever replaced ------------------------

def _state(folder):
    return {p.name: (p.read_bytes() if p.is_file() and not p.is_symlink() else os.readlink(p))
            for p in sorted(folder.iterdir())}


def test_overwrite_deletes_exactly_the_runs_files(finished_run, small_deck):
    """User files that look like snapshots survive --overwrite; the manifest lists what the run wrote."""
    for name in ("snap_backup_final.h5", "snap_notes.vtu", "snap_99999.h5"):
        (finished_run / name).write_text("mine")
    manifest = (finished_run / "gsph_run.txt").read_text().splitlines()
    assert manifest[0].startswith("# gsph run ") and "snap_00002.h5" in manifest and "summary.json" in manifest
    assert main(["run", "--quiet", "--overwrite", "--set", "output.every=0", str(small_deck)]) == 0
    for name in ("snap_backup_final.h5", "snap_notes.vtu", "snap_99999.h5"):
        assert (finished_run / name).read_text() == "mine"
    assert sorted(p.name for p in finished_run.glob("snap_0000*.h5")) == ["snap_00000.h5", "snap_00001.h5"]
    # a restart continues the run's own series, not a file merely named like a snapshot
    assert main(["run", "--quiet", "--set", "output.every=0.01", "--restart", str(finished_run / "snap_00000.h5"),
                 str(small_deck)]) == 0
    assert (finished_run / "snap_99999.h5").read_text() == "mine" and (finished_run / "snap_00002.h5").exists()


@pytest.mark.parametrize("files", [{"snap_experiment.h5": "mine"}, {"deck.toml": "# mine", "history.csv": "1,2"},
                                   {"notes.txt": "x"}])
def test_a_folder_that_is_not_a_run_is_refused_even_with_overwrite(files, small_deck, tmp_path, monkeypatch,
                                                                     capsys):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    for name, text in files.items():
        (out / name).write_text(text)
    for extra in ([], ["--overwrite"]):
        assert main(["run", "--quiet", *extra, str(small_deck)]) == 2
        err = capsys.readouterr().err
        assert "not a gsph run" in err and "Traceback" not in err
        assert _state(out) == {k: v.encode() for k, v in files.items()}


def test_a_second_run_into_a_locked_folder_is_refused(small_deck, tmp_path, monkeypatch, capsys):
    from gsph_cli.runner.run_folder import RunFolder

    monkeypatch.chdir(tmp_path)
    holder = RunFolder(tmp_path / "out")
    holder.lock()  # as a run in another process would
    try:
        assert main(["run", "--quiet", str(small_deck)]) == 2
        assert f"in use by another gsph run (process {os.getpid()})" in capsys.readouterr().err
        assert list((tmp_path / "out").iterdir()) == []
    finally:
        holder.release()
    assert main(["run", "--quiet", str(small_deck)]) == 0


def test_two_concurrent_runs_one_is_refused(small_deck, tmp_path):
    cmd = [sys.executable, "-m", "gsph_cli.cli", "run", "--quiet", "--set", "case.t_end=0.2", str(small_deck)]
    procs = [subprocess.Popen(cmd, cwd=tmp_path, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = sorted((p.wait(timeout=300), p.stderr.read()) for p in procs)
    assert [r[0] for r in results] == [0, 2], results
    assert "in use by another gsph run" in results[1][1] or "already holds a run" in results[1][1]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "completed"
    deck_text = (tmp_path / "out" / "deck.toml").read_text()
    assert all(read_snapshot(p)["attrs"]["deck"] == deck_text for p in (tmp_path / "out").glob("snap_*.h5"))


def test_restart_continues_the_snapshots_own_folder(small_deck, tmp_path, monkeypatch, capsys):
    """Without --out a restart goes on in the snapshot's folder, not the deck's output.dir, and
    refuses a folder that holds another run."""
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--out", "a", str(small_deck)]) == 0
    assert main(["run", "--quiet", "--set", "bodies.*.spacing=0.02", str(small_deck)]) == 0  # another run, in out/
    other = _state(tmp_path / "out")
    snap = tmp_path / "a" / "snap_00001.h5"
    assert main(["run", "--quiet", "--restart", str(snap), str(small_deck)]) == 0
    assert _state(tmp_path / "out") == other
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["restarted_from"] == str(snap)
    capsys.readouterr()
    assert main(["run", "--quiet", "--out", "out", "--restart", str(snap), str(small_deck)]) == 2
    assert "holds another run" in capsys.readouterr().err
    assert _state(tmp_path / "out") == other


@pytest.mark.parametrize("source, note", [
    (None, ""),  # the same code: nothing to say
    ("0" * 64, "written by other code (source 000000000000)"),
    ("", "written by a gsph that did not record its source"),
])
def test_a_restart_says_when_other_code_wrote_its_snapshot(small_deck, tmp_path, monkeypatch, capsys, source, note):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--out", "a", str(small_deck)]) == 0
    snap = tmp_path / "a" / "snap_00001.h5"
    if source is not None:
        with h5py.File(snap, "r+") as f:
            if source:
                f.attrs["gsph_source"] = source
            else:
                del f.attrs["gsph_source"]
    capsys.readouterr()
    assert main(["run", "--quiet", "--restart", str(snap), str(small_deck)]) == 0
    err = capsys.readouterr().err
    assert (note in err and f"the run goes on with source {source_id()[:12]}" in err) if note else "note:" not in err


@pytest.mark.parametrize("change, key", [
    ("bodies.1.shape.min=[-0.1]", "bodies.1.shape"),  # overlaps the left body
    ("bodies.0.spacing=5.0", "bodies.0.spacing"),  # no lattice point inside the box
])
def test_bodies_that_cannot_be_built_leave_no_folder(change, key, small_deck, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--set", change, str(small_deck)]) == 2
    err = capsys.readouterr().err
    assert f"{small_deck}: {key}:" in err
    assert not (tmp_path / "out").exists()


def test_temporary_names_planted_as_symlinks_are_not_followed(finished_run, small_deck, tmp_path):
    """Links under the temporaries' names (this process's pid) pointing outside the folder."""
    from gsph_cli.output.atomic import temp_path, write_text_atomic

    outside = tmp_path / "outside.txt"
    outside.write_text("precious")
    for name in ("summary.json", "deck.toml", "history.csv", "series.xdmf", "snap_00000.h5"):
        temp_path(finished_run / name).symlink_to(outside)
    write_text_atomic(finished_run / "summary.json", "{}\n")
    assert outside.read_text() == "precious" and not (finished_run / "summary.json").is_symlink()
    assert main(["run", "--quiet", "--overwrite", str(small_deck)]) == 0
    assert outside.read_text() == "precious"
    assert not [p for p in finished_run.iterdir() if p.is_symlink() or p.name.startswith(".")]


def test_user_text_with_markup_is_printed_as_it_is(small_deck, tmp_path):
    """--out 'runs/mk[/b]' runs to the end and the summary names the folder (Rich markup off)."""
    proc = subprocess.run([sys.executable, "-m", "gsph_cli.cli", "run", "--out", "runs/mk[/b]", str(small_deck)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "runs/mk[/b]" in proc.stdout and (tmp_path / "runs" / "mk[/b]" / "summary.json").exists()


def test_an_output_folder_name_too_long_is_refused(small_deck, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--out", "x" * 300, str(small_deck)]) == 2
    err = capsys.readouterr().err
    assert "File name too long" in err and "Traceback" not in err
