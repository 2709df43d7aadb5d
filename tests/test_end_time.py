"""The run ends exactly at t_end, with one frame per output time and no sliver steps."""

import numpy as np
import pytest

from gsph_cli.cli import main
from gsph_cli.output import read_snapshot
from gsph_cli.runner.simulation import landing_step, next_output_time


def test_last_output_time_is_t_end_not_just_below_it():
    times, t = [], 0.0
    while t < 4e-5:
        t = next_output_time(t, 2e-6, 4e-5)
        times.append(t)
    assert len(times) == 20 and times[-1] == 4e-5


def test_landing_step_never_leaves_a_sliver():
    assert landing_step(0.0, 1.0, 1.0 + 1e-9) == 1.0 + 1e-9  # stretched onto the target
    assert landing_step(0.0, 1.0, 1.5) == 0.75  # two equal steps rather than 1 + 0.5
    assert landing_step(0.0, 1.0, 3.0) == 1.0


def test_taylor_bar_cadence_gives_21_frames_ending_at_t_end(small_deck, tmp_path, monkeypatch):
    """t_end = 40 us written every 2 us (the 2D Taylor bar's cadence): 21 frames, distinct
    times, the last exactly t_end; no step much shorter than the others."""
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--set", "case.t_end=40e-6", "--set", "output.every=2e-6",
                 "--set", "output.formats=['hdf5']", str(small_deck)]) == 0
    times = [read_snapshot(p)["time"] for p in sorted((tmp_path / "out").glob("snap_*.h5"))]
    assert len(times) == 21
    assert times[-1] == 40e-6
    np.testing.assert_allclose(np.diff(times), 2e-6, rtol=1e-9)
    rows = np.genfromtxt(tmp_path / "out" / "history.csv", delimiter=",", names=True)
    assert rows["dt"][1:].min() > 0.4 * 2e-6
    assert rows["time"][-1] == pytest.approx(40e-6, rel=0, abs=0)
