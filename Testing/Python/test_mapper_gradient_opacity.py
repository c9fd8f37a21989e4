"""The volume property's gradient opacity, honoured as vtkGPUVolumeRayCastMapper (VTK 9.2)
applies it (docs/mapper.md, docs/core.md "Gradient opacity").

Plain DVR with a gradient opacity against VTK's mapper, GPU against the CPU caster in
fusion, the field recomputed when (and only when) the gradient opacity changes, and a
gradient opacity of 1 everywhere (VTK's default function) or a disabled one changing
nothing. Run with -s to see the figures.
"""

import numpy as np
import pytest

import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (vtkGPUVolumeRayCastMapper)
from vtkmodules.vtkCommonCore import VTK_STRING
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper

from shadowless import scene as _scene

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import Mapper, Scene, image_data, new_mapper, shell_phantom, volume_property  # noqa: E402

SD = 0.5
# The shell phantom spans [150, 1150]: a quarter of the range is 250, the magnitudes the
# table spans. Its shell's magnitudes reach about 170 per spacing, the core's about 100.
# 0 up to 10: the nearly homogeneous background's blocks are empty to the skipping.
GRADIENT = ((0.0, 0.0), (10.0, 0.0), (30.0, 0.1), (120.0, 1.0))


def phantom(spacing=(1.0, 1.0, 1.0)):
    return image_data(shell_phantom(40) + 150.0, spacing=spacing)


def prop_with(gradient=GRADIENT, linear=True):
    prop = volume_property(opacity=((150, 0.05), (400, 0.3), (1150, 0.9)))
    if not linear:
        prop.SetInterpolationTypeToNearest()
    if gradient is not None:
        g = vtkPiecewiseFunction()
        for x, a in gradient:
            g.AddPoint(x, a)
        prop.SetGradientOpacity(g)
    return prop


def vtk_mapper():
    m = vtkGPUVolumeRayCastMapper()
    m.AutoAdjustSampleDistancesOff()
    m.SetSampleDistance(SD)
    m.SetUseJittering(False)
    return m


def diff(a, b):
    d = np.abs(a - b)
    return d.mean(), np.percentile(d, 99), d.max()


@pytest.mark.parametrize("spacing, linear", [((1.0, 1.0, 1.0), True), ((1.0, 1.3, 0.8), True),
                                             ((1.0, 1.0, 1.0), False)])
def test_plain_dvr_with_a_gradient_opacity_equals_vtk(spacing, linear):
    img = phantom(spacing)
    ours = Scene(new_mapper(ShadingMode=Mapper.PLAIN_DVR, SampleDistance=SD), img, prop_with(linear=linear)).render()
    theirs = Scene(vtk_mapper(), img, prop_with(linear=linear)).render()
    without = Scene(vtk_mapper(), img, prop_with(None, linear=linear)).render()
    mean, p99, worst = diff(ours, theirs)
    print(f"spacing {spacing}, {'linear' if linear else 'nearest'}: |ours - VTK| mean {mean:.4f}/255, "
          f"p99 {p99:.1f}/255, max {worst:.0f}/255; VTK with vs without the gradient opacity: "
          f"mean {diff(theirs, without)[0]:.1f}/255")
    assert diff(theirs, without)[0] > 3.0, "the gradient opacity changes VTK's image"
    assert mean <= 0.5 and p99 <= 2.0
    if spacing == (1.0, 1.0, 1.0) and linear:
        # The counterfactual of offsets of one spacing (magnitudes 39/40 of VTK's on 40
        # points): the criterion tells it from VTK's rule.
        shifted = tuple((x * 40.0 / 39.0, a) for x, a in GRADIENT)
        wrong = Scene(new_mapper(ShadingMode=Mapper.PLAIN_DVR, SampleDistance=SD), img,
                      prop_with(shifted, linear=linear)).render()
        w_mean, w_p99, w_max = diff(wrong, theirs)
        print(f"  counterfactual, one-spacing offsets: mean {w_mean:.4f}/255, p99 {w_p99:.1f}/255, max {w_max:.0f}/255")
        assert w_p99 > 2.0


def test_gpu_equals_cpu_with_a_gradient_opacity_in_fusion():
    m = new_mapper()
    s = Scene(m, phantom((1.0, 1.3, 0.8)), prop_with())
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99, worst = diff(gpu, cpu)
    print(f"fusion with a gradient opacity: |GPU - CPU| mean {mean:.4f}/255, p99 {p99:.1f}/255, max {worst:.0f}/255")
    assert gpu[..., 3].max() > 100
    assert mean <= 2.0 and p99 <= 8.0


def test_a_gradient_opacity_change_recomputes_the_field_and_a_constant_one_changes_nothing():
    m = new_mapper()
    warnings = []

    def on(obj, ev, data):
        warnings.append(data)

    on.CallDataType = VTK_STRING
    m.AddObserver("WarningEvent", on)
    prop = prop_with(None)
    s = Scene(m, phantom(), prop)
    plain = s.render()
    count = m.GetPrecomputeCount()
    # VTK's default gradient opacity (GetGradientOpacity() creates it): 1 everywhere.
    prop.GetGradientOpacity()
    assert prop.HasGradientOpacity()
    assert np.array_equal(s.render(), plain) and m.GetPrecomputeCount() == count, \
        "a gradient opacity of 1 everywhere: the same image, no precompute"
    g = vtkPiecewiseFunction()
    for x, a in GRADIENT:
        g.AddPoint(x, a)
    prop.SetGradientOpacity(g)
    graded = s.render()
    assert m.GetPrecomputeCount() == count + 1, "the gradient opacity is part of the field key"
    print(f"fusion with vs without the gradient opacity: mean {np.abs(graded - plain).mean():.1f}/255")
    assert np.abs(graded - plain).mean() > 3.0
    s.render()
    assert m.GetPrecomputeCount() == count + 1, "an unchanged gradient opacity recomputes nothing"
    g.AddPoint(200.0, 0.5)
    s.render()
    assert m.GetPrecomputeCount() == count + 2, "an edit of the gradient opacity recomputes the field"
    prop.DisableGradientOpacityOn()
    assert np.array_equal(s.render(), plain), "DisableGradientOpacity: the image without it"
    assert not any("gradient opacity" in w for w in warnings), warnings


def test_the_command_line_takes_a_gradient_opacity(tmp_path):
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    from conftest import assert_bad_input, run_cli

    path = tmp_path / "shell.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(phantom())
    w.Write()
    common = ("--backend", "cpu", "--mode", "dvr", "--size", "32", "--opacity", "150:0.05,400:0.3,1150:0.9")
    outs = {}
    for name, extra in {"none": (), "ones": ("--gradient-opacity", "0:1,1000:1"),
                        "graded": ("--gradient-opacity", ",".join(f"{m:g}:{a:g}" for m, a in GRADIENT))}.items():
        out = tmp_path / f"{name}.png"
        r = run_cli("render", path, "-o", out, *common, *extra)
        assert r.returncode == 0, r.stderr
        outs[name] = out.read_bytes()
    assert outs["ones"] == outs["none"], "a gradient opacity of 1 everywhere changes nothing"
    assert outs["graded"] != outs["none"], "a gradient opacity changes the image"
    assert_bad_input(run_cli("render", path, "-o", tmp_path / "x.png", *common, "--gradient-opacity", "0:2"),
                     "--gradient-opacity", "(0, 2)")
