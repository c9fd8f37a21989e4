"""GUI smoke test, run by the paraview client itself:
    paraview --script=TestShadowlessGUI.py --exit
(--exit quits once the startup script has run; the client exits 0 even when the script
raises, so ctest also requires the final "TestShadowlessGUI: ok" line.)
It loads the plugin and the CT in the GUI's builtin session, shows the CT as
"Shadowless Volume" in the GUI's render view, saves a screenshot and checks it: the
representation is in the menu, the precompute ran once without error, and the screenshot
shows the volume (enough lit, non-background pixels). The GUI's view size depends on the
window layout, so this test checks content, not a baseline.
"""
import os
import sys

# The GUI runs startup scripts without __file__: ctest passes the folder.
sys.path.insert(0, os.environ["SHADOWLESS_TESTING_PYTHON"])
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402

pc.load_plugin()
view = simple.GetActiveViewOrCreate("RenderView")
source = pc.open_ct()
display = simple.Show(source, view)
if pc.REPRESENTATION not in display.GetProperty("Representation").Available:
    pc.fail("'Shadowless Volume' is not in the GUI's Representation menu")
display.SetRepresentationType(pc.REPRESENTATION)
pc.apply_ct_bone(display)
view.OrientationAxesVisibility = 0
pc.frame_anterior(view, source)
simple.Render(view)
count = pc.precompute_count(display)
if count != 1:
    pc.fail(f"{count} precomputes after the first GUI render, expected 1")
os.makedirs(pc.TEMP, exist_ok=True)
shot = os.path.join(pc.TEMP, "ShadowlessGUI.png")
simple.SaveScreenshot(shot, view, ImageResolution=[300, 300], OverrideColorPalette="BlackBackground")

from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
r = vtkPNGReader()
r.SetFileName(shot)
r.Update()
rgb = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3].astype(int)
lit = (rgb.max(axis=1) > 60).mean()
warm = ((rgb[:, 0] > rgb[:, 2] + 20) & (rgb[:, 0] > 80)).mean()  # ct-bone is ochre/ivory
print(f"GUI screenshot {shot}: {100 * lit:.1f}% lit pixels, {100 * warm:.1f}% bone-coloured", flush=True)
if not (0.05 < lit < 0.8 and warm > 0.02):
    pc.fail("the GUI screenshot does not show the CT volume")
print("TestShadowlessGUI: ok", flush=True)
