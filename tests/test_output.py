"""Tests of the output layer (gsph_cli.output): HDF5 + XDMF, VTU + PVD."""

from __future__ import annotations

import errno
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import meshio
import numpy as np
import pytest

from gsph_cli.output import Field, OutputError, SnapshotSeries, check_writable, read_snapshot
from gsph_cli.output import series as series_mod

ALL = ["hdf5", "xdmf", "vtu"]
REPO = Path(__file__).resolve().parents[1]
CHECK_OUTPUTS = REPO / "tools" / "check_outputs.py"


def make_fields(n: int, seed: int = 0, dim: int = 3) -> list[Field]:
    rng = np.random.default_rng(seed)
    rho = 1.0 + rng.random(n)
    rho[:3] = [np.nan, np.inf, -0.0] if n >= 3 else rho[:3]  # odd bits must survive too
    return [
        Field("density", rho, "kg/m^3"),
        Field("pressure", rng.normal(size=n) * 1e9, "Pa"),
        Field("velocity", rng.normal(size=(n, 3)), "m/s"),
        Field("stress", rng.normal(size=(n, 3, 3)), "Pa"),
        Field("id", np.arange(n, dtype=np.int64) + 7, "1"),
        Field("material", (np.arange(n) % 3).astype(np.int32), "1"),
        Field("h_single", rng.random(n).astype(np.float32), "m"),
    ]


def make_positions(n: int, dim: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed + 100).random((n, dim))


ATTRS = {"deck": '[run]\nname = "é test"\nt_end = 1.0\n' + "# pad\n" * 20000,  # > 64 KiB
         "gsph_version": "0.1.0", "dimension": 3, "units_system": "SI", "cfl": 0.3}


def write_series(out: Path, nsnap: int = 3, n: int = 40, dim: int = 3, formats=ALL,
                 append: bool = False, t0: float = 0.0, attrs=None) -> SnapshotSeries:
    s = SnapshotSeries(out, formats, ATTRS if attrs is None else attrs, append=append)
    for k in range(nsnap):
        s.write(step=10 * k, time=t0 + 0.25 * k, dt=1e-3, positions=make_positions(n, dim, k),
                fields=make_fields(n, k))
    return s


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def temps_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


# ----------------------------------------------------------------- XDMF checks
def check_xdmf(path: Path) -> list[ET.Element]:
    """Parse series.xdmf and check every DataItem names an existing dataset of
    the declared size and type; returns the per-snapshot grids."""
    root = ET.parse(path).getroot()
    assert root.tag == "Xdmf" and root.get("Version", "").startswith("3")
    coll = root.find("./Domain/Grid")
    assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal"
    grids = coll.findall("./Grid")
    for g in grids:
        assert g.get("GridType") == "Uniform"
        float(g.find("Time").get("Value"))
        topo, geom = g.find("Topology"), g.find("Geometry")
        n = int(topo.get("NumberOfElements"))
        assert topo.get("TopologyType") == "Polyvertex" and topo.get("NodesPerElement") == "1"
        assert topo.find("DataItem") is not None, "Polyvertex needs a connectivity DataItem"
        assert geom.get("GeometryType") == "XYZ" and geom.find("DataItem") is not None
        for item in g.iter("DataItem"):
            fname, _, dset = item.text.strip().partition(":")
            assert "/" not in fname, "HDF5 paths relative to the .xdmf"
            h5 = path.parent / fname
            assert h5.exists(), f"{h5} named by the XDMF is missing"
            dims = [int(x) for x in item.get("Dimensions").split()]
            assert dims[0] == n
            with h5py.File(h5, "r") as f:
                assert dset in f, f"{fname}:{dset} missing"
                ds = f[dset]
                assert int(np.prod(dims)) == ds.size
                kind = {"f": "Float", "i": "Int", "u": "UInt"}[ds.dtype.kind]
                assert item.get("NumberType") == kind
                assert int(item.get("Precision")) == ds.dtype.itemsize
                assert item.get("Format") == "HDF"
    return grids


def pvd_entries(path: Path) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


# ---------------------------------------------------------------------- tests
def test_hdf5_round_trip_bitwise(tmp_path):
    n = 57
    s = SnapshotSeries(tmp_path, ["hdf5"], ATTRS)
    pos = make_positions(n, 3)
    fields = make_fields(n)
    written = s.write(step=12, time=0.125, dt=3.5e-4, positions=pos, fields=fields)
    assert written == [tmp_path / "snap_00000.h5"]
    snap = read_snapshot(written[0])
    assert snap["time"] == 0.125 and snap["step"] == 12 and snap["dt"] == 3.5e-4
    assert snap["index"] == 0
    assert snap["attrs"] == ATTRS
    assert same_bits(snap["positions"], pos)
    assert list(snap["fields"]) == [f.name for f in fields]  # order kept
    for f in fields:
        assert same_bits(snap["fields"][f.name], f.data), f.name
        assert snap["units"][f.name] == f.units
    with h5py.File(written[0], "r") as h:
        assert h["position"].dtype == np.float64 and h["position"].shape == (n, 3)
        assert same_bits(h["connectivity"][...], np.arange(n, dtype=np.int64))
        assert h["density"].attrs["units"] == "kg/m^3"
    assert s.files == written


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_positions_and_vectors_padded(tmp_path, dim):
    n = 20
    pos = make_positions(n, dim)
    vel = np.random.default_rng(1).random((n, dim))
    tens = np.random.default_rng(2).random((n, dim, dim))
    s = SnapshotSeries(tmp_path, ALL, {"dimension": dim})
    s.write(step=0, time=0.0, dt=0.1, positions=pos if dim > 1 else pos[:, 0],
            fields=[Field("velocity", vel, "m/s"), Field("S", tens, "Pa")])
    snap = read_snapshot(tmp_path / "snap_00000.h5")
    assert snap["positions"].shape == (n, 3)
    assert np.array_equal(snap["positions"][:, :dim], pos)
    assert not snap["positions"][:, dim:].any()
    assert snap["fields"]["velocity"].shape == (n, 3)
    assert np.array_equal(snap["fields"]["velocity"][:, :dim], vel)
    assert snap["fields"]["S"].shape == (n, 3, 3)
    assert np.array_equal(snap["fields"]["S"][:, :dim, :dim], tens)
    mesh = meshio.read(tmp_path / "snap_00000.vtu")
    assert mesh.points.shape == (n, 3)
    assert np.array_equal(mesh.points[:, :dim], pos)
    check_xdmf(tmp_path / "series.xdmf")


def test_xdmf_structure(tmp_path):
    n = 30
    write_series(tmp_path, nsnap=3, n=n)
    grids = check_xdmf(tmp_path / "series.xdmf")
    assert [float(g.find("Time").get("Value")) for g in grids] == [0.0, 0.25, 0.5]
    for k, g in enumerate(grids):
        # every step has its own geometry and connectivity
        assert g.find("Geometry/DataItem").text == f"snap_{k:05d}.h5:/position"
        assert g.find("Topology/DataItem").text == f"snap_{k:05d}.h5:/connectivity"
        attrs = {a.get("Name"): a for a in g.findall("Attribute")}
        assert list(attrs) == [f.name for f in make_fields(n)]
        for a in attrs.values():
            assert a.get("Center") == "Node"
        kinds = {name: a.get("AttributeType") for name, a in attrs.items()}
        assert kinds["density"] == "Scalar" and kinds["velocity"] == "Vector"
        assert kinds["stress"] == "Tensor"
        assert attrs["stress"].find("DataItem").get("Dimensions") == f"{n} 9"
        for name, prec in (("id", "8"), ("material", "4")):
            item = attrs[name].find("DataItem")
            assert item.get("NumberType") == "Int" and item.get("Precision") == prec
        item = attrs["h_single"].find("DataItem")
        assert item.get("NumberType") == "Float" and item.get("Precision") == "4"


def test_vtu_and_pvd(tmp_path):
    n = 25
    s = write_series(tmp_path, nsnap=3, n=n, formats=["vtu"])
    assert not list(tmp_path.glob("*.h5")) and not (tmp_path / "series.xdmf").exists()
    entries = pvd_entries(tmp_path / "series.pvd")
    assert entries == [(0.0, "snap_00000.vtu"), (0.25, "snap_00001.vtu"),
                       (0.5, "snap_00002.vtu")]
    for k, (_, name) in enumerate(entries):
        mesh = meshio.read(tmp_path / name)
        assert np.array_equal(mesh.points, make_positions(n, 3, k))
        assert len(mesh.cells) == 1 and mesh.cells[0].type == "vertex"
        assert np.array_equal(mesh.cells[0].data[:, 0], np.arange(n))
        for f in make_fields(n, k):
            got = mesh.point_data[f.name]
            want = f.data.reshape(n, 9) if f.data.ndim == 3 else f.data
            assert got.dtype == want.dtype, f.name
            assert same_bits(np.ascontiguousarray(got), want), f.name
    assert set(s.files) == {tmp_path / e[1] for e in entries} | {tmp_path / "series.pvd"}


def test_append_continues_numbering(tmp_path):
    write_series(tmp_path, nsnap=2)
    xdmf_before = check_xdmf(tmp_path / "series.xdmf")
    assert len(xdmf_before) == 2
    s = SnapshotSeries(tmp_path, ALL, ATTRS, append=True)
    assert s.next_index == 2
    assert s.times == [0.0, 0.25]
    written = s.write(step=30, time=0.75, dt=1e-3, positions=make_positions(10, 3),
                      fields=make_fields(10))
    assert tmp_path / "snap_00002.h5" in written and tmp_path / "snap_00002.vtu" in written
    grids = check_xdmf(tmp_path / "series.xdmf")
    assert [g.find("Geometry/DataItem").text.split(":")[0] for g in grids] == \
        ["snap_00000.h5", "snap_00001.h5", "snap_00002.h5"]
    assert pvd_entries(tmp_path / "series.pvd") == [
        (0.0, "snap_00000.vtu"), (0.25, "snap_00001.vtu"), (0.75, "snap_00002.vtu")]
    assert read_snapshot(tmp_path / "snap_00000.h5")["step"] == 0  # untouched
    assert s.files == [tmp_path / "snap_00002.h5", tmp_path / "snap_00002.vtu",
                       tmp_path / "series.xdmf", tmp_path / "series.pvd"]


def test_append_drops_entries_after_restart_time(tmp_path):
    write_series(tmp_path, nsnap=4)  # t = 0, 0.25, 0.5, 0.75
    s = SnapshotSeries(tmp_path, ALL, ATTRS, append=True)
    # restart from a checkpoint at t=0.3: the next snapshot is at t=0.5
    s.write(step=20, time=0.5, dt=1e-3, positions=make_positions(10, 3),
            fields=make_fields(10))
    grids = check_xdmf(tmp_path / "series.xdmf")
    assert [float(g.find("Time").get("Value")) for g in grids] == [0.0, 0.25, 0.5]
    assert [g.get("Name") for g in grids] == ["snap_00000", "snap_00001", "snap_00004"]
    assert pvd_entries(tmp_path / "series.pvd") == [
        (0.0, "snap_00000.vtu"), (0.25, "snap_00001.vtu"), (0.5, "snap_00004.vtu")]
    for k in (2, 3):
        assert not (tmp_path / f"snap_{k:05d}.h5").exists()
        assert not (tmp_path / f"snap_{k:05d}.vtu").exists()
    s.write(step=30, time=0.75, dt=1e-3, positions=make_positions(10, 3),
            fields=make_fields(10))
    assert len(check_xdmf(tmp_path / "series.xdmf")) == 4


def test_append_to_empty_folder_and_fresh_series_clears(tmp_path):
    s = SnapshotSeries(tmp_path / "new", ALL, {}, append=True)
    assert s.next_index == 0
    write_series(tmp_path, nsnap=3)
    (tmp_path / "notes.txt").write_text("keep me")
    s = SnapshotSeries(tmp_path, ALL, ATTRS)  # a new series replaces the old one
    assert not list(tmp_path.glob("snap_*")) and not (tmp_path / "series.xdmf").exists()
    assert (tmp_path / "notes.txt").read_text() == "keep me"
    s.write(step=0, time=0.0, dt=1.0, positions=make_positions(5, 2), fields=[])
    assert len(check_xdmf(tmp_path / "series.xdmf")) == 1


def test_append_recovers_snapshot_missing_from_index(tmp_path):
    """Killed after the .h5/.vtu were renamed in but before the index rewrite."""
    write_series(tmp_path, nsnap=3)
    xdmf = (tmp_path / "series.xdmf").read_bytes()
    pvd = (tmp_path / "series.pvd").read_bytes()
    s = SnapshotSeries(tmp_path, ALL, ATTRS, append=True)
    s.write(step=99, time=1.0, dt=1e-3, positions=make_positions(8, 3), fields=make_fields(8))
    (tmp_path / "series.xdmf").write_bytes(xdmf)  # as if the rewrite never happened
    (tmp_path / "series.pvd").write_bytes(pvd)
    s = SnapshotSeries(tmp_path, ALL, ATTRS, append=True)
    assert s.next_index == 4 and s.times[-1] == 1.0
    s.write(step=120, time=1.25, dt=1e-3, positions=make_positions(8, 3),
            fields=make_fields(8))
    assert len(check_xdmf(tmp_path / "series.xdmf")) == 5
    assert [e[0] for e in pvd_entries(tmp_path / "series.pvd")] == [0.0, 0.25, 0.5, 1.0, 1.25]


def _snapshot_of_folder(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("where", ["hdf5", "vtu", "xdmf-text", "rename-vtu",
                                   "rename-xdmf"])
def test_failed_write_leaves_series_intact(tmp_path, monkeypatch, where):
    s = write_series(tmp_path, nsnap=2)
    before = _snapshot_of_folder(tmp_path)
    enospc = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    if where == "hdf5":  # fail in the middle of the HDF5 file
        real = h5py.Group.create_dataset
        calls = []

        def create_dataset(self, name, *a, **k):
            calls.append(name)
            if len(calls) == 4:
                raise enospc
            return real(self, name, *a, **k)
        monkeypatch.setattr(h5py.Group, "create_dataset", create_dataset)
        bad = "snap_00002.h5"
    elif where == "vtu":  # the VTU writer fails after the HDF5 temp is complete

        def write(path, *a, **k):
            Path(path).write_bytes(b"partial")
            raise enospc
        monkeypatch.setattr(meshio, "write", write)
        bad = "snap_00002.vtu"
    elif where == "xdmf-text":
        real_stage = SnapshotSeries._stage_text

        def stage(self, final, text):
            if final.name == "series.xdmf":
                raise enospc
            return real_stage(self, final, text)
        monkeypatch.setattr(SnapshotSeries, "_stage_text", stage)
        bad = "series.xdmf"
    else:
        target = "snap_00002.vtu" if where == "rename-vtu" else "series.xdmf"
        real_replace = os.replace

        def replace(src, dst):
            if Path(dst).name == target:
                raise OSError(errno.EACCES, os.strerror(errno.EACCES))
            return real_replace(src, dst)
        monkeypatch.setattr(series_mod.os, "replace", replace)
        bad = target

    with pytest.raises(OutputError) as ei:
        s.write(step=20, time=0.5, dt=1e-3, positions=make_positions(40, 3),
                fields=make_fields(40))
    assert bad in str(ei.value) and ei.value.path.name == bad
    assert temps_in(tmp_path) == []
    after = _snapshot_of_folder(tmp_path)
    if where in ("xdmf-text", "rename-xdmf"):
        # the snapshot files are in place; the old index files do not name them
        assert set(after) - set(before) == {"snap_00002.h5", "snap_00002.vtu"}
        assert all(after[k] == v for k, v in before.items())
    else:
        assert after == before  # exactly as before the call
    assert len(check_xdmf(tmp_path / "series.xdmf")) == 2
    for k in range(2):
        read_snapshot(tmp_path / f"snap_{k:05d}.h5")

    monkeypatch.undo()  # the disk is fine again: the series goes on
    s.write(step=30, time=0.75, dt=1e-3, positions=make_positions(40, 3),
            fields=make_fields(40))
    grids = check_xdmf(tmp_path / "series.xdmf")
    entries = pvd_entries(tmp_path / "series.pvd")
    assert len(grids) == len(entries) == (4 if where in ("xdmf-text", "rename-xdmf") else 3)
    assert all((tmp_path / f).exists() for _, f in entries)
    assert temps_in(tmp_path) == []


def test_kill_9_during_writes_leaves_consistent_series(tmp_path):
    """SIGKILL a writer at arbitrary moments, restart it in append mode each time."""
    script = textwrap.dedent("""
        import sys, numpy as np
        from pathlib import Path
        from gsph_cli.output import Field, SnapshotSeries
        out = Path(sys.argv[1])
        s = SnapshotSeries(out, ["hdf5", "xdmf", "vtu"], {"deck": "x"}, append=True)
        n = 60000
        rng = np.random.default_rng(0)
        t = (s.times[-1] + 1.0) if s.times else 0.0
        print("ready", flush=True)
        while True:
            s.write(step=0, time=t, dt=1.0, positions=rng.random((n, 3)),
                    fields=[Field("rho", rng.random(n), "1"),
                            Field("v", rng.random((n, 3)), "1")])
            t += 1.0
    """)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    for delay in (0.15, 0.4, 0.27):
        p = subprocess.Popen([sys.executable, "-c", script, str(tmp_path)],
                             stdout=subprocess.PIPE, env=env)
        assert p.stdout.readline().strip() == b"ready"
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait()
        # every name in the index files exists and is complete
        if (tmp_path / "series.xdmf").exists():
            for g in check_xdmf(tmp_path / "series.xdmf"):
                read_snapshot(tmp_path / g.find("Geometry/DataItem").text.split(":")[0])
        if (tmp_path / "series.pvd").exists():
            for _, name in pvd_entries(tmp_path / "series.pvd"):
                meshio.read(tmp_path / name)
        for h5 in tmp_path.glob("snap_*.h5"):
            read_snapshot(h5)
    s = SnapshotSeries(tmp_path, ALL, {}, append=True)  # cleans the killed writers' temps
    assert temps_in(tmp_path) == []
    assert s.times == sorted(s.times) and len(s.times) > 0


def test_stale_temp_files_removed(tmp_path):
    write_series(tmp_path, nsnap=1)
    dead = tmp_path / ".snap_00001.h5.999999999.tmp"
    dead.write_bytes(b"half")
    foreign = tmp_path / ".something.else.1.tmp"
    foreign.write_bytes(b"not ours")
    SnapshotSeries(tmp_path, ALL, {}, append=True)
    assert not dead.exists() and foreign.exists()


def test_unwritable_folder(tmp_path):
    a_file = tmp_path / "plain_file"
    a_file.write_text("x")
    for bad in (a_file / "out", a_file, Path("/proc/gsph_output_test")):
        with pytest.raises(OutputError) as ei:
            check_writable(bad)
        assert str(bad) in str(ei.value)
        with pytest.raises(OutputError):
            SnapshotSeries(bad, ALL, {})
    check_writable(tmp_path / "deep" / "new" / "dir")
    assert (tmp_path / "deep" / "new" / "dir").is_dir()
    assert list((tmp_path / "deep" / "new" / "dir").iterdir()) == []


def test_invalid_arguments(tmp_path):
    with pytest.raises(ValueError, match="requires"):
        SnapshotSeries(tmp_path, ["xdmf"], {})
    with pytest.raises(ValueError, match="unknown"):
        SnapshotSeries(tmp_path, ["hdf5", "png"], {})
    with pytest.raises(ValueError, match="reserved"):
        SnapshotSeries(tmp_path, ["hdf5"], {"time": 1.0})
    with pytest.raises(TypeError):
        SnapshotSeries(tmp_path, ["hdf5"], {"bad": [1, 2]})
    s = SnapshotSeries(tmp_path, ALL, {})
    pos = make_positions(5, 3)
    for fields in ([Field("rho", np.ones(4), "1")],                       # wrong N
                   [Field("rho", np.ones((5, 4)), "1")],                  # 4 components
                   [Field("position", np.ones(5), "m")],                  # reserved
                   [Field("a/b", np.ones(5), "1")],                       # bad name
                   [Field("rho", np.ones(5), "1"), Field("rho", np.ones(5), "1")],
                   [Field("flag", np.ones(5, dtype=bool), "1")]):          # dtype
        with pytest.raises(ValueError):
            s.write(step=0, time=0.0, dt=1.0, positions=pos, fields=fields)
    with pytest.raises(ValueError):
        s.write(step=0, time=0.0, dt=1.0, positions=np.ones((5, 4)), fields=[])
    assert list(tmp_path.iterdir()) == []  # nothing touched the disk
    assert s.next_index == 0


def test_many_snapshots_write_fast(tmp_path):
    n = 10_000
    s = SnapshotSeries(tmp_path, ALL, ATTRS)
    fields = make_fields(n)
    t0 = time.perf_counter()
    for k in range(5):
        s.write(step=k, time=float(k), dt=1.0, positions=make_positions(n, 3), fields=fields)
    assert (time.perf_counter() - t0) / 5 < 0.5
    assert len(check_xdmf(tmp_path / "series.xdmf")) == 5


def _viewer_available() -> bool:
    return shutil.which("pvpython") is not None or \
        importlib.util.find_spec("vtkmodules") is not None


@pytest.mark.skipif(not _viewer_available(), reason="neither ParaView (pvpython) nor vtk")
def test_paraview_reads_outputs(tmp_path):
    """The real ParaView/VTK readers open the XDMF (all three ParaView XDMF
    readers) and the PVD of a 2D series (a few seconds: one process per reader)."""
    write_series(tmp_path, nsnap=3, n=200, dim=2)
    cmd = [sys.executable, str(CHECK_OUTPUTS), "--min-steps", "3", "--timeout", "60",
           "--require", "density:1", "--require", "velocity:3", "--require", "stress:9",
           "--require", "id:1", "--require", "material:1",
           str(tmp_path / "series.xdmf"), str(tmp_path / "series.pvd")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=150)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip().splitlines()[-1].endswith(" 0 failed"), p.stdout


@pytest.mark.skipif(importlib.util.find_spec("vtkmodules") is None, reason="no vtk wheel")
def test_checker_fails_on_a_missing_snapshot(tmp_path):
    """tools/check_outputs.py sees a step ParaView would load with no points."""
    write_series(tmp_path, nsnap=3, n=50, dim=2, formats=["hdf5", "xdmf"])
    (tmp_path / "snap_00001.h5").unlink()
    p = subprocess.run([sys.executable, str(CHECK_OUTPUTS), "--backend", "vtk", str(tmp_path / "series.xdmf")],
                       capture_output=True, text=True, timeout=150)
    assert p.returncode == 1 and p.stdout.strip().endswith("0 passed, 1 failed"), p.stdout + p.stderr


def test_the_index_files_escape_as_the_standard_library_does():
    """output.markup stands in for xml.sax.saxutils (whose import pulls in urllib and ssl)."""
    from xml.sax.saxutils import escape as sax_escape
    from xml.sax.saxutils import quoteattr as sax_quoteattr

    from gsph_cli.output.markup import escape, quoteattr

    for text in ["", "snap_00001.h5:/position", "a&b<c>d&amp;", 'say "x"', "it's", "both \"'", "tab\tnl\ncr\r"]:
        assert escape(text) == sax_escape(text) and quoteattr(text) == sax_quoteattr(text), text
