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
    return [n for n in names if not (out_dir(n, coarsen) / "summary.json").exists()
            or not any(out_dir(n, coarsen).glob("snap_*.h5"))]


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


def colour_scale(panels: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]) -> tuple[float, float, str]:
    """(low, high, colour map) from the GSPH panels' values: their 1st to 99th percentiles,
    made symmetric about zero (with a diverging map) when the values take both signs."""
    pooled = np.concatenate([v for name, _, _, v in panels if "gsph" in name] or [v for _, _, _, v in panels])
    lo, hi = np.percentile(pooled, [1, 99])
    if lo < 0 < hi:
        m = max(-lo, hi)
        return -m, m, "RdBu_r"
    return lo, hi, "viridis"


def draw_panels(panels, label: str, png: Path):
    """One panel per configuration, equal in size and aspect, on the same axes and colour scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gsph_cli.post.plot import draw_discs

    lo, hi, cmap = colour_scale(panels)
    xy_all = np.concatenate([x[:, :2] for _, x, _, _ in panels]) * 1e3
    pad = max(dx.max() for _, _, dx, _ in panels) * 1e3
    (x0, y0), (x1, y1) = xy_all.min(axis=0) - pad, xy_all.max(axis=0) + pad
    width = 3.2 * (x1 - x0) / (y1 - y0) + 0.3
    fig, axes = plt.subplots(1, len(panels), figsize=(max(2.5, width) * len(panels) + 1.5, 4.2),
                             sharex=True, sharey=True, squeeze=False)
    for ax, (name, x, dx, v) in zip(axes[0], panels):
        discs = draw_discs(ax, x[:, :2] * 1e3, dx * 1e3, v, cmap=cmap)
        discs.set_clim(lo, hi)
        ax.set_title(name, fontsize=9)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [mm]")
    axes[0][0].set_ylabel("y [mm]")
    fig.colorbar(discs, ax=axes[0].tolist(), label=label, shrink=0.85, extend="both")
    fig.suptitle("colour scale: 1st-99th percentile of the GSPH panels; values beyond it are clipped", fontsize=8)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return axes[0]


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
