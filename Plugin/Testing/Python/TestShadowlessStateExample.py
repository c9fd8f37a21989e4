"""Examples/ParaView/shadowless_ct_bone_state.py runs in pvbatch: it loads the plugin, shows
the full-resolution CT as "Shadowless Volume" with the ct-bone preset and saves a
screenshot that shows bone; its copy of the preset equals shadowless.core.preset("ct-bone").

Usage (ctest): pvbatch TestShadowlessStateExample.py <state script>
"""
import os
import runpy
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
import shadowless.core  # noqa: E402

shot = os.path.join(pc.TEMP, "ShadowlessStateExample.png")
os.makedirs(pc.TEMP, exist_ok=True)
if os.path.exists(shot):
    os.remove(shot)
os.environ["SHADOWLESS_SCREENSHOT"] = shot
state = runpy.run_path(sys.argv[1], run_name="__main__")

opacity, color = shadowless.core.preset("ct-bone", -1024.0, 3071.0)
if [tuple(p) for p in opacity] != state["CT_BONE_OPACITY"] or [tuple(p) for p in color] != state["CT_BONE_COLOR"]:
    pc.fail(f"the example's ct-bone copy differs from shadowless.core: {opacity} {color}")
if [tuple(p) for p in opacity] != pc.CT_BONE_OPACITY or [tuple(p) for p in color] != pc.CT_BONE_COLOR:
    pc.fail("the tests' ct-bone copy (plugin_common.py) differs from shadowless.core")
display = state["display"]
if display.Representation != pc.REPRESENTATION:
    pc.fail(f"the example shows {display.Representation!r}")
rep, mapper = pc.server_mapper(display)
print(f"example: {mapper.GetPrecomputeCount()} precompute, {mapper.GetLastPrecomputeSeconds():.3f} s, "
      f"field {mapper.GetFieldDimensions()}", flush=True)
if mapper.GetPrecomputeCount() != 1 or mapper.GetLastErrorText():
    pc.fail(f"precomputes {mapper.GetPrecomputeCount()}, error {mapper.GetLastErrorText()!r}")

from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
r = vtkPNGReader()
r.SetFileName(shot)
r.Update()
rgb = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3].astype(int)
warm = ((rgb[:, 0] > rgb[:, 2] + 20) & (rgb[:, 0] > 80)).mean()
print(f"{shot}: {r.GetOutput().GetDimensions()[:2]}, {100 * warm:.1f}% bone-coloured pixels", flush=True)
if warm < 0.02:
    pc.fail("the example's screenshot does not show bone")
print("TestShadowlessStateExample: ok", flush=True)
