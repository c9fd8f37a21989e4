"""Run a plugin test script in pvpython with no X server: load Shadowless's headless EGL
window first (any shadowless.vtk* access loads Shadowless::RenderingHeadless, whose autoinit
makes vtkRenderWindow::New() a vtkHeadlessEGLRenderWindow when DISPLAY is unset), then run
the script unchanged. Usage: pvpython run_headless.py SCRIPT.py (DISPLAY unset).

This is how a pvpython user renders on a server without X: `import shadowless` and touch a
class before creating views. ParaView 5.11 probes its rendering capabilities at start-up,
before any script runs, without a display, and so logs "Some of the representations in this
view require remote rendering which, however, is not available" for volumes; the
rendering itself is unaffected (the images match the Xvfb baselines)."""
import os
import runpy
import sys

if os.environ.get("DISPLAY"):
    print("FAILED: run_headless.py must run without DISPLAY", flush=True)
    os._exit(1)
import shadowless  # noqa: E402

shadowless.vtkHeadlessEGLRenderWindow  # loads the module: headless windows from now on
from vtkmodules.vtkRenderingCore import vtkRenderWindow  # noqa: E402

window = vtkRenderWindow()
print(f"run_headless: vtkRenderWindow() is {window.GetClassName()}", flush=True)
if window.GetClassName() != "vtkHeadlessEGLRenderWindow":
    print("FAILED: the headless EGL window is not the default", flush=True)
    os._exit(1)
del window
script = sys.argv[1]
sys.argv = [script] + sys.argv[2:]
runpy.run_path(script, run_name="__main__")
