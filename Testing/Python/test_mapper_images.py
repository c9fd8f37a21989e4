"""Regression images of vtkAmbientFieldVolumeMapper through VTK's Python testing harness
(vtkmodules.test.Testing.compareImage) against small baselines committed in
Testing/Data/Baseline/Python, plus a strict pixel check: VTK 9.2's thresholded
vtkImageDifference error ignores per-pixel differences below 105 (summed over RGB after
3x3 averaging), so on its own it passes even a clipped against an unclipped image. A
missing baseline fails and writes the candidate into VTK_TEMP_DIR; a wrong baseline must
fail.
"""

import os
import pathlib

import numpy as np
import pytest

from vtkmodules.test import Testing
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader
from vtkmodules.vtkCommonDataModel import vtkPlane

from mapper_scenes import Mapper, Scene, image_data, new_mapper, shell_phantom

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

BASELINES = pathlib.Path(__file__).resolve().parents[1] / "Data" / "Baseline" / "Python"


@pytest.fixture(autouse=True)
def temp_dir(tmp_path):
    Testing.VTK_TEMP_DIR = str(tmp_path)
    return tmp_path


def assert_matches_baseline(s, name, mean_limit=0.5, max_limit=8.0):
    """VTK's comparison, then mean and max absolute RGB difference (in 1/255)."""
    path = BASELINES / f"{name}.png"
    Testing.compareImage(s.win, str(path))
    reader = vtkPNGReader()
    reader.SetFileName(str(path))
    reader.Update()
    out = reader.GetOutput()
    nx, ny, _ = out.GetDimensions()
    base = vtk_to_numpy(out.GetPointData().GetScalars()).reshape(ny, nx, -1)[..., :3].astype(np.float64)
    img = s.render()[..., :3]
    d = np.abs(img - base)
    print(f"{name}: mean |image - baseline| {d.mean():.3f}/255, max {d.max():.0f}/255")
    assert d.mean() <= mean_limit and d.max() <= max_limit, (name, d.mean(), d.max())


def scene(**settings):
    # The baselines were recorded at exposure 1 (before the Exposure default of 1.5).
    settings.setdefault("Exposure", 1.0)
    return Scene(new_mapper(FieldResolutionScale=0.5, **settings), image_data(shell_phantom(40)), size=128)


@pytest.mark.parametrize("name,settings", [
    ("MapperFusion", {}),
    ("MapperAmbientOnly", {"ShadingMode": Mapper.AMBIENT_ONLY, "Dim1": 1.0}),
    ("MapperTransmittedOnly", {"ShadingMode": Mapper.TRANSMITTED_ONLY, "Dim2": 1.0}),
    ("MapperInverseDistance", {"AmbientInterpolation": Mapper.INVERSE_DISTANCE}),
])
def test_regression_image(name, settings):
    s = scene(**settings)
    s.render()
    assert_matches_baseline(s, name)


def test_regression_image_clipping_plane():
    s = scene()
    plane = vtkPlane()
    plane.SetOrigin(19.5, 19.5, 19.5)
    plane.SetNormal(0.3, 0.0, 1.0)
    s.mapper.AddClippingPlane(plane)
    s.mapper.SetLightCutFaces(0)  # the baseline predates LightCutFaces: the plane cuts the rays only
    s.render()
    assert_matches_baseline(s, "MapperClippingPlane")


def test_a_wrong_baseline_fails():
    # The unclipped fusion scene against the clipping-plane baseline, and against the
    # ambient-only one (a subtler change): both must fail.
    s = scene()
    s.render()
    for wrong in ("MapperClippingPlane", "MapperAmbientOnly"):
        with pytest.raises(AssertionError):
            assert_matches_baseline(s, wrong)
