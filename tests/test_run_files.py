"""The files of issue 16 (run.log, observables.csv, the rerun folder, the output options)
under the run-folder rules of issue 15 (manifest, --overwrite, restart validation)."""

import xml.etree.ElementTree as ET

import h5py

from gsph_cli.cli import main
from gsph_cli.runner.run_folder import MANIFEST

MONITOR = """
[[probes]]
name = "middle"
point = [0.0]

[observables]
names = ["max_pressure"]
"""


def manifest(folder) -> list[str]:
    return (folder / MANIFEST).read_text().splitlines()[1:]


def test_run_log_and_observables_are_in_the_manifest_and_overwrite_removes_them(small_deck, tmp_path,
                                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    monitored = tmp_path / "monitored.toml"
    monitored.write_text(small_deck.read_text() + MONITOR)
    assert main(["run", "--quiet", str(monitored)]) == 0
    out = tmp_path / "out"
    names = manifest(out)
    assert "run.log" in names and "observables.csv" in names and "summary.json" in names
    assert sorted(p.name for p in out.iterdir()) == sorted(names + [MANIFEST])
    # the same folder, a deck without observables: --overwrite takes observables.csv away too
    assert main(["run", "--quiet", str(small_deck)]) == 2
    assert main(["run", "--quiet", "--overwrite", str(small_deck)]) == 0
    assert not (out / "observables.csv").exists() and (out / "run.log").exists()
    assert "observables.csv" not in manifest(out)


def test_restart_with_other_output_options(small_deck, tmp_path, monkeypatch, capsys):
    """output.* may differ on a restart: precision, compression and vtu_every included; the
    PVD then names only the VTUs that exist, the XDMF only HDF5 files that exist."""
    monkeypatch.chdir(tmp_path)
    every = ["--set", "output.every=0.01"]
    assert main(["run", "--quiet", *every, str(small_deck)]) == 0
    out = tmp_path / "out"
    capsys.readouterr()
    assert main(["run", "--quiet", *every, "--set", "output.precision=float32", "--set",
                 "output.hdf5_compression=gzip", "--set", "output.vtu_every=2", "--set", "output.vtu_compression=none",
                 "--restart", str(out / "snap_00002.h5"), str(small_deck)]) == 0
    assert "differs" not in capsys.readouterr().err
    # snapshots 3-5 (after the restart's time) are dropped; the new ones are numbered 6, 7, 8
    assert sorted(p.name for p in out.glob("snap_*.h5")) == [f"snap_{k:05d}.h5" for k in (0, 1, 2, 6, 7, 8)]
    with h5py.File(out / "snap_00007.h5") as f:
        assert f["density"].dtype.itemsize == 4 and f["density"].compression == "gzip"
    vtus = [ds.get("file") for ds in ET.parse(out / "series.pvd").getroot().iter("DataSet")]
    assert all((out / name).exists() for name in vtus)
    assert sorted(vtus) == sorted(p.name for p in out.glob("snap_*.vtu"))
    assert vtus == [f"snap_{k:05d}.vtu" for k in (0, 1, 2, 6, 8)]  # every 2nd after the restart, and the last
    xdmf = (out / "series.xdmf").read_text()
    assert all(f"{p.name}:" in xdmf for p in out.glob("snap_*.h5")) and "snap_00003.h5" not in xdmf
    assert set(manifest(out)) >= {p.name for p in out.iterdir()} - {MANIFEST}


def test_a_resolved_deck_reruns_into_rerun_and_the_folders_stay_apart(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 0
    out = tmp_path / "out"
    assert main(["run", "--quiet", str(out / "deck.toml")]) == 0
    assert (out / "rerun" / "summary.json").exists() and (out / "rerun" / MANIFEST).exists()
    assert "rerun" not in manifest(out)
    assert main(["run", "--quiet", str(out / "deck.toml")]) == 2  # the rerun holds a run now
    assert main(["run", "--quiet", "--overwrite", str(out / "deck.toml")]) == 0
    assert main(["run", "--quiet", "--overwrite", str(small_deck)]) == 0  # the original run, replaced
    assert (out / "rerun" / "summary.json").exists()  # its sub-folder untouched
