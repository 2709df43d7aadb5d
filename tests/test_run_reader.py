"""The run-folder reader (gsph_cli.analysis.run_reader) reads what `gsph run` wrote, and the
names of gsph_cli.run_files are the files a run writes."""

import json
import tomllib

import numpy as np
import pytest

from gsph_cli.analysis.run_reader import RunReader, RunReadError
from gsph_cli.cli import main
from gsph_cli.run_files import (DECK, HISTORY, LOG, MANIFEST, PVD, RUN_FILES_RE, SNAPSHOT_RE, SUMMARY, XDMF,
                                snapshot_stem)


@pytest.fixture
def run(small_deck, tmp_path):
    """The small Sod deck: snapshots at t = 0, 0.025, 0.05 in every format."""
    out = tmp_path / "run"
    assert main(["run", "--quiet", "--out", str(out), "--set", 'output.formats=["hdf5", "xdmf", "vtu"]',
                 str(small_deck)]) == 0
    return out


def test_the_run_writes_only_names_of_the_layout(run):
    names = sorted(p.name for p in run.iterdir())
    assert {DECK, HISTORY, LOG, MANIFEST, SUMMARY, XDMF, PVD} <= set(names)
    assert all(RUN_FILES_RE.fullmatch(n) for n in names), names
    assert [n for n in names if SNAPSHOT_RE.fullmatch(n)] == [f"{snapshot_stem(k)}.{ext}" for k in range(3)
                                                            for ext in ("h5", "vtu")]
    manifest = (run / MANIFEST).read_text().splitlines()[1:]
    assert sorted(manifest + [MANIFEST]) == names


def test_the_reader_sees_what_the_run_wrote(run):
    reader = RunReader(run)
    summary = reader.summary()
    assert summary == json.loads((run / SUMMARY).read_text()) and summary["status"] == "completed"
    assert [p.name for p in reader.snapshot_paths()] == [f"{snapshot_stem(k)}.h5" for k in range(3)]
    assert [t for t, _ in reader.snapshot_times()] == pytest.approx([0.0, 0.025, 0.05])
    first, last = reader.first(), reader.last()
    assert first["time"] == 0.0 and last["time"] == pytest.approx(0.05)
    assert last["deck"] == tomllib.loads((run / DECK).read_text()) and last["path"].name == "snap_00002.h5"
    assert reader.nearest(0.03)["path"].name == "snap_00001.h5"
    assert reader.nearest(None)["path"] == last["path"]
    assert [s["time"] for s in reader.snapshots()] == pytest.approx([0.0, 0.025, 0.05])
    history = reader.history()
    assert len(history) == summary["steps"] + 1 and history["time"][-1] == pytest.approx(summary["time"])
    assert np.all(np.diff(history["step"]) == 1)
    assert reader.series_index() == XDMF and reader.has_run()


def test_a_folder_without_a_run_is_named(tmp_path):
    empty = RunReader(tmp_path)
    assert empty.summary() is None and empty.history() is None and empty.series_index() is None
    assert not empty.has_run()
    with pytest.raises(RunReadError, match="holds no HDF5 snapshots"):
        empty.last()
    with pytest.raises(RunReadError, match="is not a folder"):
        RunReader(tmp_path / "missing").snapshot_times()
    (tmp_path / "snap_00000.h5").write_text("not HDF5")
    with pytest.raises(RunReadError, match="snap_00000.h5"):
        empty.first()
