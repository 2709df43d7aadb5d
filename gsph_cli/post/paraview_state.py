"""gsph view: a ParaView Python state for a run folder.

The script loads the run's series (series.xdmf through the Xdmf3 reader, else series.pvd),
draws the particles as Point Gaussian spheres of the particle radius (half the smallest
body spacing), coloured by a field with its units on the colour bar, at the last time.

    paraview --script=out/taylor_bar_gsph/view.py       # the GUI, ready to play
    pvpython out/taylor_bar_gsph/view.py --screenshot p.png   # a picture, no GUI
    pvpython out/taylor_bar_gsph/view.py --check        # print what it loaded, draw nothing
"""

from pathlib import Path

from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.run_files import PVD, XDMF
from gsph_cli.post.fields import PostError, nearest_snapshot

_TEMPLATE = '''\
# ParaView state written by gsph view for the run in {run!r}.
#   paraview --script={script}     (the GUI)
#   pvpython {script} --screenshot picture.png
import os
import sys

from paraview.simple import *  # noqa: F401,F403

RUN = {run_abs!r}
SERIES = {series!r}
FIELD = {field!r}
COMPONENT = {component!r}  # "" for a scalar, "Magnitude" for a vector or tensor
TITLE = {title!r}
RADIUS = {radius!r}  # m: half the particle spacing
DIMENSION = {dimension}


def series_path():
    """The series beside this script if the run folder has moved, else where it was written."""
    here = os.path.dirname(os.path.abspath(globals().get("__file__", RUN)))
    for folder in (here, RUN):
        if os.path.exists(os.path.join(folder, SERIES)):
            return os.path.join(folder, SERIES)
    sys.exit("gsph view: %s not found beside this script nor in %s" % (SERIES, RUN))


path = series_path()
reader = PVDReader(FileName=path) if path.endswith(".pvd") else Xdmf3ReaderS(FileName=[path])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues) or [0.0]
if "--check" in sys.argv:
    for t in times:
        reader.UpdatePipeline(t)
        print("t = %r: %d points" % (t, reader.GetDataInformation().GetNumberOfPoints()))
    sys.exit(0)

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1000, 800]
scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
scene.AnimationTime = times[-1]
display = Show(reader, view)
display.SetRepresentationType("Point Gaussian")
display.GaussianRadius = RADIUS
display.ShaderPreset = "Sphere"
ColorBy(display, ("POINTS", FIELD, COMPONENT) if COMPONENT else ("POINTS", FIELD))
display.RescaleTransferFunctionToDataRange(True, False)
lut = GetColorTransferFunction(FIELD)
bar = GetScalarBar(lut, view)
bar.Title = TITLE
bar.ComponentTitle = ""
bar.WindowLocation = "Any Location"  # at the right edge, clear of the particles
bar.Position = [0.84, 0.1]
bar.ScalarBarLength = 0.8
bar.TitleFontSize = 16
bar.LabelFontSize = 14
bar.RangeLabelFormat = "%-#.3g"
display.SetScalarBarVisibility(view, True)
clock = Show(AnnotateTime(Format="t = {{time:.4g}} s"), view)
clock.FontSize = 16
if DIMENSION < 3:
    view.InteractionMode = "2D"
view.ResetCamera()
view.CameraParallelScale *= 1.15  # room for the time and the colour bar
Render(view)
if "--screenshot" in sys.argv:
    SaveScreenshot(sys.argv[sys.argv.index("--screenshot") + 1], view)
'''


def write_state(run: Path, field: str = "pressure", out: Path | None = None) -> Path:
    """Write the state script for `run`; return its path."""
    snap = nearest_snapshot(run, None)
    if field not in snap["fields"]:
        raise PostError(f"--field: no field {field!r} in {snap['path'].name}; it has "
                        + ", ".join(sorted(snap["fields"])))
    series = RunReader(run).series_index()
    if series is None:
        raise PostError(f"RUN: {run} has neither {XDMF} nor {PVD} (output.formats)")
    deck = snap["deck"]
    units = snap["units"].get(field, "")
    script = out if out is not None else run / "view.py"
    text = _TEMPLATE.format(
        run=str(run), run_abs=str(run.resolve()), script=str(script), series=series, field=field,
        component="Magnitude" if snap["fields"][field].ndim > 1 else "",
        title=f"{field} [{units}]" if units and units != "1" else field,
        radius=0.5 * min(b["spacing"] for b in deck["bodies"]), dimension=deck["case"]["dimension"])
    try:
        script.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise PostError(f"--out: cannot write {script}: {exc.strerror or exc}") from None
    return script
