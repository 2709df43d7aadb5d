#!/usr/bin/env python3
"""The paper's comparisons side by side: GSPH against AVSPH (a, b) = (1, 1) and (2, 2).

    python tools/compare.py taylor [--run]   # section 7.2: pressure; length, face width
    python tools/compare.py impact [--run]   # section 7.3: xx deviatoric stress; fragments, clumping
    python tools/compare.py shear  [--run]   # section 7.4: pressure; shear-layer thickness, viscosity
    python tools/compare.py taylor --run --coarsen 2 --set case.t_end=10e-6   # a quick look

--run runs the family's decks first (with this interpreter's gsph, replacing earlier runs in
their folders); --coarsen F multiplies every body's spacing by F, and those runs go to
out/compare/<deck>_coarse<F>; --set passes overrides to every run. Without --run the
outputs already there are read. Prints one table of observables and writes
out/compare_<family>.png: one panel per configuration, all of one size on the same axes, on
one colour scale taken from the GSPH panels (1st to 99th percentile, symmetric about zero
for a field of both signs), so that AVSPH's noise does not wash out their structure.
"""

import argparse
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np

from gsph_cli.analysis.fragments import impact_observables
from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.analysis.shear_layer import shear_viscosity
from gsph_cli.analysis.taylor_bar import taylor_bar_observables
from gsph_cli.post.panels import draw_panels

ROOT = Path(__file__).resolve().parent.parent

FAMILIES = {
    "taylor": (["taylor_bar_avsph_11", "taylor_bar_avsph_22", "taylor_bar_gsph", "taylor_bar_gsph_mixed"],
               "pressure", "P [GPa]", 1e-9),
    "impact": (["impact_gsph", "impact_avsph_11", "impact_avsph_22"], "stress_deviator", "tau_xx [GPa]", 1e-9),
    "shear": (["shear_gsph_o1", "shear_gsph_o2", "shear_avsph_11", "shear_avsph_22"], "pressure", "P [GPa]", 1e-9),
}


def deck_of(name: str) -> dict:
    return tomllib.loads((ROOT / "decks" / f"{name}.toml").read_text())


def out_dir(name: str, coarsen: float = 1.0) -> Path:
    if coarsen != 1.0:
        return Path("out") / "compare" / f"{name}_coarse{coarsen:g}"
    return Path(deck_of(name)["output"]["dir"])


def run_deck(name: str, coarsen: float, overrides: list[str]) -> int:
    """Run one deck of the family with the gsph of this interpreter; its exit code."""
    sets = [f"bodies.{k}.spacing={b['spacing'] * coarsen!r}" for k, b in enumerate(deck_of(name)["bodies"])] \
        if coarsen != 1.0 else []
    cmd = [sys.executable, "-m", "gsph_cli", "run", "--quiet", "--overwrite", "--out", str(out_dir(name, coarsen))]
    for item in sets + overrides:
        cmd += ["--set", item]
    return subprocess.run(cmd + [str(ROOT / "decks" / f"{name}.toml")]).returncode


def missing_runs(names: list[str], coarsen: float) -> list[str]:
    return [n for n in names if not RunReader(out_dir(n, coarsen)).has_run()]


def field_of(snap: dict, name: str) -> np.ndarray:
    f = snap["fields"][name]
    return f[:, 0, 0] if f.ndim == 3 else f


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("family", choices=FAMILIES)
    ap.add_argument("--run", action="store_true", help="run the decks first")
    ap.add_argument("--coarsen", type=float, default=1.0, metavar="F",
                    help="with --run: every body's spacing times F (runs into out/compare/)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="with --run: a deck override for every run (repeatable)")
    args = ap.parse_args()
    if not args.coarsen > 0:
        ap.error(f"--coarsen must be > 0, got {args.coarsen}")
    names, field, label, scale = FAMILIES[args.family]
    if args.run:
        failed = [n for n in names if run_deck(n, args.coarsen, args.overrides) not in (0, 3)]  # 3: a result
        if failed:
            print(f"error: gsph run failed for {', '.join(failed)}", file=sys.stderr)
            return 2
    missing = missing_runs(names, args.coarsen)
    if missing:
        print(f"error: not run yet: {', '.join(missing)} (no run in {out_dir(missing[0], args.coarsen)}); run them "
              f"with --run, or gsph run decks/{missing[0]}.toml", file=sys.stderr)
        return 2
    rows, panels = [], []
    for name in names:
        folder = out_dir(name, args.coarsen)
        run = RunReader(folder)
        summary, snap = run.summary(), run.last()
        status = summary["status"] + (f" ({summary['diagnosis']['check']})" if summary.get("diagnosis") else "")
        row = {"deck": name, "status": status, "t [us]": f"{snap['time'] * 1e6:.3g}", "steps": summary["steps"],
               "wall [s]": f"{summary['wall_seconds']['total']:.0f}",
               "energy drift": f"{summary['conservation']['energy_relative']:.1e}"}
        if args.family == "taylor":
            obs = taylor_bar_observables(folder)
            row |= {"length [mm]": f"{obs['length'] * 1e3:.2f}", "face width [mm]": f"{obs['face'] * 1e3:.2f}"}
        elif args.family == "impact":
            row |= impact_observables(folder)
            d = snap["deck"]["case"]["dimension"]
            row["debris extent [mm]"] = str(np.round(np.ptp(snap["positions"][:, :d], axis=0) * 1e3, 1).tolist())
        else:
            row |= shear_viscosity(folder)
        rows.append(row)
        f = snap["fields"]
        panels.append((name, snap["positions"], np.sqrt(f["mass"] / f["density"]), field_of(snap, field) * scale))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(str(r.get(k, "")) for k in keys))
    png = Path("out") / f"compare_{args.family}.png"
    draw_panels(panels, label, png)
    print(f"picture: {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
