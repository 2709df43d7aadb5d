#!/usr/bin/env python3
"""Open a run's series with the readers ParaView uses, and fail if any step is empty.

    python tools/check_outputs.py out/sod/series.xdmf out/sod/series.pvd
    python tools/check_outputs.py --require density:1 --require velocity:3 --min-steps 3 FILE...

Backend: ParaView when `pvpython` is on PATH (every XDMF reader ParaView offers:
XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT; and its PVD reader), else the `vtk` wheel
(vtkXdmfReader, the code behind ParaView's XDMFReader; a PVD's VTU files one by one).
Each file and reader is opened in a child process: an XDMF reader that meets a missing
HDF5 file can crash its process, and that must be a failure, not the end of the check.

A step fails when it has no points, no cells (ParaView's Surface and Points views would
draw nothing), or lacks a required array. Prints one line per file and reader, then
"N passed, M failed"; exit 0 when none failed, 1 otherwise.
"""

import argparse
import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

PARAVIEW_XDMF = ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT")


# -- in the child: read every step, print one JSON line per step ----------------------------
def _leaves(data):
    """The datasets of a possibly composite data object."""
    if data is None:
        return []
    if data.IsA("vtkCompositeDataSet"):
        it = data.NewIterator()
        it.InitTraversal()
        out = []
        while not it.IsDoneWithTraversal():
            out.append(it.GetCurrentDataObject())
            it.GoToNextItem()
        return out
    return [data]


def _describe(time, data) -> dict:
    leaves = _leaves(data)
    arrays = {}
    for leaf in leaves:
        pd = leaf.GetPointData()
        for k in range(pd.GetNumberOfArrays()):
            arrays[pd.GetArrayName(k)] = pd.GetArray(k).GetNumberOfComponents()
    return {"time": time, "points": sum(x.GetNumberOfPoints() for x in leaves),
            "cells": sum(x.GetNumberOfCells() for x in leaves), "arrays": arrays}


def _child_vtk(path: str) -> None:
    if path.endswith(".pvd"):
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

        for ds in ET.parse(path).getroot().iter("DataSet"):
            reader = vtkXMLUnstructuredGridReader()
            reader.SetFileName(str(Path(path).parent / ds.get("file")))
            reader.Update()
            print(json.dumps(_describe(float(ds.get("timestep")), reader.GetOutput())), flush=True)
        return
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
    from vtkmodules.vtkIOXdmf2 import vtkXdmfReader

    reader = vtkXdmfReader()
    reader.SetFileName(path)
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    times = list(info.Get(sddp.TIME_STEPS())) if info.Has(sddp.TIME_STEPS()) else [0.0]
    for t in times:
        reader.UpdateTimeStep(t)
        print(json.dumps(_describe(t, reader.GetOutputDataObject(0))), flush=True)


def _child_paraview(path: str, reader_name: str) -> None:
    from paraview import servermanager, simple

    name_key = "FileNames" if reader_name == "XDMFReader" else "FileName"  # as each reader calls it
    source = getattr(simple, reader_name)(**{name_key: [path]})
    source.UpdatePipelineInformation()
    for t in list(source.TimestepValues) or [0.0]:
        source.UpdatePipeline(t)
        print(json.dumps(_describe(t, servermanager.Fetch(source))), flush=True)


# -- in the parent ------------------------------------------------------------------------
def readers_for(path: str, paraview: bool) -> list[str]:
    if not paraview:
        return ["vtk"]
    return ["PVDReader"] if path.endswith(".pvd") else list(PARAVIEW_XDMF)


def check(path: str, reader: str, pvpython: str | None, required: dict, min_steps: int,
          timeout: float) -> list[str]:
    """The problems of one file read by one reader (empty: it passed)."""
    cmd = [pvpython or sys.executable, __file__, "--child", reader, path]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return [f"no answer within {timeout:g} s"]
    steps = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    problems = []
    if proc.returncode != 0:
        problems.append(f"the reader's process ended with code {proc.returncode}: {proc.stderr.strip()[-300:]}")
    if "ERROR" in proc.stderr or "XdmfError" in proc.stderr:
        problems.append(f"reader error: {proc.stderr.strip()[-300:]}")
    if len(steps) < min_steps:
        problems.append(f"{len(steps)} time steps, expected at least {min_steps}")
    for s in steps:
        if s["points"] == 0 or s["cells"] == 0:
            problems.append(f"t = {s['time']!r}: {s['points']} points, {s['cells']} cells")
        for name, ncomp in required.items():
            have = s["arrays"].get(name)
            if have is None or (ncomp is not None and have != ncomp):
                problems.append(f"t = {s['time']!r}: array {name!r} missing or not {ncomp} components")
    return problems


def parse_required(items: list[str]) -> dict:
    out = {}
    for item in items:
        name, _, ncomp = item.partition(":")
        out[name] = int(ncomp) if ncomp else None
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--require", action="append", default=[], metavar="NAME[:COMPONENTS]",
                    help="a point array every step must have (repeatable)")
    ap.add_argument("--min-steps", type=int, default=1)
    ap.add_argument("--backend", choices=("auto", "paraview", "vtk"), default="auto")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per file and reader")
    args = ap.parse_args(argv)
    pvpython = shutil.which("pvpython") if args.backend != "vtk" else None
    if args.backend == "paraview" and pvpython is None:
        print("check_outputs: --backend paraview, but pvpython is not on PATH", file=sys.stderr)
        return 2
    required, passed, failed = parse_required(args.require), 0, 0
    for path in args.files:
        for reader in readers_for(path, pvpython is not None):
            problems = check(path, reader, pvpython, required, args.min_steps, args.timeout)
            print(f"{'FAIL' if problems else 'ok  '} {path} [{reader}]" + "".join(f"\n     {p}" for p in problems))
            failed += bool(problems)
            passed += not problems
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:  # one file, one reader, in this process
        _, _, child_reader, child_path = sys.argv
        sys.exit(_child_vtk(child_path) if child_reader == "vtk" else _child_paraview(child_path, child_reader))
    sys.exit(main())
