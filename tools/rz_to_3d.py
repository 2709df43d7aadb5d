#!/usr/bin/env python3
"""Sweep an (r, z) snapshot about its axis into a 3D VTU (gsph_cli.analysis.revolve), to see the
whole body in ParaView.

    python tools/rz_to_3d.py out/taylor_bar_copper_rz/snap_00008.h5 [-o bar_3d.vtu]
"""

import argparse
from pathlib import Path

from gsph_cli.analysis.revolve import revolve
from gsph_cli.analysis.run_reader import RunReader, RunReadError
from gsph_cli.output import Field
from gsph_cli.output.vtk import write_vtu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot", type=Path)
    ap.add_argument("-o", "--out", type=Path, default=None, help="default: SNAPSHOT with _3d.vtu")
    args = ap.parse_args()
    try:
        snap = RunReader.read(args.snapshot)
    except RunReadError as exc:
        raise SystemExit(f"error: {exc}") from None
    deck = snap["deck"]
    if deck["case"].get("geometry") != "rz":
        raise SystemExit(f"{args.snapshot}: not an rz run (case.geometry = {deck['case'].get('geometry')!r})")
    spacing = min(body["spacing"] for body in deck["bodies"])
    points, fields = revolve(snap["positions"], snap["fields"], spacing)
    out = args.out or args.snapshot.with_name(args.snapshot.stem + "_3d.vtu")
    write_vtu(out, points, [Field(name, data, snap["units"].get(name, "")) for name, data in fields.items()])
    print(f"{out}: {len(points)} particles from {len(snap['positions'])} at t = {snap['time']:.6g} s")


if __name__ == "__main__":
    main()
