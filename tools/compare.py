#!/usr/bin/env python3
"""The paper's comparisons side by side: GSPH against AVSPH (a, b) = (1, 1) and (2, 2).

    python tools/compare.py taylor [--run]   # section 7.2: pressure; length, face width
    python tools/compare.py impact [--run]   # section 7.3: xx deviatoric stress; fragments, clumping
    python tools/compare.py shear  [--run]   # section 7.4: pressure; shear-layer thickness, viscosity

--run runs the family's decks first (into their output folders, replacing earlier runs);
without it the outputs already there are read. Prints one table of observables and
writes out/compare_<family>.png: one panel per configuration, one colour scale.
"""

import argparse
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np

from gsph_cli.output import read_snapshot

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from tools.fragments import bodies_at_end, fragment_sizes, non_affinity  # noqa: E402
from tools.shear_layer import displacement_thickness, fit_viscosity, nu_from_thickness  # noqa: E402
from tools.taylor_bar import observables as taylor_observables  # noqa: E402

FAMILIES = {
    "taylor": (["taylor_bar_avsph_11", "taylor_bar_avsph_22", "taylor_bar_gsph", "taylor_bar_gsph_mixed"],
               "pressure", "P [GPa]", 1e-9),
    "impact": (["impact_gsph", "impact_avsph_11", "impact_avsph_22"], "stress_deviator", "tau_xx [GPa]", 1e-9),
    "shear": (["shear_gsph_o1", "shear_gsph_o2", "shear_avsph_11", "shear_avsph_22"], "pressure", "P [GPa]", 1e-9),
}


def out_dir(name: str) -> Path:
    return Path(tomllib.loads((ROOT / "decks" / f"{name}.toml").read_text())["output"]["dir"])


def field_of(snap: dict, name: str) -> np.ndarray:
    f = snap["fields"][name]
    return f[:, 0, 0] if f.ndim == 3 else f


def centre_line_displacement(folder: Path) -> tuple[float, np.ndarray, np.ndarray]:
    """(t, y0, X) at the last snapshot: the unwrapped x displacement X of each centre-line
    particle (bodies named centre_line*) against its initial height y0."""
    snaps = [read_snapshot(p) for p in sorted(folder.glob("snap_*.h5"))]
    deck = tomllib.loads(snaps[-1]["attrs"]["deck"])
    names = [b["name"] for b in deck["bodies"]]
    period = deck["periodic"][0]["max"] - deck["periodic"][0]["min"]
    first = snaps[0]
    line = np.isin(first["fields"]["body_id"], [k for k, n in enumerate(names) if n.startswith("centre_line")])
    ids = first["fields"]["particle_id"][line]
    x0, y0 = first["positions"][line, 0], first["positions"][line, 1]
    x_prev, shift = x0.copy(), np.zeros_like(x0)
    for snap in snaps[1:]:  # unwrap by continuity: a snapshot interval moves less than half a period
        order = np.argsort(snap["fields"]["particle_id"])
        k = order[np.searchsorted(snap["fields"]["particle_id"], ids, sorter=order)]
        x = snap["positions"][k, 0]
        shift -= period * np.round((x - x_prev) / period)
        x_prev = x
    return snaps[-1]["time"], y0, x_prev + shift - x0


def shear_viscosity(folder: Path, deck: dict) -> dict:
    """Displacement thickness and fitted Rayleigh viscosity of the centre line: the jump U and
    the strip's stress-free half-width L come from the deck's bodies."""
    t, y0, x = centre_line_displacement(folder)
    vx = [b.get("velocity", [0.0])[0] for b in deck["bodies"]]
    boxes = [b["shape"] for b in deck["bodies"] if b["shape"]["kind"] == "box"]
    half_width = 0.5 * (max(b["max"][1] for b in boxes) - min(b["min"][1] for b in boxes))
    u_jump = max(vx) - min(vx)
    delta = displacement_thickness(y0, x, u_jump, t)
    nu, rms = fit_viscosity(y0, x, u_jump, t, half_width)
    return {"delta* [mm]": f"{delta * 1e3:.3f}", "nu(delta*) [m2/s]": f"{nu_from_thickness(delta, t):.4f}",
            "nu fit [m2/s]": f"{nu:.4f}", "fit rms [mm]": f"{rms * 1e3:.3f}"}


LINKS = (1.2, 1.5, 2.0)  # fragment link distances, in initial spacings: the count's sensitivity


def impact_observables(folder: Path) -> dict:
    """Per body: fragments (largest) at each link distance, and the non-affinity D2min
    (median; share of particles above 0.5 spacing^2), which sees tensile clumping."""
    row = {}
    for name, spacing, x0, x1 in bodies_at_end(folder)[2]:
        sizes = [fragment_sizes(x1, link * spacing) for link in LINKS]
        row[f"{name} fragments (largest) at {'/'.join(map(str, LINKS))}"] = " / ".join(
            f"{len(z)} ({z[0]})" for z in sizes) + f" of {len(x1)}"
        d2 = non_affinity(x0, x1, spacing)
        row[f"{name} D2min median, >0.5"] = f"{np.median(d2):.3f}, {np.mean(d2 > 0.5):.0%}"
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("family", choices=FAMILIES)
    ap.add_argument("--run", action="store_true", help="run the decks first")
    args = ap.parse_args()
    names, field, label, scale = FAMILIES[args.family]
    if args.run:
        for name in names:
            subprocess.run(["gsph", "run", "--quiet", "--overwrite", str(ROOT / "decks" / f"{name}.toml")])
    rows, panels = [], []
    for name in names:
        folder = out_dir(name)
        summary = json.loads((folder / "summary.json").read_text())
        snap = read_snapshot(sorted(folder.glob("snap_*.h5"))[-1])
        status = summary["status"] + (f" ({summary['diagnosis']['check']})" if summary.get("diagnosis") else "")
        row = {"deck": name, "status": status, "t [us]": f"{snap['time'] * 1e6:.3g}", "steps": summary["steps"],
               "wall [s]": f"{summary['wall_seconds']['total']:.0f}",
               "energy drift": f"{summary['conservation']['energy_relative']:.1e}"}
        if args.family == "taylor":
            obs = taylor_observables(folder)
            row |= {"length [mm]": f"{obs['length'] * 1e3:.2f}", "face width [mm]": f"{obs['face'] * 1e3:.2f}"}
        elif args.family == "impact":
            row |= impact_observables(folder)
            d = tomllib.loads(snap["attrs"]["deck"])["case"]["dimension"]
            row["debris extent [mm]"] = str(np.round(np.ptp(snap["positions"][:, :d], axis=0) * 1e3, 1).tolist())
        else:
            row |= shear_viscosity(folder, tomllib.loads(snap["attrs"]["deck"]))
        rows.append(row)
        panels.append((name, snap["positions"], field_of(snap, field) * scale))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(str(r.get(k, "")) for k in keys))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no picture")
        return
    lo = min(np.percentile(v, 1) for _, _, v in panels)
    hi = max(np.percentile(v, 99) for _, _, v in panels)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.5 * len(panels), 5), squeeze=False)
    for ax, (name, x, v) in zip(axes[0], panels):
        sc = ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, c=v, s=1.5, vmin=lo, vmax=hi, cmap="viridis")
        ax.set_title(name, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
    fig.colorbar(sc, ax=axes[0].tolist(), label=label, shrink=0.8)
    png = Path("out") / f"compare_{args.family}.png"
    png.parent.mkdir(exist_ok=True)
    fig.savefig(png, dpi=110, bbox_inches="tight")
    print(f"picture: {png}")


if __name__ == "__main__":
    main()
