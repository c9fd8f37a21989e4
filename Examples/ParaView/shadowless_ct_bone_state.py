# ParaView Python state: the chest CT as "Shadowless Volume" with the ct-bone preset.
#
# Open it in the GUI (File > Load State..., pick this .py), or run it:
#   PV_PLUGIN_PATH=build/lib/paraview-5.11/plugins/ShadowlessPlugin paraview --state=Examples/ParaView/shadowless_ct_bone_state.py
#   SHADOWLESS_SCREENSHOT=ct_bone.png pvbatch Examples/ParaView/shadowless_ct_bone_state.py
# (everything that renders needs X: prefix with xvfb-run -a -s "-screen 0 1280x1024x24 -noreset"
# on a machine without a display.)
#
# Environment:
#   SHADOWLESS_PLUGIN      the plugin file, when it is not loaded already (PV_PLUGIN_PATH,
#                          Tools > Manage Plugins): build/lib/paraview-5.11/plugins/
#                          ShadowlessPlugin/ShadowlessPlugin.so
#   SHADOWLESS_CT          the CT (default .cache/data/lung1_image.nrrd, which
#                          scripts/setup.sh fetches)
#   SHADOWLESS_SCREENSHOT  if set, save the view there (PNG) after rendering
import os

from paraview.simple import *  # noqa: F401,F403  (the state-file convention)

# ---------------------------------------------------------------- the plugin
plugin = os.environ.get("SHADOWLESS_PLUGIN", "")
if plugin:
    LoadPlugin(plugin, remote=False, ns=globals())
    if servermanager.ActiveConnection.IsRemote():
        LoadPlugin(plugin, remote=True, ns=globals())

# ---------------------------------------------------------------- the data
ct_path = os.environ.get("SHADOWLESS_CT", os.path.join(".cache", "data", "lung1_image.nrrd"))
if not os.path.exists(ct_path):
    raise RuntimeError(f"CT not found: {ct_path} (run scripts/setup.sh or set SHADOWLESS_CT)")
ct = NrrdReader(registrationName="lung1_image.nrrd", FileName=ct_path)

# ---------------------------------------------------------------- the view
view = CreateView("RenderView")
view.ViewSize = [480, 480]
view.OrientationAxesVisibility = 0
view.UseColorPaletteForBackground = 0
view.Background = [0.0, 0.0, 0.0]
layout = CreateLayout("Shadowless CT")
AssignViewToLayout(view=view, layout=layout, hint=0)

display = Show(ct, view, "UniformGridRepresentation")
if "Shadowless Volume" not in display.GetProperty("Representation").Available:
    raise RuntimeError("'Shadowless Volume' is not available: load ShadowlessPlugin first "
                       "(Tools > Manage Plugins, PV_PLUGIN_PATH or SHADOWLESS_PLUGIN)")
display.SetRepresentationType("Shadowless Volume")

# The ct-bone preset of shadowless.core (Rendering/Core/TransferFunction.cpp): opacity per
# millimetre (unit distance 1 mm), albedo colours. Plugin/Testing checks this copy.
CT_BONE_OPACITY = [(-1024, 0.0), (150, 0.0), (300, 0.15), (700, 0.6), (3071, 0.9)]
CT_BONE_COLOR = [(-1024, 0.3, 0.3, 0.3), (150, 0.75, 0.45, 0.25), (300, 0.95, 0.75, 0.5),
                 (700, 1.0, 0.95, 0.85), (3071, 1.0, 1.0, 1.0)]
ColorBy(display, ("POINTS", "ImageScalars"))
lut = GetColorTransferFunction("ImageScalars")
lut.AutomaticRescaleRangeMode = "Never"
lut.ColorSpace = "RGB"
lut.RGBPoints = [v for point in CT_BONE_COLOR for v in point]
pwf = GetOpacityTransferFunction("ImageScalars")
pwf.Points = [v for x, a in CT_BONE_OPACITY for v in (x, a, 0.5, 0.0)]
display.ScalarOpacityUnitDistance = 1.0

# The method's parameters (the defaults of the paper's set-up, written out).
display.NumberOfLights = 72
display.FieldResolutionScale = 0.5
display.Dim1 = 0.6
display.Dim2 = 0.4
display.ShadingMode = "Fusion"

# Anterior view of the chest.
bounds = ct.GetDataInformation().GetBounds()
center = [(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2]
view.CameraFocalPoint = center
view.CameraPosition = [center[0], center[1] - 3.0 * (bounds[3] - bounds[2]), center[2]]
view.CameraViewUp = [0.0, 0.0, 1.0]
ResetCamera(view)
SetActiveView(view)
SetActiveSource(ct)
Render(view)

screenshot = os.environ.get("SHADOWLESS_SCREENSHOT")
if screenshot:
    SaveScreenshot(screenshot, view, ImageResolution=view.ViewSize)
