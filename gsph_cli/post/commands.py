"""The command-line side of gsph plot, gsph view and gsph init."""

from pathlib import Path

from rich.console import Console

from gsph_cli.post.fields import PostError

EXIT_BAD_INPUT = 2


def add_post_commands(sub) -> None:
    plot = sub.add_parser("plot", help="draw a PNG of one snapshot of a run (matplotlib)")
    plot.add_argument("run", type=Path, metavar="RUN", help="a run's output folder, e.g. out/sod")
    plot.add_argument("--field", default="pressure",
                      help="field to colour by (default pressure); a vector's magnitude, or NAME:K for a "
                           "component; a tensor's von Mises equivalent, or NAME:IJ")
    plot.add_argument("--time", type=float, default=None, metavar="T",
                      help="the snapshot nearest to T seconds (default: the last)")
    plot.add_argument("--out", type=Path, default=None, help="the PNG (default: RUN/FIELD_snap_NNNNN.png)")
    plot.add_argument("--dpi", type=int, default=110, help="resolution of the PNG (default 110)")
    view = sub.add_parser("view", help="write a ParaView Python state that opens a run's series")
    view.add_argument("run", type=Path, metavar="RUN", help="a run's output folder, e.g. out/sod")
    view.add_argument("--field", default="pressure", help="field to colour by (default pressure)")
    view.add_argument("--out", type=Path, default=None, help="the script (default: RUN/view.py)")
    init = sub.add_parser("init", help="write a commented starter deck that runs as written")
    from gsph_cli.templates import KINDS
    init.add_argument("kind", metavar="KIND", help="one of: " + ", ".join(KINDS))
    init.add_argument("--out", type=Path, default=None, help="the deck file (default: KIND.toml here)")
    init.add_argument("--force", action="store_true", help="replace an existing file")


def run_post_command(args, err: Console) -> int:
    try:
        return {"plot": _plot, "view": _view, "init": _init}[args.command](args)
    except PostError as exc:
        err.print(f"error: {exc}", markup=False, highlight=False)
        return EXIT_BAD_INPUT


def _plot(args) -> int:
    from gsph_cli.post.plot import plot_snapshot

    if not 20 <= args.dpi <= 1000:
        raise PostError(f"--dpi: must be between 20 and 1000, got {args.dpi}")
    print(f"picture: {plot_snapshot(args.run, args.field, args.time, args.out, args.dpi)}")
    return 0


def _view(args) -> int:
    from gsph_cli.post.paraview_state import write_state

    script = write_state(args.run, args.field, args.out)
    print(f"ParaView state: {script}\n  open it with: paraview --script={script}\n"
          f"  or draw it:   pvpython {script} --screenshot picture.png")
    return 0


def _init(args) -> int:
    from gsph_cli.templates import write_template

    path = write_template(args.kind, args.out, args.force)
    print(f"deck: {path}\n  check it: gsph check {path}\n  run it:   gsph run {path}")
    return 0
