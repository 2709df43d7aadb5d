#!/usr/bin/env python3
"""Connected fragments and non-affine (clumped) motion of a run's bodies at its last snapshot
(gsph_cli.analysis.fragments): per body, the fragments at a link distance of LINK initial
spacings (default 1.5), the largest ones, the non-affinity D2min and the extent.

    python tools/fragments.py out/impact_gsph [--link 1.5] [--min-size 1]
"""

import argparse
from pathlib import Path

import numpy as np

from gsph_cli.analysis.fragments import bodies_at_end, fragment_sizes, non_affinity
from gsph_cli.analysis.run_reader import RunReadError


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--link", type=float, default=1.5, help="link distance in initial spacings")
    ap.add_argument("--min-size", type=int, default=1, help="smallest fragment counted")
    args = ap.parse_args()
    try:
        _, t, bodies = bodies_at_end(args.out_dir)
    except RunReadError as exc:
        raise SystemExit(f"error: {exc}") from None
    print(f"{args.out_dir} at t = {t * 1e6:.4g} us (link {args.link} spacings)")
    for name, spacing, x0, x1 in bodies:
        sizes = fragment_sizes(x1, args.link * spacing)
        sizes = sizes[sizes >= args.min_size]
        d2 = non_affinity(x0, x1, spacing)
        print(f"  {name:12s} {len(sizes):5d} fragments; largest {sizes[:3].tolist()} of {len(x1)} particles; "
              f"D2min median {np.median(d2):.3f}, > 0.5 for {np.mean(d2 > 0.5):.0%}; "
              f"extent {np.round(np.ptp(x1, axis=0) * 1e3, 2).tolist()} mm")


if __name__ == "__main__":
    main()
