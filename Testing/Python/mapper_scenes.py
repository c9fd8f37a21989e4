"""Scenes shared by the mapper tests: a phantom, image data, a volume property, a window."""

import numpy as np

from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (OpenGL factory)

import shadowless

SIZE = 96
Mapper = shadowless.vtkAmbientFieldVolumeMapper


def shell_phantom(n=40, dtype=np.float32):
    """A soft shell (value ~400) around a dense off-centre core (~1000), [z, y, x]."""
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float64)
    c = (n - 1) / 2.0
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
    shell = 400.0 * np.exp(-(((r - 0.36 * n) / (0.06 * n)) ** 2))
    rc = np.sqrt((x - c - 0.12 * n) ** 2 + (y - c) ** 2 + (z - c + 0.05 * n) ** 2)
    dense = 1000.0 * np.exp(-((rc / (0.15 * n)) ** 2))
    return np.maximum(shell, dense).astype(dtype)


def image_data(volume, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), name="scalars"):
    img = vtkImageData()
    nz, ny, nx = volume.shape
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*spacing)
    img.SetOrigin(*origin)
    arr = numpy_to_vtk(np.ascontiguousarray(volume).ravel(), deep=1)
    arr.SetName(name)
    img.GetPointData().SetScalars(arr)
    return img


def volume_property(opacity=((0, 0.0), (250, 0.0), (500, 0.3), (1000, 0.9)),
                    color=((0, 0.9, 0.6, 0.5), (500, 1.0, 0.85, 0.7), (1000, 1.0, 1.0, 1.0))):
    op = vtkPiecewiseFunction()
    for x, a in opacity:
        op.AddPoint(x, a)
    ct = vtkColorTransferFunction()
    for x, r, g, b in color:
        ct.AddRGBPoint(x, r, g, b)
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(op)
    prop.SetColor(ct)
    prop.SetInterpolationTypeToLinear()
    return prop


class Scene:
    def __init__(self, mapper, img, prop=None, size=SIZE, azimuth=30, elevation=20):
        self.mapper = mapper
        mapper.SetInputData(img)
        self.prop = prop or volume_property()
        self.volume = vtkVolume()
        self.volume.SetMapper(mapper)
        self.volume.SetProperty(self.prop)
        self.ren = vtkRenderer()
        self.ren.AddVolume(self.volume)
        self.win = vtkRenderWindow()
        self.win.SetSize(size, size)
        self.win.SetMultiSamples(0)
        self.win.OffScreenRenderingOn()
        self.win.AddRenderer(self.ren)
        self.ren.ResetCamera()
        cam = self.ren.GetActiveCamera()
        cam.Azimuth(azimuth)
        cam.Elevation(elevation)
        cam.OrthogonalizeViewUp()
        self.ren.ResetCameraClippingRange()

    def render(self):
        self.win.Render()
        return grab(self.win)


def grab(win):
    """The window's RGBA back buffer as it is (no re-render), rows bottom to top, float64."""
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.SetInputBufferTypeToRGBA()
    w2i.ReadFrontBufferOff()
    w2i.ShouldRerenderOff()
    w2i.Update()
    out = w2i.GetOutput()
    nx, ny, _ = out.GetDimensions()
    return vtk_to_numpy(out.GetPointData().GetScalars()).reshape(ny, nx, -1).astype(np.float64)


def new_mapper(**settings):
    m = Mapper()
    m.SetNumberOfLights(24)
    for k, v in settings.items():
        getattr(m, "Set" + k)(v)
    return m
