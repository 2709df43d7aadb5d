"""Runs that never lose work and never lie: the instability guard, restart, interruption."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from gsph_cli.cli import main
from gsph_cli.core.gsph import GodunovStepper
from gsph_cli.output import read_snapshot
from tests.conftest import DECKS

IMPACT_DECK = DECKS / "impact_gsph.toml"


def _last_snapshot(out):
    return read_snapshot(sorted(out.glob("snap_*.h5"))[-1])


def _corrupting(field, index, value, after_steps):
    """A GodunovStepper.step that spoils one value in every step from the given one on (so the
    halved retries of the runner fail as well)."""
    original = GodunovStepper.step

    def step(self, dt):
        original(self, dt)
        self._taken = getattr(self, "_taken", 0) + 1
        if self._taken >= after_steps and self.p.n > 100:  # not the warm-up's few particles
            getattr(self.p, field)[index] = value

    return step


@pytest.mark.parametrize("field, value, check", [
    ("rho", np.nan, "a field is NaN or infinite"),
    ("rho", -1.0, "density is not positive"),
    ("h", 0.0, "smoothing length is not positive"),
    ("e", -1.0, "internal energy is negative in an ideal gas"),
])
def test_guard_stops_with_diagnosis_and_keeps_last_good_state(field, value, check, small_deck, tmp_path,
                                                              monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(GodunovStepper, "step", _corrupting(field, 7, value, after_steps=5))
    assert main(["run", "--quiet", str(small_deck)]) == 3
    err = capsys.readouterr().err
    assert check in err and "particle 7" in err and "Traceback" not in err
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unstable" and summary["exit_code"] == 3
    d = summary["diagnosis"]
    assert d["check"] == check and d["particles"][0]["particle_id"] == 7
    assert summary["rejected_steps"] == 10  # the step was retried at half the size ten times
    last = _last_snapshot(out)  # the state before the bad step (the probe step is on a copy)
    assert last["step"] == d["step"] - 1 == d["last_good"]["step"]
    assert np.all(np.isfinite(last["fields"]["density"])) and np.all(last["fields"]["density"] > 0)
    assert read_snapshot(out / "failed_state.h5")["step"] == d["step"]


@pytest.mark.parametrize("parallel_from", [0, 1 << 30])  # every field by copy_flat; every field by np.copyto
def test_the_rollback_restores_every_evolved_field_bit_for_bit(parallel_from, monkeypatch):
    """The copy kept before each step (copy_flat on all threads for a large field) is what a
    rejected step restores: every evolved field of a case with strength, whatever the step
    wrote."""
    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck
    from gsph_cli.runner import simulation
    from gsph_cli.runner.simulation import Simulation

    monkeypatch.setattr(simulation, "_PARALLEL_COPY", parallel_from)
    case = build_case(load_deck(DECKS / "taylor_bar_gsph.toml", ["bodies.*.spacing=1e-3"]))
    sim = Simulation(case, None)
    p = sim.particles
    assert {"x", "v", "rho", "e", "h", "tau", "eps_p", "w_p", "w_dev"} <= set(sim._good)
    rng = np.random.default_rng(5)
    for name in sim._good:
        getattr(p, name)[...] = rng.normal(size=getattr(p, name).shape)
    kept = {name: getattr(p, name).copy() for name in sim._good}
    sim._keep_good()
    for name in sim._good:
        getattr(p, name)[...] = np.nan
    sim._restore_good()
    for name in sim._good:
        assert np.array_equal(getattr(p, name), kept[name]), name


def test_domain_check(small_deck, tmp_path, monkeypatch, capsys):
    """The free ends of the small tube expand into vacuum and leave a tight domain."""
    monkeypatch.chdir(tmp_path)
    code = main(["run", "--quiet", "--set", "case.domain.min=[-0.62]", "--set", "case.domain.max=[0.62]",
                 str(small_deck)])
    assert code == 3
    assert "a particle left the domain" in capsys.readouterr().err


def test_time_step_collapse(small_deck, tmp_path, monkeypatch, capsys):
    """The vacuum fronts speed up, so dt falls below 90% of the first one."""
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--set", "case.dt_min_fraction=0.9", str(small_deck)]) == 3
    err = capsys.readouterr().err
    assert "the time step collapsed" in err
    # The vote names its limiter and particle: the signal speed at a particle of a front, one
    # of those the diagnosis lists as holding the step down.
    d = json.loads((tmp_path / "out" / "summary.json").read_text())["diagnosis"]
    assert d["limited_by"].startswith("CFL (signal speed) at particle ")
    assert f"limited by {d['limited_by']}" in err
    named = int(d["limited_by"].rsplit(" ", 1)[1])
    assert named in [q["particle_id"] for q in d["particles"]]


def _fields(snap):
    return {k: v for k, v in snap["fields"].items()} | {"position": snap["positions"]}


def test_restart_is_bitwise_identical(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["--quiet", "--set", "output.every=0", "--set", "output.every_steps=7"]
    assert main(["run", *args, "--out", "full", str(small_deck)]) == 0
    full = sorted((tmp_path / "full").glob("snap_*.h5"))
    shutil.copytree(tmp_path / "full", tmp_path / "part")
    middle = tmp_path / "part" / full[len(full) // 2].name
    assert main(["run", *args, "--out", "part", "--restart", str(middle), str(small_deck)]) == 0
    a, b = _last_snapshot(tmp_path / "full"), _last_snapshot(tmp_path / "part")
    assert a["step"] == b["step"] and a["time"] == b["time"]
    for name, value in _fields(a).items():
        np.testing.assert_array_equal(value, _fields(b)[name], err_msg=name)
    # The series went on: the XDMF lists the same snapshot times as the uninterrupted run's.
    def times(folder):
        root = ET.parse(folder / "series.xdmf").getroot()
        return [float(t.get("Value")) for t in root.iter("Time")]

    assert times(tmp_path / "part") == times(tmp_path / "full")
    assert len(times(tmp_path / "full")) == len(full)
    summary = json.loads((tmp_path / "part" / "summary.json").read_text())
    assert summary["restarted_from"].endswith(middle.name)
    assert summary["conservation"]["energy_relative"] < 1e-12  # measured against the original start


def test_restart_from_a_foreign_snapshot_is_refused(small_deck, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 0
    snap = sorted((tmp_path / "out").glob("snap_*.h5"))[1]
    assert main(["run", "--quiet", "--set", "bodies.*.spacing=0.02", "--restart", str(snap), str(small_deck)]) == 2
    assert "the snapshot has 120 particles, the deck makes 60" in capsys.readouterr().err
    assert main(["run", "--quiet", "--restart", str(tmp_path / "nope.h5"), str(small_deck)]) == 2


# 2630 steps (5 s); the signal comes at step 100, when the first snapshot appears.
LONG_DECK = """
[case]
name = "long"
dimension = 1
t_end = 0.4
[scheme]
reconstruction = 1
[materials.gas]
eos = { kind = "ideal_gas", gamma = 1.4 }
[[bodies]]
material = "gas"
shape = { kind = "box", min = [0.0], max = [1.0] }
spacing = 0.0005
density = 1.0
pressure = 1.0
[[periodic]]
axis = 0
min = 0.0
max = 1.0
[output]
dir = "out"
every = 0
every_steps = 100
formats = ["hdf5", "xdmf"]
"""


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interruption_saves_state_and_restart_finishes(signum, code, tmp_path):
    deck = tmp_path / "long.toml"
    deck.write_text(LONG_DECK)
    cmd = [sys.executable, "-m", "gsph_cli.cli", "run", "--quiet", str(deck)]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (tmp_path / "out" / "snap_00001.h5").exists():
        assert proc.poll() is None and time.time() < deadline, proc.stderr.read() if proc.poll() else "too slow"
        time.sleep(0.05)
    proc.send_signal(signum)
    time.sleep(0.01)
    proc.send_signal(signum)  # a second signal, during the clean-up, is absorbed
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err and ".h5" in err.split("--restart")[1]  # the HDF5 snapshot, not a .vtu
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["time"] < 0.4
    last = sorted(out.glob("snap_*.h5"))[-1]
    assert read_snapshot(last)["time"] == summary["time"]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary files left
    restart = subprocess.run(cmd[:-1] + ["--restart", str(last), str(deck)], cwd=tmp_path, capture_output=True,
                             text=True, timeout=300)
    assert restart.returncode == 0, restart.stderr
    assert json.loads((out / "summary.json").read_text())["time"] == pytest.approx(0.4, rel=1e-12)


def _state(n, h, rho, c, v, mat):
    """A State of n particles with these fields (the rest zeros)."""
    from gsph_cli.core.state import State

    z = np.zeros(n)
    return State(np.zeros_like(v), v, rho, z, c, z, h, mat, np.zeros((n, 3, 3)), z, z[:1], z, z, z, z)


@pytest.mark.parametrize("seed", [3, 5, 11])
def test_rate_time_step_bound_and_its_reason(seed):
    """dt <= f sqrt(h/|a|) and dt <= f rho/|drho/dt|, with a = (v_new - v_old)/dt, particle by
    particle; the vote names the bound that wins and the particle that sets it."""
    from gsph_cli.core.integrate import Rates
    from gsph_cli.core.state import Materials
    from gsph_cli.core.timestep import ACCELERATION, DENSITY_RATE, time_step_votes

    rng = np.random.default_rng(seed)
    n = 700  # several blocks of the reduction
    h, rho = rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n)
    v_old, v_new = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    drho = rng.normal(size=n) * rng.choice([0.01, 100.0])
    a = np.linalg.norm(v_new - v_old, axis=1) / 0.1
    by_acc, by_rho = 0.25 * np.sqrt(h / a), 0.25 * rho / np.abs(drho)
    st = _state(n, h, rho, np.ones(n), v_new, np.zeros(n, np.int32))
    rates = Rates(np.zeros((n, 2)), drho, np.zeros(n), np.zeros(n), v_old)
    mt = Materials(eos=np.zeros(1, np.int64), par=np.zeros((1, 8)), strength=np.zeros(1, np.int64),
                   strength_par=np.zeros((1, 4)), shear_modulus=np.zeros(1))
    dt, limiter, i = time_step_votes(n, st, mt, 0.3, rates, 0.1, 0.25, False)[2:]
    assert dt == pytest.approx(min(by_acc.min(), by_rho.min()), rel=1e-14)
    if by_acc.min() <= by_rho.min():
        assert limiter == ACCELERATION and i == np.argmin(by_acc)
    else:
        assert limiter == DENSITY_RATE and i == np.argmin(by_rho)


def test_particle_time_steps_are_the_bounds_the_step_takes_the_minimum_of():
    """The diagnosis of a collapsed step ranks particles by their own bounds: CFL h / (c_L + |v|)
    with c_L = sqrt(c^2 + 4G/(3 rho)), and the rate bounds; their minimum is the run's step."""
    from gsph_cli.core.integrate import Rates, cfl_time_step
    from gsph_cli.core.state import Materials
    from gsph_cli.core.timestep import particle_time_steps, time_step_votes

    rng = np.random.default_rng(4)
    n = 600
    h, rho, c = rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n), rng.uniform(1, 3, n)
    mat, shear = rng.integers(0, 2, n).astype(np.int32), np.array([0.0, 5.0])
    v_old, v_new = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    drho = rng.normal(size=n)
    c_l = np.sqrt(c**2 + 4 * shear[mat] / (3 * rho))
    cfl = 0.3 * h / (c_l + np.linalg.norm(v_new, axis=1))
    rate = 0.25 * np.minimum(np.sqrt(h / (np.linalg.norm(v_new - v_old, axis=1) / 0.1)), rho / np.abs(drho))
    out = np.empty(n)
    st = _state(n, h, rho, c, v_new, mat)
    rates = Rates(np.zeros((n, 2)), drho, np.zeros(n), np.zeros(n), v_old)
    mt = Materials(eos=np.zeros(2, np.int64), par=np.zeros((2, 8)), strength=np.zeros(2, np.int64),
                   strength_par=np.zeros((2, 4)), shear_modulus=shear)
    particle_time_steps(n, st, mt, 0.3, rates, 0.1, 0.25, out, False)
    np.testing.assert_allclose(out, np.minimum(cfl, rate), rtol=1e-14)
    dt_cfl, i_cfl = cfl_time_step(n, st, mt, 0.3)
    assert dt_cfl == cfl.min() and i_cfl == np.argmin(cfl)
    votes = time_step_votes(n, st, mt, 0.3, rates, 0.1, 0.25, False)
    assert votes[:2] == (dt_cfl, i_cfl)  # the one-pass vote's CFL part is cfl_time_step's
    assert out.min() == min(dt_cfl, votes[2])
    particle_time_steps(n, st, mt, 0.3, rates, 0.1, 0.0, out, False)  # rate limit off
    np.testing.assert_allclose(out, cfl, rtol=1e-14)


def test_rz_hoop_time_step_bound():
    """rz adds dt <= HOOP_CFL r / (c + |v_r|), r floored at AXIS_FLOOR h as in the hoop terms:
    the vote names it (HOOP) and its particle, the diagnosis's own bounds include it, and a
    planar vote of the same state does not see it."""
    from gsph_cli.core.integrate import Rates, cfl_time_step
    from gsph_cli.core.state import Materials
    from gsph_cli.core.timestep import HOOP, HOOP_CFL, particle_time_steps, time_step_votes
    from gsph_cli.physics.axisymmetric import AXIS_FLOOR

    rng = np.random.default_rng(8)
    n = 700
    h, rho, c = rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n), rng.uniform(1, 3, n)
    v = rng.normal(size=(n, 2))
    x = np.stack([h * rng.uniform(-0.1, 1.0, n), rng.uniform(0, 1, n)], axis=1)  # some on the axis's far side
    hoop = HOOP_CFL * np.maximum(np.abs(x[:, 0]), AXIS_FLOOR * h) / (c + np.abs(v[:, 0]))
    st = _state(n, h, rho, c, v, np.zeros(n, np.int32))._replace(x=x)
    rates = Rates(np.zeros((n, 2)), np.zeros(n), np.zeros(n), np.zeros(n), v.copy())  # no rate bounds
    mt = Materials(eos=np.zeros(1, np.int64), par=np.zeros((1, 8)), strength=np.zeros(1, np.int64),
                   strength_par=np.zeros((1, 4)), shear_modulus=np.zeros(1))
    dt, limiter, i = time_step_votes(n, st, mt, 0.3, rates, 0.1, 0.25, True)[2:]
    assert dt == pytest.approx(hoop.min(), rel=1e-14) and limiter == HOOP and i == np.argmin(hoop)
    assert time_step_votes(n, st, mt, 0.3, rates, 0.1, 0.25, False)[2] == np.inf  # planar: no hoop bound
    out = np.empty(n)
    particle_time_steps(n, st, mt, 0.3, rates, 0.1, 0.25, out, True)
    cfl = 0.3 * h / (c + np.linalg.norm(v, axis=1))
    np.testing.assert_allclose(out, np.minimum(cfl, hoop), rtol=1e-14)
    assert cfl_time_step(n, st, mt, 0.3)[0] == pytest.approx(cfl.min(), rel=1e-14)


def _impact_run(out, reorder_every, monkeypatch, extra=()):
    """The 2D impact at 1 mm spacing for 36 steps, a snapshot every 6: the disc crosses cell
    rows, so the cell order changes from one re-sort to the next."""
    monkeypatch.setattr("gsph_cli.runner.simulation.REORDER_EVERY", reorder_every)
    args = ["run", "--quiet", "--set", "bodies.*.spacing=1e-3", "--set", "case.t_end=1.35e-6",
            "--set", "output.every=0", "--set", "output.every_steps=6", "--out", str(out), *extra,
            str(IMPACT_DECK)]
    assert main(args) == 0
    return sorted(out.glob("snap_*.h5"))


def test_reorder_mid_run_restarts_bitwise_and_changes_only_round_off(tmp_path, monkeypatch):
    """The runner re-sorts the particles into cell order every REORDER_EVERY steps. A restart
    from a snapshot between two re-sorts keeps the snapshot's order and re-sorts at the same
    steps, so it repeats the uninterrupted run bit for bit; and the re-sorts change the
    physics only by round-off (the sort is stable: within a cell the order is kept, and so
    is the order of each gather's sum, except where a cell gathers particles from cells
    that were apart)."""
    monkeypatch.chdir(tmp_path)
    full = _impact_run(tmp_path / "full", 4, monkeypatch)
    first, last = read_snapshot(full[0]), read_snapshot(full[-1])
    assert last["step"] >= 30
    assert not np.array_equal(first["fields"]["particle_id"], last["fields"]["particle_id"])  # re-sorted
    middle = next(f for f in full if read_snapshot(f)["step"] == 6)  # 2 steps after a re-sort
    shutil.copytree(tmp_path / "full", tmp_path / "part")
    _impact_run(tmp_path / "part", 4, monkeypatch, ["--restart", str(tmp_path / "part" / middle.name)])
    again = _last_snapshot(tmp_path / "part")
    for name, value in _fields(last).items():
        np.testing.assert_array_equal(value, _fields(again)[name], err_msg=name)
    never = read_snapshot(_impact_run(tmp_path / "never", 10**9, monkeypatch)[-1])
    assert never["step"] == last["step"]
    a, b = np.argsort(last["fields"]["particle_id"]), np.argsort(never["fields"]["particle_id"])
    for name, value in _fields(last).items():
        ref = _fields(never)[name][b]
        np.testing.assert_allclose(value[a], ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max(), err_msg=name)


# -- restarts from snapshots that do not belong -----------------------------------------

def _edit(path, name, value=None, attr=False, group=False):
    import h5py

    with h5py.File(path, "r+") as f:
        target = f.attrs if attr else f
        if not attr:
            del f[name]
        elif name in f.attrs:
            del f.attrs[name]
        if group:
            f.create_group(name)
        elif value is not None:
            target[name] = value


HOSTILE_SNAPSHOTS = {  # edit of snap_00001.h5 -> words the refusal must contain
    "material_id out of range": (lambda s: _edit(s, "material_id", np.full(120, 7, dtype=np.int32)), "material_id"),
    "time NaN": (lambda s: _edit(s, "time", np.nan, attr=True), "time"),
    "time negative": (lambda s: _edit(s, "time", -1.0, attr=True), "time"),
    "time a string": (lambda s: _edit(s, "time", "0.01", attr=True), "time: must be a number"),
    "time an array": (lambda s: _edit(s, "time", np.zeros(3), attr=True), "time: must be a number"),
    "step missing": (lambda s: _edit(s, "step", attr=True), "step: missing"),
    "position a group": (lambda s: _edit(s, "position", group=True), "position: must be a dataset"),
    "density (N, 2)": (lambda s: _edit(s, "density", np.ones((120, 2))), "density: must have shape"),
    "density as integers": (lambda s: _edit(s, "density", np.ones(120, dtype=np.int64)), "density: must hold"),
    "zero smoothing lengths": (lambda s: _edit(s, "smoothing_length", np.zeros(120)), "smoothing_length: must be > 0"),
    "infinite pressure": (lambda s: _edit(s, "pressure", np.full(120, np.inf)), "pressure: must be finite"),
    "2D positions": (lambda s: _edit(s, "position", np.ones((120, 3))), "position: has components beyond"),
    "2D snapshot": (lambda s: _edit(s, "dimension", 2, attr=True), "the snapshot is 2D"),
    "duplicate particle ids": (lambda s: _edit(s, "particle_id", np.zeros(120, dtype=np.int64)), "particle_id"),
    "initial totals garbage": (lambda s: _edit(s, "initial_totals", "{", attr=True), "initial_totals"),
    "another run": (lambda s: _edit(s, "run_id", "0" * 32, attr=True), "holds another run"),
    "no run id": (lambda s: _edit(s, "run_id", attr=True), "run_id: missing"),
    "changed material constant": (lambda s: _edit(s, "deck", (s.parent / "deck.toml").read_text().replace(
        "gamma = 1.4", "gamma = 1.6"), attr=True), "materials.gas.eos.gamma: 1.6 in the snapshot, 1.4 now"),
    "not HDF5": (lambda s: s.write_bytes(b"not hdf5"), "cannot read it"),
}


@pytest.fixture
def run_to_restart(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 0
    return tmp_path / "out"


@pytest.mark.parametrize("case", sorted(HOSTILE_SNAPSHOTS))
def test_a_restart_from_a_snapshot_that_does_not_belong_is_refused(case, run_to_restart, small_deck, capsys):
    edit, words = HOSTILE_SNAPSHOTS[case]
    snap = run_to_restart / "snap_00001.h5"
    edit(snap)
    before = {p.name: p.read_bytes() for p in run_to_restart.iterdir()}
    assert main(["run", "--quiet", "--restart", str(snap), str(small_deck)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err, err
    assert {p.name: p.read_bytes() for p in run_to_restart.iterdir()} == before


def test_force_restart_accepts_a_changed_deck_and_says_what_differs(run_to_restart, small_deck, capsys):
    snap = run_to_restart / "snap_00001.h5"
    args = ["run", "--quiet", "--set", "scheme.cfl=0.2", "--restart", str(snap), str(small_deck)]
    assert main(args) == 2
    assert "scheme.cfl: 0.3 in the snapshot, 0.2 now" in capsys.readouterr().err
    assert main(args[:1] + ["--force-restart"] + args[1:]) == 0
    assert "warning" in capsys.readouterr().err and "cfl = 0.2" in (run_to_restart / "deck.toml").read_text()
    # t_end and the output keys may change without --force-restart
    assert main(["run", "--quiet", "--set", "case.t_end=0.06", "--set", "output.every=0.01", "--restart",
                 str(snap), str(small_deck)]) == 0


def test_a_restart_with_other_formats_leaves_no_index_naming_deleted_files(run_to_restart, small_deck):
    snap = run_to_restart / "snap_00001.h5"
    assert main(["run", "--quiet", "--set", "output.formats=['hdf5']", "--restart", str(snap), str(small_deck)]) == 0
    for index in ("series.xdmf", "series.pvd"):
        text = (run_to_restart / index).read_text()
        named = [m for m in __import__("re").findall(r"snap_\d+\.(?:h5|vtu)", text)]
        assert named and all((run_to_restart / n).exists() for n in named), (index, named)
    assert not (run_to_restart / "snap_00002.vtu").exists()


# -- signals outside the stepping loop, kills, full disks ---------------------------------

def _gsph(tmp_path, *args, pre="", env=None):
    """gsph run in a subprocess; pre: Python run first (to patch the package)."""
    code = f"import sys\n{pre}\nfrom gsph_cli.cli import main\nsys.exit(main())\n"
    return subprocess.Popen([sys.executable, "-c", code, "run", "--quiet", *args], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _no_temps(out):
    return not [p.name for p in out.iterdir() if p.name.startswith(".")]


def test_sigint_during_start_up_exits_130_with_a_summary(small_deck, tmp_path):
    """A cold JIT cache: the signal arrives while the core compiles, and is acted on at once."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cold_cache")}
    proc = _gsph(tmp_path, str(small_deck), env=env)
    deadline = time.time() + 120
    while not (tmp_path / "out" / "gsph_run.txt").exists():
        assert proc.poll() is None and time.time() < deadline, proc.stderr.read() if proc.poll() else "too slow"
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.01)
    proc.send_signal(signal.SIGINT)  # a second signal is absorbed
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["exit_code"] == 130
    assert _no_temps(tmp_path / "out")


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signals_during_the_final_write_exit_with_the_signals_code(signum, code, small_deck, tmp_path):
    """Two signals while the last snapshot is written: it is written whole, and the summary."""
    pre = f"""
import os
from gsph_cli.output import series
real = series.SnapshotSeries.write
def write(self, **kw):
    if kw["time"] >= 0.05:
        os.kill(os.getpid(), {int(signum)})
        os.kill(os.getpid(), {int(signum)})
    return real(self, **kw)
series.SnapshotSeries.write = write
"""
    proc = _gsph(tmp_path, str(small_deck), pre=pre)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code and "Traceback" not in err, err
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["exit_code"] == code and summary["status"] == "completed"
    assert read_snapshot(out / "snap_00002.h5")["time"] == pytest.approx(0.05) and _no_temps(out)


def test_history_survives_a_kill_after_a_snapshot_and_stale_temps_go(small_deck, tmp_path):
    """SIGKILL right after a snapshot's rename: the restart from it has every step's row once."""
    pre = """
import os, signal
from gsph_cli.output import series
real = series.SnapshotSeries.write
def write(self, **kw):
    out = real(self, **kw)
    if kw["step"] >= 20:
        os.kill(os.getpid(), signal.SIGKILL)
    return out
series.SnapshotSeries.write = write
"""
    args = ["--set", "output.every=0", "--set", "output.every_steps=10", str(small_deck)]
    proc = _gsph(tmp_path, *args, pre=pre)
    proc.communicate(timeout=300)
    assert proc.returncode == -signal.SIGKILL
    out = tmp_path / "out"
    for name in (".history.csv.999999999.tmp", f".snap_00005.h5.{os.getpid()}.tmp", ".summary.json.1.tmp"):
        (out / name).write_text("stale")
    last = sorted(out.glob("snap_*.h5"))[-1]
    assert read_snapshot(last)["step"] == 20
    restart = _gsph(tmp_path, "--restart", str(last), *args)
    _, err = restart.communicate(timeout=300)
    assert restart.returncode == 0, err
    steps = np.genfromtxt(out / "history.csv", delimiter=",", names=True)["step"]
    summary = json.loads((out / "summary.json").read_text())
    assert steps.tolist() == list(range(summary["steps"] + 1))
    assert _no_temps(out)


@pytest.mark.parametrize("victim", ["deck.toml", "history.csv", "snap_00001.h5"])
def test_a_full_disk_on_any_file_exits_4_with_a_summary(victim, small_deck, tmp_path, monkeypatch, capsys):
    import errno

    from gsph_cli.output import atomic

    real_open, real_fdopen = atomic.open_exclusive, os.fdopen

    def open_exclusive(path, mode="wb"):
        if victim in str(path):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_open(path, mode)

    def fdopen(fd, mode="r", *a, **k):  # history.csv is appended to, not replaced
        fh = real_fdopen(fd, mode, *a, **k)
        if victim == "history.csv" and "a" in mode and os.readlink(f"/proc/self/fd/{fd}").endswith(victim):
            fh.close()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return fh

    for module in ("gsph_cli.output.atomic", "gsph_cli.output.hdf5", "gsph_cli.output.series"):
        monkeypatch.setattr(f"{module}.open_exclusive", open_exclusive)
    monkeypatch.setattr("gsph_cli.runner.simulation.os.fdopen", fdopen)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 4
    err = capsys.readouterr().err
    assert "No space left on device" in err and victim in err and "Traceback" not in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "output failed" and summary["exit_code"] == 4 and victim in summary["error"]
    if victim == "snap_00001.h5":
        assert read_snapshot(tmp_path / "out" / "snap_00000.h5")["step"] == 0


def test_every_step_output_rewrites_the_index_rarely(small_deck, tmp_path, monkeypatch):
    """output.every_steps = 1: the XDMF/PVD are rewritten every few seconds, not per snapshot,
    and at the end name every snapshot."""
    from gsph_cli.output.series import SnapshotSeries

    staged = []
    real = SnapshotSeries._stage_text
    monkeypatch.setattr(SnapshotSeries, "_stage_text", lambda self, final, text: (staged.append(final.name),
                                                                                 real(self, final, text)))
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--set", "output.every_steps=1", str(small_deck)]) == 0
    snaps = sorted((tmp_path / "out").glob("snap_*.h5"))
    assert len(snaps) > 40 and staged.count("series.xdmf") <= 5
    root = ET.parse(tmp_path / "out" / "series.xdmf").getroot()
    assert len([t for t in root.iter("Time")]) == len(snaps)


@pytest.mark.parametrize("kind", ["fifo", "folder", "long name", "missing"])
def test_a_restart_from_something_that_is_no_file_is_refused(kind, small_deck, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / ("x" * 300 if kind == "long name" else kind)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    assert main(["run", "--quiet", "--restart", str(path), str(small_deck)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --restart {path}") and "Traceback" not in err
    assert not (tmp_path / "out").exists()
