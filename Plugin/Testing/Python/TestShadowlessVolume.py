"""The "Shadowless Volume" representation in pvpython / pvbatch: it is in the
Representation menu of image data next to Volume, renders the CT with the ct-bone colour
and opacity maps like the committed baseline, passes every panel property on to the
mapper's setter of the same name, and turns bad values into clamps or clear errors.

Usage (ctest): pvpython|pvbatch TestShadowlessVolume.py [--wrong-baseline]
--wrong-baseline compares the first image with a deliberately wrong baseline (the right
one flipped upside down); ctest expects that comparison to fail.
"""
import sys
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402

pc.load_plugin()
view, display, source, lut, pwf = pc.show_ct()

available = display.GetProperty("Representation").Available
for wanted in ("Volume", pc.REPRESENTATION):
    if wanted not in available:
        pc.fail(f"{wanted!r} is not in the Representation menu: {available}")
# The panel: the loaded proxy has the group with the mapper's properties, expert ones advanced.
groups = {}
for i in range(display.SMProxy.GetNumberOfPropertyGroups()):
    g = display.SMProxy.GetPropertyGroup(i)
    groups[g.GetXMLLabel()] = [g.GetPropertyName(j) for j in range(g.GetNumberOfProperties())]
panel = groups.get("Shadowless (ambient field)")
if not panel or len(panel) != 26 or "NumberOfLights" not in panel or "KeyLights" not in panel:
    pc.fail(f"no panel group 'Shadowless (ambient field)' with the 26 properties: {sorted(groups)}")
advanced = [n for n in panel if display.GetProperty(n).SMProperty.GetPanelVisibility() == "advanced"]
if "NumberOfLights" in advanced or "DiscRadiusScale" not in advanced:
    pc.fail(f"advanced properties: {advanced}")
if "Volume Rendering" not in groups or "ScalarOpacityFunction" not in groups["Volume Rendering"]:
    pc.fail("the Volume representation's opacity-map group is missing")
rep, mapper = pc.server_mapper(display)
if mapper.GetClassName() != "vtkOpenGLAmbientFieldVolumeMapper":
    pc.fail(f"the representation renders with {mapper.GetClassName()}")

simple.Render(view)
if mapper.GetLastErrorText():
    pc.fail("mapper error: " + mapper.GetLastErrorText())
if "--wrong-baseline" in sys.argv:
    pc.check_image(view, "ShadowlessVolume", baseline="ShadowlessVolumeWrong")
    pc.fail("the image passed against the wrong baseline: the comparison cannot fail")
else:
    pc.check_image(view, "ShadowlessVolume")

# Panel properties -> the mapper's setters (names as the VTK setters).
display.NumberOfLights = 24
display.Dim1 = 0.9
display.Dim2 = 0.3
display.AmbientInterpolation = "Inverse distance (Eq 13)"
display.LightSet = "Fibonacci"
simple.Render(view)
got = (mapper.GetNumberOfLights(), mapper.GetDim1(), mapper.GetDim2(),
       mapper.GetAmbientInterpolation(), mapper.GetLightSet())
expected = (24, 0.9, 0.3, mapper.INVERSE_DISTANCE, mapper.FIBONACCI)
if got != expected:
    pc.fail(f"mapper state {got} after the property edits, expected {expected}")
pc.check_image(view, "ShadowlessVolumeEdited")

# Out-of-range values are clamped by the mapper to the limits the XML documents.
display.NumberOfLights = 100000
display.Dim1 = -3.0
if (mapper.GetNumberOfLights(), mapper.GetDim1()) != (mapper.GetNumberOfLightsMaxValue(), 0.0):
    pc.fail(f"out-of-range values not clamped: {mapper.GetNumberOfLights()}, {mapper.GetDim1()}")
display.NumberOfLights = 24
display.Dim1 = 0.9

# An unsupported blend mode is an error the mapper reports (and draws nothing), no crash.
display.BlendMode = "Isosurface"
simple.Render(view)
if "blend mode" not in mapper.GetLastErrorText():
    pc.fail(f"no clear error for isosurface blending: {mapper.GetLastErrorText()!r}")
display.BlendMode = "Composite"
simple.Render(view)
if mapper.GetLastErrorText():
    pc.fail("error left after restoring composite blending: " + mapper.GetLastErrorText())
pc.check_image(view, "ShadowlessVolumeEdited")
print("TestShadowlessVolume: ok")
