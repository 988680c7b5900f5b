"""Benchmark: the 3D overlays of a session of 21, 200 and 1000 measured poses.

Prints, for each size, the time to import the poses into a session while the
GUI runs (document objects, their fits and every view provider's overlay, the
deferred redraws included), the time of one full redraw of the session's frames
(forward kinematics and drawing), the Coin nodes under the session's overlay and
under all the poses' own overlays (hidden, as the import panels leave them), the
time of one offscreen render of the 3D view (900 x 700); then the same with the
session's view property ``EveryNth`` = 10.

Run: /usr/bin/python3 benchmarks/bench_overlays.py  (it starts itself again inside
FreeCAD's GUI under Xvfb; prints its figures, no pass/fail).
"""
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Poses per session; TP_BENCH_SIZES="21,200" runs fewer.
SIZES = tuple(int(v) for v in os.environ.get("TP_BENCH_SIZES", "21,200,1000").split(","))


def relaunch():
    """Run this file inside FreeCAD's GUI on a virtual screen; return its exit code."""
    command = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "freecad",
               os.path.abspath(__file__)]
    # A private HOME: FreeCAD's user settings and addons of the machine stay out of it.
    with tempfile.TemporaryDirectory(prefix="tp-bench-overlays-home-") as home:
        env = dict(os.environ, QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox",
                   TP_BENCH_IN_FREECAD="1", PYTHONUNBUFFERED="1", HOME=home)
        return subprocess.run(command, env=env, timeout=1200).returncode


def count_nodes(node):
    """Coin nodes in the graph under ``node`` (itself included)."""
    total = 1
    if node.isOfType(coin.SoGroup.getClassTypeId()):
        for i in range(node.getNumChildren()):
            total += count_nodes(node.getChild(i))
    return total


def campaign(twin, poses):
    rng = np.random.default_rng(poses)
    h = twin.calibration_motors(poses - 1, rng=rng)
    return twin.measure(h, rng=rng), {k: row for k, row in enumerate(h)}


def render(view, name):
    """Seconds of one offscreen render of the 3D view (900 x 700), saved as ``name``."""
    Gui.SendMsgToActiveView("ViewFit")
    image = os.path.join(tempfile.gettempdir(), name)
    t = time.perf_counter()
    view.saveImage(image, 900, 700, "White")
    return time.perf_counter() - t, image


def bench(size, twin, out):
    measurements, motors = campaign(twin, size)
    doc = FreeCAD.newDocument(f"BenchOverlays{size}")
    session = make_session.make_session(doc, twin.nominal, nominal_source="twin")
    vp, vobj = session.ViewObject.Proxy, session.ViewObject
    t = time.perf_counter()
    created = make_measurements.import_measurements(session, measurements, motors)
    for measurement in created:          # as the import panels do
        measurement.ViewObject.Visibility = False
    Gui.updateGui()                      # the deferred redraws run
    drawn = len(vp.triads)               # (and would be brought up to date here)
    import_s = time.perf_counter() - t
    t = time.perf_counter()
    vp.redraw()
    redraw_s = time.perf_counter() - t
    session_nodes = count_nodes(vp.root)
    pose_nodes = sum(count_nodes(m.ViewObject.Proxy.root) for m in created)
    view = Gui.activeDocument().activeView()
    render_s, image = render(view, f"tp-bench-overlays-{size}.png")
    print(f"{size:5d} poses: import {import_s:6.2f} s, session redraw {redraw_s * 1e3:7.1f} ms, "
          f"nodes: session {session_nodes:6d}, poses' own {pose_nodes:6d}; "
          f"render {render_s * 1e3:6.1f} ms; {drawn} frames drawn, labelled: "
          f"{vp.triads.labelled}  ({image})", file=out)
    # Every 10th pose: the choice changes, the frames computed are kept.
    t = time.perf_counter()
    vobj.EveryNth = 10
    drawn = len(vp.triads)
    nth_s = time.perf_counter() - t
    render_s, image = render(view, f"tp-bench-overlays-{size}-every10.png")
    print(f"{'':11s} EveryNth 10: redraw {nth_s * 1e3:7.1f} ms, nodes: session "
          f"{count_nodes(vp.root):6d}; render {render_s * 1e3:6.1f} ms; {drawn} frames drawn, "
          f"labelled: {vp.triads.labelled}  ({image})", file=out)
    out.flush()
    FreeCAD.closeDocument(doc.Name)


def main():
    out = sys.__stdout__
    twin = make_twin(seed=0)
    for size in SIZES:
        bench(size, twin, out)
    out.flush()


if not os.environ.get("TP_BENCH_IN_FREECAD"):
    sys.exit(relaunch())
else:  # inside FreeCAD's GUI
    import traceback
    sys.path.insert(0, ROOT)
    import FreeCAD
    import FreeCADGui as Gui
    import numpy as np
    from pivy import coin

    from ThreePlanesWorkbench.document import make_measurements, make_session
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    from ThreePlanesWorkbench.gui import view_hook
    # The private HOME has no addon, so InitGui.py did not run: give the objects their
    # view providers as it does.
    view_hook.install()
    code = 0
    try:
        main()
    except Exception:  # FreeCAD would swallow it and keep the GUI open
        traceback.print_exc(file=sys.__stderr__)
        code = 1
    sys.__stdout__.flush()
    sys.__stderr__.flush()
    os._exit(code)
