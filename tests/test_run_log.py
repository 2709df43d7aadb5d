"""What a run tells: the header, the compile notice, progress lines with a recent-rate ETA,
run.log beside the outputs, and a summary that counts every file written."""

import json
import re
import time
from pathlib import Path
from types import SimpleNamespace

import h5py
import pytest
from rich.console import Console

from gsph_cli import source_id
from gsph_cli.cli import main
from gsph_cli.runner import progress as progress_mod
from gsph_cli.runner.progress import RecentRate, RunLog, RunProgress, clock


@pytest.fixture
def run_dir(small_deck, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(small_deck)]) == 0
    return tmp_path / "out", capsys.readouterr().out


def test_header_names_what_runs(run_dir):
    _, shown = run_dir
    for text in (f"gsph 0.1.0 (source {source_id()[:12]})", "case 'sod_small', 1D, 120 particles in 2 bodies", "stages: GSPH order 2",
                 "exact Riemann solver", "threads: 1", "output: out/"):
        assert text in shown, text


def test_run_log_holds_what_the_terminal_showed(run_dir):
    out, shown = run_dir
    log = (out / "run.log").read_text()
    stamped = [line for line in log.splitlines() if re.match(r"\[\d\d:\d\d:\d\d\] ", line)]
    assert any("case 'sod_small'" in line for line in stamped)
    assert "gsph run summary" in log and "gsph run summary" in shown
    assert "completed (exit 0)" in log


def test_the_run_records_which_code_made_it(run_dir):
    out, _ = run_dir
    assert json.loads((out / "summary.json").read_text())["gsph_source"] == source_id()
    with h5py.File(out / "snap_00001.h5") as f:
        assert f.attrs["gsph_source"] == source_id()
    assert len(source_id()) == 64


def test_summary_counts_every_file_written(run_dir):
    out, shown = run_dir
    summary = json.loads((out / "summary.json").read_text())
    on_disk = sorted(p.name for p in out.iterdir())
    assert sorted(Path(f).name for f in summary["files"]) == on_disk
    assert f"({len(on_disk)} files)" in shown


def test_every_dataset_has_units(run_dir):
    out, _ = run_dir
    with h5py.File(out / "snap_00001.h5") as f:
        assert f["position"].attrs["units"] == "m"
        assert all("units" in f[name].attrs for name in f if name != "connectivity")


def test_eta_follows_the_recent_rate_and_dt():
    rate = RecentRate()
    sim = SimpleNamespace(t=0.5, dt=0.01, case=SimpleNamespace(t_end=1.0))
    now = 0.0
    for k in range(300):  # slow steps long ago, then 0.1 s per step for the last 20 s
        now += 0.5 if k < 100 else 0.1
        rate.add(now, k)
    # 50 steps left at dt 0.01, 0.1 s each (the window holds only the recent steps)
    assert rate.eta(sim) == pytest.approx(5.0, rel=0.05)
    assert clock(65) == "1:05" and clock(3725) == "1:02:05" and clock(float("nan")) == "?"


def test_compile_notice_only_when_compiling(monkeypatch, tmp_path):
    monkeypatch.setattr(progress_mod, "_COMPILE_NOTICE_AFTER", 0.05)
    console = Console(file=open(tmp_path / "term.txt", "w"), width=200)
    log = RunLog(console, console)
    log.open(tmp_path, append=False)
    p = RunProgress(log, live=False)
    p.begin_compile()
    p.end_compile(0.01)  # the cache loaded at once: nothing said
    p.begin_compile()
    time.sleep(0.3)
    p.end_compile(0.3)
    log.close()
    text = (tmp_path / "run.log").read_text()
    assert text.count("compiling the core (first run only, about 30 s)") == 1
    assert "core compiled in 0.3 s" in text


def test_a_runs_own_deck_repeats_it_beside_it(run_dir, capsys):
    out, _ = run_dir
    assert "gsph run out/deck.toml" in (out / "deck.toml").read_text()
    assert main(["run", "--quiet", str(out / "deck.toml")]) == 0
    assert (out / "rerun" / "snap_00002.h5").exists()
    assert 'dir = "out/rerun"' in (out / "rerun" / "deck.toml").read_text()
    # and explicitly into the folder the deck sits in: refused, nothing touched
    assert main(["run", "--quiet", "--out", str(out), "--overwrite", str(out / "deck.toml")]) == 2
    assert "where the run would write its resolved deck" in capsys.readouterr().err


def test_live_bar_shows_percentage_elapsed_and_eta(tmp_path):
    import io

    screen = io.StringIO()
    console = Console(file=screen, force_terminal=True, width=150)
    p = RunProgress(RunLog(console, console), live=True)
    sim = SimpleNamespace(t=0.0, dt=0.01, steps=0, first_step=0, case=SimpleNamespace(t_end=1.0, name="bar"),
                          particles=SimpleNamespace(n=100))
    p.start(sim)
    for k in range(1, 30):
        sim.t, sim.steps = 0.01 * k, k
        time.sleep(0.01)
        p.update(sim)
    p.stop()
    shown = screen.getvalue()
    assert re.search(r" [1-9]\d%  t 0\.\d+/1 s  elapsed 0:00  ETA 0:0\d", shown), shown
