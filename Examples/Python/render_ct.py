#!/usr/bin/env python3
"""Render a CT through the VTK mapper (vtkAmbientFieldVolumeMapper) to PNG and EXR.

A plain VTK pipeline: vtkImageData -> shadowless.vtkAmbientFieldVolumeMapper ->
vtkVolume (with a vtkVolumeProperty from a shadowless preset) -> vtkRenderer in an
off-screen vtkRenderWindow; the image is read back with vtkWindowToImageFilter and written
as an 8-bit PNG and a float32 OpenEXR. Prints what each step took: loading, the ambient
field precompute (once), the first frame (texture upload and shader compile), the median
of the next frames (the camera orbiting, no recompute), the read-back.

Needs OpenGL: without a DISPLAY it renders through EGL (shadowless.vtkHeadlessEGLRenderWindow,
no X server), with one on X:
    .venv/bin/python Examples/Python/render_ct.py
Default input: the chest CT scripts/fetch_data.sh puts in .cache/data/lung1_image.nrrd.
Writes OUT.png and OUT.exr (default out/render_ct.{png,exr}).
"""
import argparse
import os
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input", nargs="?", default=str(ROOT / ".cache" / "data" / "lung1_image.nrrd"),
                    help="volume (.nrrd, .mha, .vti, .nii, DICOM dir; default: %(default)s)")
    ap.add_argument("-o", "--output", default=str(ROOT / "out" / "render_ct"),
                    help="output path without suffix (default: %(default)s)")
    ap.add_argument("--preset", default="ct-bone", help="shadowless.core preset (default %(default)s)")
    ap.add_argument("--size", type=int, default=512, help="window width and height (default 512)")
    ap.add_argument("--frames", type=int, default=5, help="timed frames after the first (default 5)")
    ap.add_argument("--mode", default="FUSION",
                    choices=["FUSION", "AMBIENT_ONLY", "TRANSMITTED_ONLY", "PLAIN_DVR"])
    ap.add_argument("--lights", type=int, default=72)
    args = ap.parse_args(argv)

    from shadowless import scene

    try:  # EGL without DISPLAY (vtkRenderWindow() is then the headless window), else X
        scene.require_display()
    except scene.NoDisplayError as e:
        sys.exit(f"render_ct.py: {e}")

    import numpy as np
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume, vtkWindowToImageFilter

    import shadowless
    from shadowless import core, io, scene

    t = time.perf_counter()
    read = io.read_image(args.input)  # numpy [z, y, x] and its placement (LPS)
    volume, spacing = read.volume, read.spacing
    nz, ny, nx = volume.shape
    image = scene.image_data(volume, spacing, read.origin, direction=read.direction)
    print(f"load        {time.perf_counter() - t:8.3f} s   {nx}x{ny}x{nz} {volume.dtype}, "
          f"spacing {', '.join(f'{s:g}' for s in spacing)}")

    # Transfer function: a shadowless preset (opacity per unit distance 1 mm).
    lo, hi = core.finite_range(volume)
    opacity_nodes, color_nodes = core.preset(args.preset, lo, hi)
    prop = scene.volume_property(opacity_nodes, color_nodes, unit_distance=1.0)

    mapper = shadowless.vtkAmbientFieldVolumeMapper()  # vtkOpenGLAmbientFieldVolumeMapper
    mapper.SetInputData(image)
    mapper.SetNumberOfLights(args.lights)
    mapper.SetShadingMode(getattr(mapper, args.mode))
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)

    renderer = vtkRenderer()
    renderer.AddVolume(vol)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(args.size, args.size)
    window.AddRenderer(renderer)
    # Look at the patient from the front: ResetCamera, then Elevation(-90) with the view
    # up turned along (OrthogonalizeViewUp would be undefined exactly at -90 degrees).
    renderer.ResetCamera()
    cam = renderer.GetActiveCamera()
    cam.Elevation(-90.0)
    cam.SetViewUp(0.0, 0.0, 1.0 if cam.GetDirectionOfProjection()[1] > 0 else -1.0)
    cam.OrthogonalizeViewUp()
    renderer.ResetCameraClippingRange()

    # The precompute runs on the CPU inside the first Render(); calling UpdateField()
    # first makes it a step of its own (Render() then finds the field up to date).
    t = time.perf_counter()
    if not mapper.UpdateField(vol):
        sys.exit(f"render_ct.py: {mapper.GetLastErrorText()}")
    print(f"precompute  {time.perf_counter() - t:8.3f} s   {mapper.GetNumberOfLights()} lights, "
          f"field {mapper.GetFieldMemoryBytes() / 2**20:.1f} MiB "
          f"(core: {mapper.GetLastPrecomputeSeconds():.3f} s)")

    def frame():
        t0 = time.perf_counter()
        window.Render()
        window.WaitForCompletion()  # glFinish: the frame is really done
        return time.perf_counter() - t0

    print(f"first frame {frame():8.3f} s   (texture upload, shader compile)")
    times = []
    for _ in range(args.frames):
        cam.Azimuth(3.0)
        times.append(frame())
    print(f"frames      {statistics.median(times):8.3f} s   median of {len(times)}, "
          f"{args.size}x{args.size}, orbiting by 3 degrees; precomputes so far: "
          f"{mapper.GetPrecomputeCount()} (camera moves never recompute the field)")

    t = time.perf_counter()
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(window)
    w2i.ReadFrontBufferOff()
    w2i.SetInputBufferTypeToRGBA()
    w2i.ShouldRerenderOff()  # read the frame just drawn (by default it renders again)
    w2i.Update()
    out = w2i.GetOutput()
    w, h, _ = out.GetDimensions()
    rgba = vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 4)[::-1] / np.float32(255)
    print(f"read back   {time.perf_counter() - t:8.3f} s")

    base = pathlib.Path(args.output)
    base.parent.mkdir(parents=True, exist_ok=True)
    io.write_png(base.with_suffix(".png"), rgba)
    core.write_exr(str(base.with_suffix(".exr")), rgba.astype(np.float32))
    print(f"wrote {base.with_suffix('.png')}, {base.with_suffix('.exr')}")
    mapper.ReleaseGraphicsResources(window)
    return 0


if __name__ == "__main__":
    sys.exit(main())
