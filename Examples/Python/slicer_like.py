#!/usr/bin/env python3
"""A Slicer-like volume-rendering consumer: what 3D Slicer's Volume Rendering module does
with a CT series, on a plain VTK pipeline, with either mapper.

- load a DICOM series (shadowless.io.read_image: SimpleITK/GDCM, slices sorted along the
  normal, ImageOrientationPatient kept, Hounsfield units) and place it as Slicer does: the
  vtkImageData on its IJK grid (spacing 1, origin 0) and the IJK-to-RAS matrix as the
  vtkVolume's user matrix (vtkMRMLVolumeRenderingDisplayableManager::UpdatePipelineTransforms);
  the world is RAS, Slicer's;
- a preset from Slicer's presets.xml by name (shadowless.tfpresets: its scalar opacity,
  colour and gradient opacity; the unit distance 1 is one voxel, as in Slicer);
- an ROI, a box in RAS, as six clipping planes on the mapper (Slicer's "Crop" with an ROI);
- a transfer-function shift, Slicer's "Shift" slider (qSlicerVolumeRenderingPresetComboBox:
  every point of the scalar opacity and colour functions moved by the offset);
- a switch between VTK's vtkGPUVolumeRayCastMapper and Shadowless'
  vtkAmbientFieldVolumeMapper on the same input, property and planes.

    .venv/bin/python Examples/Python/slicer_like.py DICOM_DIR [--preset CT-Bone]
        [--roi R0,R1,A0,A1,S0,S1] [--shift HU] [--mapper shadowless|vtk] [-o OUT.png]

`--frames DIR` renders the sequence the test checks (full, ROI, shifted, VTK's mapper) off
screen into DIR (a .png and a float32 .npy each) and prints one line per frame. Without a
DISPLAY it renders through EGL.
"""
import argparse
import pathlib
import sys
import time

import numpy as np

RAS_FROM_LPS = np.diag([-1.0, -1.0, 1.0, 1.0])


class SlicerLikeScene:
    """Image, property, two mappers, one vtkVolume and one off-screen window."""

    def __init__(self, path, preset, size, lights):
        import shadowless
        from shadowless import core, io, scene, tfpresets
        from vtkmodules.vtkCommonMath import vtkMatrix4x4
        from vtkmodules.vtkRenderingCore import vtkVolume
        from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper

        self.scene = scene
        image = io.read_image(path)
        self.image = image
        # Slicer: the voxels on their IJK grid, IJK -> RAS as the actor's user matrix.
        self.ijk = scene.image_data(image.volume, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
        self.ijk_to_ras = RAS_FROM_LPS @ image.index_to_world()
        matrix = vtkMatrix4x4()
        for r in range(4):
            for c in range(4):
                matrix.SetElement(r, c, self.ijk_to_ras[r, c])
        lo, hi = core.finite_range(image.volume)
        self.preset = tfpresets.resolve(core, preset, lo, hi)
        self.property = scene.volume_property(self.preset.opacity, self.preset.color,
                                              unit_distance=1.0,  # one voxel (IJK), as Slicer
                                              gradient_opacity=self.preset.gradient_opacity)
        lighting = self.preset.lighting or {}
        if lighting.get("shade"):  # Slicer's Phong terms, which VTK's mapper applies
            self.property.ShadeOn()
            self.property.SetAmbient(lighting["ambient"])
            self.property.SetDiffuse(lighting["diffuse"])
            self.property.SetSpecular(lighting["specular"])
            self.property.SetSpecularPower(lighting["specularPower"])
        self.shift = 0.0
        self.mappers = {"vtk": vtkOpenGLGPUVolumeRayCastMapper(),
                        "shadowless": shadowless.vtkAmbientFieldVolumeMapper()}
        self.mappers["shadowless"].SetNumberOfLights(lights)
        for m in self.mappers.values():
            m.SetInputData(self.ijk)
        self.volume = vtkVolume()
        self.volume.SetUserMatrix(matrix)
        self.volume.SetProperty(self.property)
        self.window, self.renderer = scene.offscreen_window(size, size, (0.0, 0.0, 0.0))
        self.renderer.AddVolume(self.volume)
        self.framebuffer = None
        self.use("shadowless")
        # Slicer's anterior view (its world is RAS: the camera at +A, looking to -A, S up).
        self.bounds = self.volume.GetBounds()
        cam = self.renderer.GetActiveCamera()
        centre = [(self.bounds[2 * a] + self.bounds[2 * a + 1]) / 2 for a in range(3)]
        cam.SetFocalPoint(*centre)
        cam.SetPosition(centre[0], centre[1] + 1.0, centre[2])
        cam.SetViewUp(0.0, 0.0, 1.0)
        self.renderer.ResetCamera(self.bounds)

    def use(self, name):
        """Switch the mapper, keeping input, property and clipping planes."""
        planes = self.volume.GetMapper().GetClippingPlanes() if self.volume.GetMapper() else None
        self.mapper = self.mappers[name]
        _set_planes(self.mapper, planes)
        self.volume.SetMapper(self.mapper)
        self.mapper_name = name
        # Our mapper's frames are read back from a float32 framebuffer (unrounded: a NaN
        # would show); VTK 9.2's vtkGPUVolumeRayCastMapper draws nothing inside that
        # vtkFramebufferPass (GL_INVALID_OPERATION), so its frames come from the window.
        if name == "shadowless" and self.framebuffer is None:
            self.framebuffer = self.scene.float_color_pass(self.renderer)
        elif name == "vtk" and self.framebuffer is not None:
            self.renderer.SetPass(None)
            self.framebuffer = None

    def set_roi(self, roi):
        """A box (r0, r1, a0, a1, s0, s1) in RAS as six inward clipping planes (None: no ROI)."""
        from vtkmodules.vtkCommonDataModel import vtkPlane, vtkPlaneCollection

        planes = None
        if roi is not None:
            planes = vtkPlaneCollection()
            for axis in range(3):
                for side, sign in ((0, 1.0), (1, -1.0)):
                    plane = vtkPlane()
                    origin = [0.0, 0.0, 0.0]
                    origin[axis] = roi[2 * axis + side]
                    normal = [0.0, 0.0, 0.0]
                    normal[axis] = sign  # VTK keeps the side the normal points to
                    plane.SetOrigin(*origin)
                    plane.SetNormal(*normal)
                    planes.AddItem(plane)
        for m in self.mappers.values():
            _set_planes(m, planes)

    def set_shift(self, shift):
        """Slicer's Shift slider: every scalar opacity and colour point moved by `shift`
        from the preset's place (so moving the slider back restores it)."""
        delta = float(shift) - self.shift
        for f in (self.property.GetScalarOpacity(), self.property.GetRGBTransferFunction()):
            size = 4 if f is self.property.GetScalarOpacity() else 6
            for i in range(f.GetSize()):
                node = [0.0] * size
                f.GetNodeValue(i, node)
                node[0] += delta
                f.SetNodeValue(i, node)
        self.shift = float(shift)

    def render(self):
        t0 = time.perf_counter()
        self.window.Render()
        self.window.WaitForCompletion()
        seconds = time.perf_counter() - t0
        if self.framebuffer is None:
            return self.scene.read_rgba(self.window), seconds
        return self.scene.read_float_rgba(self.framebuffer), seconds

    def close(self):
        self.renderer.RemoveAllViewProps()
        for m in self.mappers.values():
            m.ReleaseGraphicsResources(self.window)
        self.window.Finalize()


def _set_planes(mapper, planes):
    if planes is None:
        mapper.RemoveAllClippingPlanes()
    else:
        mapper.SetClippingPlanes(planes)


def _box(text):
    values = [float(v) for v in text.split(",")]
    if len(values) != 6 or not all(np.isfinite(values)) or any(
            values[2 * a] >= values[2 * a + 1] for a in range(3)):
        raise argparse.ArgumentTypeError(f"'{text}' is not R0,R1,A0,A1,S0,S1 with each min < max")
    return values


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("input", help="a DICOM directory (or any volume shadowless.io reads)")
    p.add_argument("--preset", default="CT-Bone", help="a Slicer preset name (default CT-Bone)")
    p.add_argument("--roi", type=_box, help="ROI box in RAS millimetres: R0,R1,A0,A1,S0,S1")
    p.add_argument("--shift", type=float, default=0.0, help="transfer-function shift (scalar units)")
    p.add_argument("--mapper", choices=["shadowless", "vtk"], default="shadowless")
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--lights", type=int, default=64)
    p.add_argument("-o", "--output", default="slicer_like.png")
    p.add_argument("--frames", metavar="DIR", help="render the test sequence into DIR")
    args = p.parse_args(argv)

    from shadowless import io

    s = SlicerLikeScene(args.input, args.preset, args.size, args.lights)
    print(f"loaded {s.image.volume.shape[::-1]} {s.image.volume.dtype} ({s.image.reader}, series "
          f"{s.image.series}); preset {s.preset.name} ({s.preset.source}); world RAS, bounds "
          + ", ".join(f"{b:.1f}" for b in s.bounds))
    if args.frames:
        out = pathlib.Path(args.frames)
        out.mkdir(parents=True, exist_ok=True)
        c = [(s.bounds[2 * a] + s.bounds[2 * a + 1]) / 2 for a in range(3)]
        half = [(s.bounds[2 * a + 1] - s.bounds[2 * a]) / 2 for a in range(3)]
        # The ROI keeps the right half (R > centre): the patient's left half is cut away.
        roi = args.roi or [c[0], c[0] + 2 * half[0], c[1] - 2 * half[1], c[1] + 2 * half[1],
                           c[2] - 2 * half[2], c[2] + 2 * half[2]]
        steps = [("full", lambda: None), ("roi", lambda: s.set_roi(roi)),
                 ("roi_shifted", lambda: s.set_shift(args.shift or 300.0)),
                 ("roi_shifted_vtk", lambda: s.use("vtk"))]
        for name, change in steps:
            change()
            rgba, seconds = s.render()
            np.save(out / f"{name}.npy", rgba)
            io.write_png(out / f"{name}.png", rgba)
            print(f"frame {name}: mapper {s.mapper_name}, shift {s.shift:g}, "
                  f"{'ROI' if s.mapper.GetClippingPlanes() else 'no ROI'}, "
                  f"{1000 * seconds:.1f} ms, max {float(np.nanmax(rgba[..., :3])):.3f}")
    else:
        s.set_roi(args.roi)
        s.set_shift(args.shift)
        s.use(args.mapper)
        rgba, seconds = s.render()
        io.write_png(args.output, rgba)
        print(f"rendered with the {args.mapper} mapper in {1000 * seconds:.1f} ms; wrote {args.output}")
    s.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
