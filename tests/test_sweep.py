"""gsph sweep: sweep files, points, scoring, the report, skipping finished points, Dask."""

import csv
import json
import math

import numpy as np
import pytest

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.analysis.observables import bar_length, face_width
from gsph_cli.case import build_case
from gsph_cli.cli import main
from gsph_cli.deck import DeckError, load_deck
from gsph_cli.runner.simulation import Simulation
from gsph_cli.sweep import load_sweep
from gsph_cli.sweep import report
from gsph_cli.sweep.metrics import riemann_problem
from tests.conftest import DECKS, SMALL_SOD

SWEEP = """
[sweep]
name = "tiny"
deck = "base.toml"
dir = "{dir}"
set = {{ "output.formats" = ["hdf5"] }}

[resolution]
refine = [0.5, 1]

[axes.scheme]
"GSPH o1" = {{ "scheme.reconstruction" = 1 }}
"AVSPH (1,1)" = {{ scheme = {{ kind = "avsph" }} }}

[metrics]
kind = "riemann"
window = [-0.4, 0.4]
"""


@pytest.fixture
def sweep_file(tmp_path):
    (tmp_path / "base.toml").write_text(SMALL_SOD)
    path = tmp_path / "tiny.toml"
    path.write_text(SWEEP.format(dir=tmp_path / "runs"))
    return path


def test_points_are_the_product_of_axes_and_refinements(sweep_file):
    sweep = load_sweep(sweep_file)
    assert [p.name for p in sweep.points] == ["gsph-o1_r0.5", "gsph-o1_r1", "avsph-1-1_r0.5", "avsph-1-1_r1"]
    fine_avsph = sweep.points[3]
    assert fine_avsph.deck["scheme"]["kind"] == "avsph"  # a nested table sets the keys inside it
    assert [b["spacing"] for b in sweep.points[0].deck["bodies"]] == [0.02, 0.02]
    assert [b["spacing"] for b in fine_avsph.deck["bodies"]] == [0.01, 0.01]
    assert sweep.points[0].deck["output"]["formats"] == ["hdf5"]
    # the --set texts, in the order applied: sweep.set, the axes, the resolution
    assert fine_avsph.overrides == ('output.formats=["hdf5"]', 'scheme.kind="avsph"', "bodies.0.spacing=0.01",
                                    "bodies.1.spacing=0.01")
    assert sweep.error_column == "L1_rho"


def test_an_axis_over_one_key(tmp_path):
    (tmp_path / "base.toml").write_text(SMALL_SOD)
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nname = "k"\ndeck = "base.toml"\n[axes.cfl]\nkey = "scheme.cfl"\nvalues = [0.1, 0.2]\n'
                    '[metrics]\nkind = "riemann"\n')
    sweep = load_sweep(path)
    assert [p.name for p in sweep.points] == ["cfl-0.1", "cfl-0.2"]
    assert [p.deck["scheme"]["cfl"] for p in sweep.points] == [0.1, 0.2]
    assert sweep.points[0].configuration == "0.1"
    assert str(sweep.dir) == "out/sweeps/k"


@pytest.mark.parametrize("edit, key, words", [
    (('name = "tiny"', 'nmae = "tiny"'), "sweep.nmae", "did you mean 'name'"),
    (('refine = [0.5, 1]', 'refine = [0.5, -1]'), "resolution.refine", "must be > 0"),
    (('"GSPH o1" = { "scheme.reconstruction" = 1 }', '"GSPH o1" = { "scheme.reconstruction" = 3 }'),
     "scheme.reconstruction", "point 'GSPH o1'"),
    (('"GSPH o1" = { "scheme.reconstruction" = 1 }', '"GSPH o1" = { "scheme.kernal" = "m4" }'),
     "scheme.kernal", "did you mean 'kernel'"),
    (('"GSPH o1" = { "scheme.reconstruction" = 1 }', '"GSPH o1" = 1'), "axes.scheme.GSPH o1", "must be a table"),
    (('kind = "riemann"', 'kind = "riemannn"'), "metrics.kind", "did you mean \"riemann\""),
    (('deck = "base.toml"', 'deck = "nothere.toml"'), "sweep.deck", "cannot read"),
])
def test_bad_sweep_files_name_the_key(sweep_file, edit, key, words):
    sweep_file.write_text(sweep_file.read_text().replace(*edit))
    with pytest.raises(DeckError) as info:
        load_sweep(sweep_file)
    assert key in str(info.value) and words in str(info.value)


@pytest.mark.parametrize("metrics, key, words", [
    ('names = ["bar_length"]\nerror = "face_width"', "metrics.error", "must be one of metrics.names"),
    ('names = ["bar_length"]\nreference = { face_width = 0.01 }', "metrics.reference.face_width",
     "must be one of metrics.names"),
    ('names = ["bar_length"]\nreference = { bar_length = 0.0 }', "metrics.reference.bar_length",
     "must be a non-zero number"),
    ('names = ["bar_lenght"]', "metrics.names", "did you mean \"bar_length\""),
])
def test_bad_observable_metrics_name_the_key(sweep_file, metrics, key, words):
    text = sweep_file.read_text().replace('kind = "riemann"\nwindow = [-0.4, 0.4]', f'kind = "observables"\n{metrics}')
    sweep_file.write_text(text)
    with pytest.raises(DeckError) as info:
        load_sweep(sweep_file)
    assert key in str(info.value) and words in str(info.value)


@pytest.mark.parametrize("edit, key, words", [
    (('name = "tiny"', 'name = "no spaces"'), "sweep.name", "must be letters"),
    (('dir = "', 'dir = " "\n# "'), "sweep.dir", "must name a folder"),
    (('set = { "output.formats" = ["hdf5"] }', 'set = 3'), "sweep.set", "must be a table"),
    (('set = { "output.formats" = ["hdf5"] }', 'set = { "output.formats" = ["vtu"] }'), "output.formats",
     'must include "hdf5"'),
    (('set = { "output.formats" = ["hdf5"] }', 'set = { "output.formats" = ["hdf5"], "case.t_end" = 1979-05-27 }'),
     "case.t_end", "point"),
    (('refine = [0.5, 1]', 'refine = [1, 1.0000001]'), "axes", "would share the folder"),
    (('window = [-0.4, 0.4]', 'window = [0.4]'), "metrics.window", "lower < upper"),
    (('window = [-0.4, 0.4]', 'window = [0.4, -0.4]'), "metrics.window", "lower < upper"),
    (('window = [-0.4, 0.4]', 'error = "e"'), "metrics.error", "must be one of"),
    (('[axes.scheme]', '[axes.cfl]\nkey = 3\nvalues = [0.1]\n[axes.scheme]'), "axes.cfl.key", "must be a deck key"),
    (('[axes.scheme]', '[axes.cfl]\nkey = "scheme.cfl"\nvalues = []\n[axes.scheme]'), "axes.cfl.values",
     "non-empty array"),
    (('[axes.scheme]', '[axes.cfl]\nkey = "scheme.cfl"\nvalues = [0.1]\nvalue = 2\n[axes.scheme]'),
     "axes.cfl.value", "unknown key"),
    (('[axes.scheme]', '[axes.empty]\n[axes.scheme]'), "axes.empty", "labelled overrides or key + values"),
    (('kind = "riemann"\nwindow = [-0.4, 0.4]', 'kind = "observables"\nnames = []'), "metrics.names",
     "at least one"),
    (('kind = "riemann"\nwindow = [-0.4, 0.4]', 'kind = "observables"\nnames = ["bar_length"]'),
     "metrics.reference", "needs a value for bar_length"),
])
def test_bad_sweep_files_exit_2_through_the_cli(sweep_file, capsys, edit, key, words):
    """Through `gsph sweep --list`: exit 2, the key and the problem named, no traceback."""
    text = sweep_file.read_text()
    assert edit[0] in text
    text = text.replace(*edit)
    if key == "metrics.reference":  # one refinement: no finer run to compare with
        text = text.replace("refine = [0.5, 1]", "refine = [1]")
    sweep_file.write_text(text)
    assert main(["sweep", str(sweep_file), "--list"]) == 2
    err = capsys.readouterr().err
    assert key in err and words in err and "Traceback" not in err


def test_shipped_sweeps_load():
    for path in sorted((DECKS / "sweeps").glob("*.toml")):
        assert load_sweep(path).points, path


@pytest.mark.parametrize("option, words", [(["--jobs", "0"], "--jobs must be at least 1"),
                                           (["--target-error", "-1"], "--target-error must be > 0")])
def test_bad_sweep_options_exit_2(sweep_file, capsys, option, words):
    assert main(["sweep", str(sweep_file), *option]) == 2
    assert words in capsys.readouterr().err
    assert not (sweep_file.parent / "runs").exists()


def test_bad_sweep_file_exits_2_and_runs_nothing(sweep_file, capsys):
    sweep_file.write_text(sweep_file.read_text().replace('"scheme.reconstruction" = 1', '"scheme.reconstruction" = 7'))
    assert main(["sweep", str(sweep_file)]) == 2
    err = capsys.readouterr().err
    assert "scheme.reconstruction" in err and "Traceback" not in err
    assert not (sweep_file.parent / "runs").exists()


def test_riemann_metric_needs_a_riemann_problem(sweep_file):
    base = sweep_file.parent / "base.toml"
    base.write_text(SMALL_SOD.replace("gamma = 1.4", "gamma = 1.4 }\n[materials.other]\neos = { kind = \"ideal_gas\", "
                                      "gamma = 1.67").replace('material = "gas"\nshape = { kind = "box", min = [0.0]',
                                                              'material = "other"\nshape = { kind = "box", min = [0.0]'))
    with pytest.raises(DeckError, match="both bodies must be one ideal gas"):
        load_sweep(sweep_file)


def test_riemann_problem_is_read_from_the_deck():
    rp = riemann_problem(load_deck(DECKS / "sod.toml"))
    assert rp == {"left": (1.0, 0.0, 1.0), "right": (0.125, 0.0, 0.1), "x0": 0.0, "gamma": 1.4}
    rp = riemann_problem(load_deck(DECKS / "stability" / "toro2.toml"))
    assert rp["left"] == (1.0, -2.0, 0.4) and rp["right"] == (1.0, 2.0, 0.4) and rp["x0"] == 0.0


def test_pareto_front():
    costs = [1.0, 2.0, 3.0, 4.0, 2.5, 0.5]
    errors = [0.5, 0.3, 0.35, 0.1, 0.3, 0.9]
    # 2.5 s with 0.3 is beaten by 2 s with 0.3; 3 s with 0.35 by 2 s with 0.3
    assert report.pareto_front(costs, errors) == [5, 0, 1, 3]


def test_power_law_fit_recovers_the_order():
    h = np.array([0.04, 0.02, 0.01, 0.005])
    p, c = report.power_law(h, 3.0 * h**1.7)
    assert abs(p - 1.7) < 1e-12 and abs(c - 3.0) < 1e-10


def test_cheapest_within_a_tolerance():
    rows = [{"configuration": c, "spacing": 0.1, "cost_seconds": cost, "L1_rho": e}
            for c, cost, e in (("a", 5.0, 0.01), ("b", 2.0, 0.02), ("c", 1.0, 0.2), ("d", 0.5, math.nan),
                               ("e", None, 0.001), ("f", 3.0, 0.015))]
    assert report.cheapest_within(rows, "L1_rho", 0.02)["configuration"] == "b"
    assert report.cheapest_within(rows, "L1_rho", 0.016)["configuration"] == "f"
    assert report.cheapest_within(rows, "L1_rho", 0.005) is None  # e reaches it, but has no cost


def test_orders_of_an_observable_measured_against_its_finest_run():
    """f(h) = f* + C h^p: errors against the finest run are C (h^p - h_f^p), not ~ h^p (order 1
    at h = 0.4, 0.2 against 0.1 fits 1.58); the change between refinements is ~ h^p exactly."""
    rows = [{"configuration": "a", "spacing": h, "cost_seconds": 1.0 / h, "bar_length": 20.0 + 3.0 * h ** 1.0}
            for h in (0.4, 0.2, 0.1, 0.05)]
    for r in rows:
        r["bar_length_error"] = abs(r["bar_length"] - rows[-1]["bar_length"]) / rows[-1]["bar_length"] or math.nan
    biased = report.convergence(rows, "bar_length_error")["a"]
    assert biased["local_order"] > 1.5  # what fitting those errors would claim
    fit = report.convergence(rows, "bar_length_error", values="bar_length")["a"]
    assert abs(fit["order"] - 1.0) < 1e-12 and abs(fit["local_order"] - 1.0) < 1e-12
    assert abs(fit["cost_order"] - 1.0) < 1e-12 and fit["points"] == 4


def test_extrapolation_to_a_target():
    rows = [{"configuration": "a", "spacing": h, "refine": 1, "cost_seconds": 2.0 * h**-2, "L1_rho": 0.5 * h}
            for h in (0.1, 0.05, 0.025)]
    # b levels off: order 1 down to 0.05, then order 0.5 to its finest point
    rows += [{"configuration": "b", "spacing": h, "refine": 1, "cost_seconds": 1.0, "L1_rho": e}
             for h, e in ((0.1, 0.04), (0.05, 0.02), (0.025, 0.02 / 2**0.5))]
    fits = report.convergence(rows, "L1_rho")
    assert abs(fits["a"]["order"] - 1.0) < 1e-12 and abs(fits["a"]["cost_order"] - 2.0) < 1e-12
    assert abs(fits["b"]["local_order"] - 0.5) < 1e-12 and fits["b"]["order"] > 0.7
    assert report.cheapest_within(rows, "L1_rho", 0.001) is None
    guess = {g["configuration"]: g for g in report.extrapolate(fits, "L1_rho", 0.001)}
    assert abs(guess["a"]["spacing"] - 0.002) < 1e-12 and abs(guess["a"]["cost_seconds"] - 2.0 * 0.002**-2) < 1e-3
    # from 0.0141 at 0.025 at order 0.5 down to 0.001
    assert abs(guess["b"]["spacing"] - 0.025 * (0.001 / (0.02 / 2**0.5))**2) < 1e-15


def test_observable_errors_against_the_finest_run_or_a_given_value(sweep_file):
    sweep = load_sweep(sweep_file)
    results = {p.name: {"status": "completed", "cost_seconds": 1.0, "metrics": {"bar_length": 10.0 + p.spacing}}
               for p in sweep.points}
    metrics = {"kind": "observables", "names": ["bar_length"], "reference": {}, "error": "bar_length"}
    finest = report.tabulate(type(sweep)(**{**sweep.__dict__, "metrics": metrics}), results)
    coarse, fine = finest[0], finest[1]  # GSPH o1 at spacing 0.02 and 0.01
    assert math.isnan(fine["bar_length_error"])
    assert abs(coarse["bar_length_error"] - 0.01 / 10.01) < 1e-14
    metrics["reference"] = {"bar_length": 10.0}
    given = report.tabulate(type(sweep)(**{**sweep.__dict__, "metrics": metrics}), results)
    assert abs(given[1]["bar_length_error"] - 0.001) < 1e-14


def test_taylor_bar_observables_on_a_known_lattice():
    dx = 0.5
    xs, ys = np.meshgrid(np.arange(8) * dx + dx / 2, np.arange(20) * dx + dx / 2)
    x = np.column_stack([xs.ravel(), ys.ravel()])
    deck = {"case": {"dimension": 2}, "bodies": [{"spacing": dx}]}
    snap = {"positions": x}
    assert bar_length(snap, snap, deck) == 10.0
    assert face_width(snap, snap, deck) == 4.0
    mushroom = x.copy()
    mushroom[mushroom[:, 1] < dx, 0] *= 2.0  # the bottom row spread to twice its width
    # the two rows within two spacings of the bottom span 0.25 (second row) to 7.5 (bottom row)
    assert face_width(snap, {"positions": mushroom}, deck) == 7.25 + 0.5


def run_tiny(sweep_file, *extra):
    return main(["sweep", str(sweep_file), "--jobs", "2", *extra])


def test_sweep_runs_scores_and_reports(sweep_file, tmp_path, capsys):
    assert run_tiny(sweep_file, "--target-error", "0.05") == 0
    out = capsys.readouterr().out
    runs = sweep_file.parent / "runs"
    rows = list(csv.DictReader(open(runs / "sweep.csv")))
    assert [r["point"] for r in rows] == ["gsph-o1_r0.5", "gsph-o1_r1", "avsph-1-1_r0.5", "avsph-1-1_r1"]
    assert all(r["status"] == "completed" and float(r["cost_seconds"]) > 0 and float(r["peak_memory_mb"]) > 10
               for r in rows)
    assert (runs / "sweep.png").stat().st_size > 10_000
    assert "cheapest point with L1_rho <= 0.05" in out
    # the point's own process scored it exactly as the same deck run here scores
    deck = load_deck(sweep_file.parent / "base.toml", ["scheme.reconstruction=1", "bodies.*.spacing=0.01"])
    sim = Simulation(build_case(deck), None)
    sim.run()
    p = sim.particles
    err = riemann_l1(p.x[:, 0], p.rho, p.v[:, 0], p.p, 0.05, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4)
    assert float(rows[1]["L1_rho"]) == err["rho"] and float(rows[1]["L1_p"]) == err["p"]
    # a re-run runs nothing; a point whose result is gone runs again, alone
    stamp = {r["point"]: (runs / r["point"] / "point.json").stat().st_mtime_ns for r in rows}
    (runs / "avsph-1-1_r1" / "point.json").unlink()
    assert run_tiny(sweep_file) == 0
    out = capsys.readouterr().out
    assert out.count("finished earlier") == 3 and "avsph-1-1_r1: completed" in out
    for name, t in stamp.items():
        if name != "avsph-1-1_r1":
            assert (runs / name / "point.json").stat().st_mtime_ns == t
    # a point whose overrides changed is run again
    sweep_file.write_text(sweep_file.read_text().replace('{ kind = "avsph" }', '{ kind = "avsph", av_beta = 2.0 }'))
    assert run_tiny(sweep_file) == 0
    assert capsys.readouterr().out.count("finished earlier") == 2
    # so is every point after an edit of the base deck: its overrides are the same, its deck is not
    base = sweep_file.parent / "base.toml"
    base.write_text(base.read_text().replace("t_end = 0.05", "t_end = 0.04"))
    assert run_tiny(sweep_file) == 0
    assert "finished earlier" not in capsys.readouterr().out
    assert json.loads((runs / "gsph-o1_r1" / "summary.json").read_text())["time"] == pytest.approx(0.04)
    # a run that cannot start is a failure, not scored by the summary.json of the run before it
    from gsph_cli.sweep.execute import run_point, task_of

    task = dict(task_of(load_sweep(sweep_file), load_sweep(sweep_file).points[1]), deck=str(tmp_path / "gone.toml"))
    (runs / "gsph-o1_r1" / "point.json").unlink()
    row = run_point(task)
    assert row["status"] == "failed" and row["exit_code"] == 2 and "gone.toml" in row["message"]
    assert not (runs / "gsph-o1_r1" / "summary.json").exists()


def test_sweep_on_a_dask_cluster_matches_the_local_run(sweep_file, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    assert run_tiny(sweep_file) == 0
    local = list(csv.DictReader(open(tmp_path / "runs" / "sweep.csv")))
    sweep_file.write_text(sweep_file.read_text().replace(str(tmp_path / "runs"), str(tmp_path / "dask_runs")))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        assert main(["sweep", str(sweep_file), "--dask", cluster.scheduler_address]) == 0
    assert "on the Dask cluster at" in capsys.readouterr().out
    remote = list(csv.DictReader(open(tmp_path / "dask_runs" / "sweep.csv")))
    for a, b in zip(local, remote):
        assert a["point"] == b["point"] and b["status"] == "completed"
        assert (a["L1_rho"], a["L1_u"], a["L1_p"]) == (b["L1_rho"], b["L1_u"], b["L1_p"])
    assert json.loads((tmp_path / "dask_runs" / "gsph-o1_r1" / "point.json").read_text())["status"] == "completed"


def test_no_point_starts_once_the_sweep_is_signalled(tmp_path):
    """A signal that arrives between two points (no process running to pass it to) still
    stops the sweep: the next point neither starts nor makes its folder."""
    import signal

    from gsph_cli.sweep import execute

    task = {"name": "p", "folder": str(tmp_path / "p"), "deck": "unused.toml", "overrides": [],
            "resolved_deck": {}, "metrics": {}}
    execute.signal_running(signal.SIGTERM)
    try:
        assert execute.run_point(task)["status"] == "not started"
        assert not (tmp_path / "p").exists()
        assert execute._run_process(["true"], None) is None
    finally:
        execute._STOPPING.clear()


def test_sigterm_stops_the_sweep_and_a_rerun_goes_on(sweep_file):
    """SIGTERM to the sweep: the running point saves and stops, no further point starts, exit
    143; the same command then runs only what is left."""
    import os
    import signal
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "gsph_cli.cli", "sweep", str(sweep_file), "--jobs", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    for line in proc.stdout:
        if "[1/4]" in line:
            break
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    runs = sweep_file.parent / "runs"
    done = len(list(runs.glob("*/point.json")))
    folders = len([p for p in runs.iterdir() if p.is_dir()])
    # the first point finished; the second was cut off, had just finished, or (the signal came
    # between the two) never started; none other started
    assert 1 <= done <= 2 and done <= folders <= 2
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert rerun.stdout.count("finished earlier") == done
    assert len(list(runs.glob("*/point.json"))) == 4


@pytest.mark.parametrize("labels, refused", [
    (['".."', '"GSPH"'], False), (['"../../x"', '"/etc"', '".hidden"'], False), (['".."', '"."'], True),
    (['"a b"', '"A-B"'], True),
])
def test_labels_never_leave_the_sweep_folder(labels, refused, tmp_path):
    (tmp_path / "base.toml").write_text(SMALL_SOD)
    axis = "\n".join(f'{label} = {{ "scheme.cfl" = 0.{k + 1} }}' for k, label in enumerate(labels))
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nname = "k"\ndeck = "base.toml"\ndir = "{tmp_path / "runs"}"\n[axes.scheme]\n{axis}\n'
                    '[metrics]\nkind = "riemann"\n')
    if refused:
        with pytest.raises(DeckError, match="would share the folder"):
            load_sweep(path)
        return
    from gsph_cli.sweep.execute import task_of

    sweep = load_sweep(path)
    for point in sweep.points:
        folder = __import__("pathlib").Path(task_of(sweep, point)["folder"])
        assert folder.parent == (tmp_path / "runs").resolve() and not folder.name.startswith(".")


def test_a_killed_sweep_takes_its_points_with_it(tmp_path):
    """SIGKILL to the sweep, which cannot pass it on: the running point still stops (SIGTERM
    from the kernel when its parent dies), saving its state."""
    import os
    import subprocess
    import sys
    import time

    (tmp_path / "base.toml").write_text(SMALL_SOD)
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nname = "k"\ndeck = "base.toml"\ndir = "{tmp_path / "runs"}"\n'
                    'set = { "output.formats" = ["hdf5"], "case.t_end" = 50.0, "output.every" = 0.0 }\n'
                    '[metrics]\nkind = "riemann"\n')
    proc = subprocess.Popen([sys.executable, "-m", "gsph_cli.cli", "sweep", str(path), "--jobs", "1"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children, deadline = [], time.time() + 60
    while not (tmp_path / "runs" / "base" / "snap_00000.h5").exists():
        assert proc.poll() is None and time.time() < deadline
        time.sleep(0.05)
    for task in os.listdir(f"/proc/{proc.pid}/task"):
        children += [int(c) for c in open(f"/proc/{proc.pid}/task/{task}/children").read().split()]
    assert children
    proc.kill()
    proc.wait()
    deadline = time.time() + 60
    while any(os.path.exists(f"/proc/{c}") and "Z" not in open(f"/proc/{c}/stat").read().split()[2] for c in children):
        assert time.time() < deadline, "a point outlived the sweep"
        time.sleep(0.1)
    summary = json.loads((tmp_path / "runs" / "base" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["exit_code"] == 143


def test_default_recommendation_and_target_lines(sweep_file, capsys, monkeypatch):
    """Without --target-error the report names the cheapest points within 0.01 and 0.001 (or
    estimates them), and the sweep PNG draws those targets."""
    import matplotlib.axes

    drawn = []
    real = matplotlib.axes.Axes.axhline
    monkeypatch.setattr(matplotlib.axes.Axes, "axhline",
                        lambda self, y=0, *a, **k: drawn.append(y) or real(self, y, *a, **k))
    assert run_tiny(sweep_file) == 0
    out = capsys.readouterr().out
    assert "without --target-error, the cheapest points for L1_rho <= 0.01 and <= 0.001" in out
    assert "L1_rho <= 0.01" in out and "L1_rho <= 0.001" in out
    assert sorted(set(drawn)) == [0.001, 0.01]
