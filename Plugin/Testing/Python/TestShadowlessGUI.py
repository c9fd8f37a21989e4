"""GUI test, run by the paraview client itself:
    paraview --script=TestShadowlessGUI.py
It loads the plugin and the CT in the GUI's builtin session and shows the CT as
"Shadowless Volume". In the GUI the precompute is asynchronous (AsynchronousPrecompute,
on by default): Render() returns before the field exists, and the GUI's own event loop
(Qt) must bring it: the mapper's interactor timer polls the worker and re-renders the view.
So the script only sets things up and ends; a timer of its own on the view's interactor
(fired by the same Qt loop) then checks, step by step:
  1. the first field arrives without any Render() call from the script, and the view then
     shows the volume (enough lit, bone-coloured pixels in a screenshot);
  2. an opacity edit's Render() returns while its precompute still runs (the count has
     not moved: the GUI is free meanwhile), and the new field arrives the same way;
  3. the two screenshots differ.
It prints "TestShadowlessGUI: ok" and exits with os._exit (the client cannot be quit from
Python); ctest requires that line, and its TIMEOUT ends a hung GUI. The view size depends
on the window layout, so this test checks content, not a baseline.
SHADOWLESS_GUI_FULL_CT=1 shows the full-resolution CT instead of the test's subsampled one
(to measure how long the GUI is held: the printed Render() and precompute times).
"""
import os
import sys
import time

# The GUI runs startup scripts without __file__: ctest passes the folder.
sys.path.insert(0, os.environ["SHADOWLESS_TESTING_PYTHON"])
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

TIMEOUT_S = 90.0


def finish(ok, message):
    print(message, flush=True)
    os._exit(0 if ok else 1)


def screenshot(view, name):
    os.makedirs(pc.TEMP, exist_ok=True)
    shot = os.path.join(pc.TEMP, name)
    simple.SaveScreenshot(shot, view, ImageResolution=[300, 300], OverrideColorPalette="BlackBackground")
    r = vtkPNGReader()
    r.SetFileName(shot)
    r.Update()
    return shot, vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3].astype(int)


pc.load_plugin()
view = simple.GetActiveViewOrCreate("RenderView")
source = pc.open_ct([1, 1, 1] if os.environ.get("SHADOWLESS_GUI_FULL_CT") == "1" else pc.SAMPLE_RATE)
display = simple.Show(source, view)
if pc.REPRESENTATION not in display.GetProperty("Representation").Available:
    pc.fail("'Shadowless Volume' is not in the GUI's Representation menu")
display.SetRepresentationType(pc.REPRESENTATION)
if display.AsynchronousPrecompute != 1:
    pc.fail(f"AsynchronousPrecompute is {display.AsynchronousPrecompute}, expected 1 by default")
lut, pwf = pc.apply_ct_bone(display)
view.OrientationAxesVisibility = 0
pc.frame_anterior(view, source)
simple.Render(view)
count = pc.precompute_count(display)
if count != 0:
    pc.fail(f"{count} precomputes right after the first GUI render: it was not asynchronous")

iren = view.GetRenderWindow().GetInteractor()
print(f"GUI interactor: {iren.GetClassName()}", flush=True)
state = {"step": 1, "t0": time.perf_counter(), "first": None}


def tick(obj, event):
    try:
        step(obj)
    except Exception as e:  # a failure inside the Qt loop must still end the process
        finish(False, f"FAILED: {type(e).__name__}: {e}")


def step(obj):
    if time.perf_counter() - state["t0"] > TIMEOUT_S:
        finish(False, f"FAILED: step {state['step']} did not finish in {TIMEOUT_S:.0f} s "
                      f"({pc.precompute_count(display)} precomputes)")
    count = pc.precompute_count(display)
    if state["step"] == 1 and count == 1:
        shot, rgb = screenshot(view, "ShadowlessGUI.png")
        lit = (rgb.max(axis=1) > 60).mean()
        warm = ((rgb[:, 0] > rgb[:, 2] + 20) & (rgb[:, 0] > 80)).mean()  # ct-bone: ochre/ivory
        print(f"first field after {time.perf_counter() - state['t0']:.2f} s of the GUI's own loop "
              f"(its precompute {display.GetPropertyValue('LastPrecomputeSeconds'):.2f} s); "
              f"{shot}: {100 * lit:.1f}% lit pixels, {100 * warm:.1f}% bone-coloured", flush=True)
        if not (0.05 < lit < 0.8 and warm > 0.02):
            finish(False, "FAILED: the GUI screenshot does not show the CT volume")
        state["first"] = rgb
        # An opacity edit: denser bone. Its Render() must not wait for the precompute.
        pwf.Points = [v for x, a in pc.CT_BONE_OPACITY for v in (x, min(1.0, 2.5 * a), 0.5, 0.0)]
        t = time.perf_counter()
        simple.Render(view)
        print(f"the opacity edit's Render() returned in {time.perf_counter() - t:.3f} s "
              "(printed, not asserted)", flush=True)
        after = pc.precompute_count(display)
        if after != 1:
            finish(False, f"FAILED: the opacity edit's Render() returned after {after} precomputes "
                          "(it waited for the field)")
        state["step"], state["t0"] = 2, time.perf_counter()
    elif state["step"] == 2 and count == 2:
        shot, rgb = screenshot(view, "ShadowlessGUIEdited.png")
        diff = abs(rgb - state["first"]).mean()
        print(f"edited field after {time.perf_counter() - state['t0']:.2f} s (its precompute "
              f"{display.GetPropertyValue('LastPrecomputeSeconds'):.2f} s); {shot}: mean "
              f"difference from the first {diff:.2f}/255", flush=True)
        if diff < 1.0:
            finish(False, "FAILED: the opacity edit did not change the GUI's image")
        view.CameraPosition = view.CameraPosition  # a camera-only render, for comparison
        simple.GetActiveCamera().Azimuth(5.0)
        t = time.perf_counter()
        simple.Render(view)
        print(f"a camera move's Render() (no precompute) took {time.perf_counter() - t:.3f} s "
              "(printed, not asserted)", flush=True)
        if pc.precompute_count(display) != 2:
            finish(False, "FAILED: a camera move started a precompute")
        finish(True, "TestShadowlessGUI: ok")
    elif count > state["step"]:
        finish(False, f"FAILED: {count} precomputes at step {state['step']}")


iren.AddObserver("TimerEvent", tick)
iren.CreateRepeatingTimer(200)
# The script ends here; the GUI's event loop runs the rest.
