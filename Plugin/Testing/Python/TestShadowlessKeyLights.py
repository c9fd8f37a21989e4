"""ParaView's lights reach the mapper (issue 13): with KeyLights on, the view's light kit
(the Light Inspector's default: key, fill and two back lights, which follow the camera, and
the kit's headlight) lights the volume; its camera lights are swept once per camera move,
its headlight never; the Volume representation's Shade checkbox reaches the mapper through
the shared vtkVolumeProperty.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple  # noqa: E402

pc.load_plugin()
view, display, source, lut, pwf = pc.show_ct()
rep, mapper = pc.server_mapper(display)
simple.Render(view)
if mapper.GetShadowComputeCount() != 0:
    pc.fail(f"KeyLights off: {mapper.GetShadowComputeCount()} shadow sweeps, expected 0")

display.KeyLights = 1
simple.Render(view)
renderer = view.GetRenderer()
lights = [renderer.GetLights().GetItemAsObject(i) for i in range(renderer.GetLights().GetNumberOfItems())]
on = [l for l in lights if l.GetSwitch() and l.GetIntensity() > 0]
swept = [l for l in on if not l.LightTypeIsHeadlight()]
print(f"the renderer has {len(lights)} lights, {len(on)} on, {len(swept)} not headlights; "
      f"the mapper swept {mapper.GetShadowComputeCount()} shadows", flush=True)
if not swept:
    pc.fail("the view's light kit has no light the mapper would sweep")
if mapper.GetShadowComputeCount() != min(len(swept), 6):
    pc.fail(f"expected one sweep per light-kit camera light ({len(swept)}), got {mapper.GetShadowComputeCount()}")
before = mapper.GetShadowComputeCount()
view.GetActiveCamera().Azimuth(20)
simple.Render(view)
if mapper.GetShadowComputeCount() != before + min(len(swept), 6):
    pc.fail(f"a camera move swept {mapper.GetShadowComputeCount() - before} shadows, expected {len(swept)}")
print(f"a camera move sweeps the light kit's {len(swept)} camera lights again, "
      f"{mapper.GetLastShadowSeconds():.3f} s", flush=True)
simple.Render(view)
if mapper.GetLastShadowSeconds() != 0.0:
    pc.fail("an unchanged camera swept again")

display.Shade = 1
simple.Render(view)
if not display.GetClientSideObject().GetActiveRepresentation().GetActor().GetProperty().GetShade():
    pc.fail("the Shade checkbox did not reach the volume property")
if mapper.GetLastErrorText():
    pc.fail(f"mapper error: {mapper.GetLastErrorText()}")
print("TestShadowlessKeyLights: ok", flush=True)
