"""gsph plot, gsph view and gsph init."""

import shutil
import subprocess
import sys
import tomllib

import matplotlib.image
import pytest

from gsph_cli.cli import main
from gsph_cli.templates import KINDS, template_text

PVPYTHON = shutil.which("pvpython")


def assert_picture(png):
    image = matplotlib.image.imread(png)
    assert image.shape[0] > 250 and image[..., :3].std() > 0.05  # a picture, not a blank page


@pytest.fixture(scope="module")
def bar_run(tmp_path_factory):
    """A coarse, short 2D Taylor bar from the starter deck."""
    folder = tmp_path_factory.mktemp("bar")
    deck = folder / "bar.toml"
    assert main(["init", "taylor_bar_2d", "--out", str(deck)]) == 0
    assert main(["run", "--quiet", "--out", str(folder / "run"), "--set", "bodies.0.spacing=1e-3",
                 "--set", "case.t_end=4e-6", "--set", "output.every=2e-6", str(deck)]) == 0
    return folder / "run"


def test_plot_draws_the_last_snapshot(bar_run, capsys):
    assert main(["plot", str(bar_run)]) == 0
    png = bar_run / "pressure_snap_00002.png"
    assert f"picture: {png}" in capsys.readouterr().out
    assert_picture(png)


def test_plot_picks_the_time_and_field(bar_run, tmp_path):
    for field in ("velocity", "velocity:1", "stress_deviator", "stress_deviator:01", "density"):
        out = tmp_path / f"{field.replace(':', '_')}.png"
        assert main(["plot", str(bar_run), "--field", field, "--time", "2.1e-6", "--out", str(out)]) == 0
        assert_picture(out)


def test_plot_a_1d_run(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 0
    assert main(["plot", "out", "--field", "density", "--out", "rho.png"]) == 0
    assert_picture(tmp_path / "rho.png")


@pytest.mark.parametrize("args, expected", [
    (["--field", "presure"], "--field: no field 'presure'"),
    (["--field", "velocity:7"], "--field: 'velocity:7': no such component"),
    (["--field", "density:1"], "--field: 'density:1': no such component"),
])
def test_plot_bad_field_is_named(bar_run, args, expected, capsys):
    assert main(["plot", str(bar_run), *args]) == 2
    assert expected in capsys.readouterr().err


def test_plot_of_a_folder_without_a_run(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "nothing")]) == 2
    assert "RUN:" in capsys.readouterr().err
    assert main(["plot", str(tmp_path)]) == 2
    assert "holds no HDF5 snapshots" in capsys.readouterr().err


def test_view_writes_a_paraview_state(bar_run):
    assert main(["view", str(bar_run), "--field", "velocity"]) == 0
    text = (bar_run / "view.py").read_text()
    assert 'SetRepresentationType("Point Gaussian")' in text
    assert "RADIUS = 0.0005" in text and "TITLE = 'velocity [m/s]'" in text
    assert "SERIES = 'series.xdmf'" in text
    compile(text, "view.py", "exec")


@pytest.mark.skipif(PVPYTHON is None, reason="pvpython not installed")
def test_pvpython_opens_the_state(bar_run, tmp_path):
    assert main(["view", str(bar_run)]) == 0
    proc = subprocess.run([PVPYTHON, str(bar_run / "view.py"), "--check"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("points") == 3 and " 0 points" not in proc.stdout
    if shutil.which("xvfb-run"):  # a real render needs a display
        png = tmp_path / "view.png"
        proc = subprocess.run(["xvfb-run", "-a", PVPYTHON, str(bar_run / "view.py"), "--screenshot", str(png)],
                              capture_output=True, text=True, timeout=180)
        assert proc.returncode == 0, proc.stderr
        assert matplotlib.image.imread(png)[..., :3].std() > 0.05


@pytest.mark.parametrize("kind", KINDS)
def test_starter_decks_run(kind, tmp_path, monkeypatch):
    """Each starter deck validates and runs (here cut to its first 2% of simulated time)."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", kind]) == 0
    assert main(["check", f"{kind}.toml"]) == 0
    t_end = tomllib.loads(template_text(kind))["case"]["t_end"]
    assert main(["run", "--quiet", "--set", f"case.t_end={t_end / 50!r}", f"{kind}.toml"]) == 0
    assert (tmp_path / "out" / kind / "snap_00001.h5").exists()


def test_init_never_replaces_a_file_unasked(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "shock_tube.toml").write_text("mine")
    assert main(["init", "shock_tube"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "shock_tube.toml").read_text() == "mine"
    assert main(["init", "shock_tube", "--force"]) == 0
    assert main(["init", "rocket"]) == 2
    assert "KIND: unknown kind 'rocket'" in capsys.readouterr().err


def test_post_commands_give_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "gsph_cli", "plot", str(tmp_path / "missing")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "error: RUN:" in proc.stderr
