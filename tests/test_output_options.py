"""Output size options: float32 fields, HDF5 gzip/lzf, VTU zlib, the VTU of every Nth snapshot."""

import importlib.util
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from gsph_cli.cli import main

CHECK_OUTPUTS = Path(__file__).resolve().parents[1] / "tools" / "check_outputs.py"
SMALL = ["--set", "output.every=0.01"]  # 6 snapshots of the small deck (t_end 0.05)


@pytest.fixture
def compact_run(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", *SMALL, "--set", "output.precision=float32",
                 "--set", "output.hdf5_compression=gzip", "--set", "output.vtu_every=2", str(small_deck)]) == 0
    return tmp_path / "out"


def test_float32_and_gzip_in_the_hdf5(compact_run):
    with h5py.File(compact_run / "snap_00003.h5") as f:
        assert f["density"].dtype == np.float32 and f["velocity"].dtype == np.float32
        assert f["position"].dtype == np.float64  # positions keep their precision
        assert f["particle_id"].dtype == np.int64
        assert f["density"].compression == "gzip"


def test_vtu_of_every_other_snapshot_and_the_last(compact_run):
    h5 = sorted(p.name for p in compact_run.glob("snap_*.h5"))
    vtu = sorted(p.name for p in compact_run.glob("snap_*.vtu"))
    assert len(h5) == 6
    assert vtu == ["snap_00000.vtu", "snap_00002.vtu", "snap_00004.vtu", "snap_00005.vtu"]
    listed = [ds.get("file") for ds in ET.parse(compact_run / "series.pvd").getroot().iter("DataSet")]
    assert listed == vtu
    assert b'compressor="vtkZLibDataCompressor"' in (compact_run / "snap_00000.vtu").read_bytes()[:2000]


def test_defaults_compress_the_vtu_only(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", str(small_deck)]) == 0
    with h5py.File(tmp_path / "out" / "snap_00001.h5") as f:
        assert f["density"].dtype == np.float64 and f["density"].compression is None
    assert b"vtkZLibDataCompressor" in (tmp_path / "out" / "snap_00001.vtu").read_bytes()[:2000]


def test_restart_from_a_float32_snapshot(compact_run, small_deck):
    assert main(["run", "--quiet", *SMALL, "--set", "output.precision=float32", "--set",
                 "output.hdf5_compression=gzip", "--set", "output.vtu_every=2",
                 "--restart", str(compact_run / "snap_00003.h5"), str(small_deck)]) == 0


def test_lzf_is_refused_with_xdmf(small_deck, capsys):
    assert main(["run", "--quiet", "--set", "output.hdf5_compression=lzf", str(small_deck)]) == 2
    assert "output.hdf5_compression: ParaView cannot read lzf" in capsys.readouterr().err


def test_lzf_without_xdmf(small_deck, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--set", "output.hdf5_compression=lzf", "--set", "output.formats=['hdf5']",
                 str(small_deck)]) == 0
    with h5py.File(tmp_path / "out" / "snap_00001.h5") as f:
        assert f["density"].compression == "lzf"


@pytest.mark.skipif(shutil.which("pvpython") is None and importlib.util.find_spec("vtkmodules") is None,
                    reason="neither ParaView (pvpython) nor the vtk wheel")
def test_paraview_reads_the_compact_files(compact_run):
    proc = subprocess.run([sys.executable, str(CHECK_OUTPUTS), "--require", "density:1", "--require", "velocity:3",
                           str(compact_run / "series.xdmf"), str(compact_run / "series.pvd")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
