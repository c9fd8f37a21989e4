"""Under `mpiexec -n 2 pvbatch`: the plugin loads on every rank, the CT is split between
the ranks and rendered as "Shadowless Volume" without a crash; each rank lights only its
own piece (no boundary exchange yet), so the image differs from the single-process one.
This test asserts that it renders (a bone image; rank 0 computed its piece's field once,
and camera moves do not recompute it) and prints how much it differs from the single-process baseline; docs/plugin.md
keeps the figures.

Usage (ctest): mpiexec -n 2 pvbatch TestShadowlessMPI.py
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plugin_common as pc  # noqa: E402

pc.require_environment()
from paraview import simple, servermanager  # noqa: E402

ranks = servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
pc.load_plugin()
view, display, source, lut, pwf = pc.show_ct(source=pc.open_ct_pieces())
simple.Render(view)
rep, mapper = pc.server_mapper(display)
# Rank 0 runs this script; its own piece's precompute count and field size.
source.UpdatePipeline()
print(f"whole extent {source.GetDataInformation().GetExtent()}", flush=True)
print(f"ranks: {ranks}; rank 0 precomputes: {mapper.GetPrecomputeCount()}, field "
      f"{mapper.GetFieldDimensions()} cells; error: {mapper.GetLastErrorText()!r}", flush=True)
if ranks < 2:
    pc.fail(f"run with mpiexec -n 2 (got {ranks} rank)")
# ParaView delivers the piece twice before the first image (a new shallow copy each
# time); the representation keeps rendering the first copy, so one precompute.
if mapper.GetPrecomputeCount() != 1 or mapper.GetLastErrorText():
    pc.fail("rank 0 did not precompute its piece's field exactly once without error")
first = mapper.GetPrecomputeCount()
cam = view.GetActiveCamera()
for _ in range(3):
    cam.Azimuth(10)
    simple.Render(view)
cam.Azimuth(-30)
simple.Render(view)
if mapper.GetPrecomputeCount() != first:
    pc.fail(f"camera moves recomputed the field on rank 0: {first} -> {mapper.GetPrecomputeCount()}")
ok, message = pc.compare(view, "ShadowlessVolumeMPI", baseline="ShadowlessVolume")
print(f"{ranks}-process image vs the single-process baseline (measured, not asserted): {message}",
      flush=True)

from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
r = vtkPNGReader()
r.SetFileName(os.path.join(pc.TEMP, "ShadowlessVolumeMPI.png"))
r.Update()
rgb = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3].astype(int)
warm = ((rgb[:, 0] > rgb[:, 2] + 20) & (rgb[:, 0] > 80)).mean()
print(f"bone-coloured pixels: {100 * warm:.1f}%", flush=True)
if warm < 0.02:
    pc.fail("the 2-process image does not show the CT")
print("TestShadowlessMPI: ok", flush=True)
