"""vtkAmbientFieldVolumeMapper through VTK's Python wrapping: the factory, the clamps
against the core's limits, the field cache (what recomputes and what must not), the GPU
shader against the CPU reference, plain emission-absorption against VTK's own
vtkGPUVolumeRayCastMapper, opaque geometry, and bad input.

Rendering needs OpenGL: an EGL context without DISPLAY (vtkHeadlessEGLRenderWindow), or
an X display (scripts/test.sh falls back to Xvfb where EGL is missing). Windows are
small so the file runs in seconds on llvmpipe.
"""

import os

import numpy as np
import pytest

from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy  # noqa: F401
from vtkmodules.util.misc import calldata_type
from vtkmodules.vtkCommonCore import VTK_STRING
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction, vtkPolyData
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkColorTransferFunction,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
from vtkmodules.vtkRenderingVolume import vtkVolumeMapper
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (OpenGL factory)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (vtkGPUVolumeRayCastMapper)
from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper

import shadowless
from shadowless import core

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import SIZE, Mapper, Scene, image_data, new_mapper, shell_phantom, volume_property

# ---- factory and wrapping --------------------------------------------------------------


def test_factory_returns_the_opengl_mapper():
    m = Mapper()
    assert m.GetClassName() == "vtkOpenGLAmbientFieldVolumeMapper"
    assert isinstance(m, vtkVolumeMapper)
    assert isinstance(m, shadowless.vtkOpenGLAmbientFieldVolumeMapper)


def test_clamps_and_defaults_equal_the_core_limits():
    specs = {s["name"]: s for s in core.parameter_specs()}
    m = Mapper()
    checked = 0
    for name, s in specs.items():
        if not hasattr(m, f"Get{name}MinValue"):
            continue
        assert getattr(m, f"Get{name}MinValue")() == pytest.approx(s["min"]), name
        assert getattr(m, f"Get{name}MaxValue")() == pytest.approx(s["max"]), name
        assert getattr(m, f"Get{name}")() == pytest.approx(s["default"]), name
        setter = getattr(m, f"Set{name}")
        cast = int if s["integer"] else float
        setter(cast(s["min"] - 1000))
        assert getattr(m, f"Get{name}")() == pytest.approx(s["min"]), name
        setter(cast(s["max"] + 1000))
        assert getattr(m, f"Get{name}")() == pytest.approx(s["max"]), name
        checked += 1
    assert checked == len(specs), sorted(set(specs) - {n for n in specs if hasattr(m, f"Get{n}MinValue")})


def test_field_resolution_scale_snaps_to_allowed_values():
    m = Mapper()
    for value, expect in ((1.0, 1.0), (0.7, 0.5), (0.5, 0.5), (0.3, 0.25), (0.01, 0.25), (3.0, 1.0)):
        m.SetFieldResolutionScale(value)
        assert m.GetFieldResolutionScale() == expect, value


# ---- the field cache ---------------------------------------------------------------------


def test_field_recomputes_exactly_when_a_dependency_changes():
    vol = shell_phantom(24)
    img = image_data(vol)
    m = new_mapper()
    s = Scene(m, img)
    s.render()
    assert m.GetPrecomputeCount() == 1
    count = 1

    def expect(changed, what):
        nonlocal count
        s.render()
        count += 1 if changed else 0
        assert m.GetPrecomputeCount() == count, what

    # Things that must never recompute.
    s.ren.GetActiveCamera().Azimuth(40)
    expect(False, "camera move")
    s.prop.GetRGBTransferFunction(0).AddRGBPoint(700, 0.2, 0.9, 0.1)
    expect(False, "colour-only TF edit")
    m.SetDim1(0.9)
    m.SetDim2(0.2)
    expect(False, "Dim1/Dim2")
    m.SetSampleDistance(0.7)
    expect(False, "sample distance")
    s.win.SetSize(SIZE + 20, SIZE - 10)
    expect(False, "window size")
    m.SetAmbientInterpolation(Mapper.INVERSE_DISTANCE)
    expect(False, "ambient interpolation")
    m.SetEpsilon(0.01)
    expect(False, "epsilon while F0 = 0 (no reflection pass)")
    # Each dependency does.
    s.prop.GetScalarOpacity(0).AddPoint(750, 0.5)
    expect(True, "opacity TF edit")
    s.prop.SetScalarOpacityUnitDistance(2.0)
    expect(True, "unit distance")
    m.SetNumberOfLights(12)
    expect(True, "light count")
    m.SetLightSetToFibonacci()
    expect(True, "light set")
    m.SetDiscRadiusScale(0.9)
    expect(True, "disc radius")
    m.SetF0(0.04)
    expect(True, "F0")
    m.SetEpsilon(0.02)
    expect(True, "epsilon while F0 > 0")
    m.SetFieldResolutionScale(1.0)  # the default is 0.5
    expect(True, "field resolution")
    m.SetFieldPrecisionToFloat16()
    expect(True, "field precision")
    arr = img.GetPointData().GetScalars()
    arr.SetValue(100, 900.0)
    arr.Modified()
    expect(True, "data values")
    assert m.GetLastPrecomputeSeconds() > 0.0
    assert m.GetFieldMemoryBytes() == 24 * 24 * 24 * 2  # float16 at scale 1


def test_field_needs_update_sees_edits_made_since_the_last_render():
    # FieldNeedsUpdate() and UpdateField() read the volume's property and data as they are
    # now, so a caller can precompute ahead of a render.
    m = new_mapper()
    s = Scene(m, image_data(shell_phantom(24)))
    s.render()
    assert m.GetPrecomputeCount() == 1 and not m.FieldNeedsUpdate(s.volume)
    s.ren.GetActiveCamera().Azimuth(40)
    assert not m.FieldNeedsUpdate(s.volume), "camera move"
    s.prop.GetRGBTransferFunction(0).AddRGBPoint(700, 0.2, 0.9, 0.1)
    assert not m.FieldNeedsUpdate(s.volume), "colour-only TF edit"
    recoloured = volume_property(color=((0, 0.1, 0.2, 0.9), (1000, 0.9, 0.1, 0.1)))
    s.volume.SetProperty(recoloured)
    assert not m.FieldNeedsUpdate(s.volume), "a new property with the same opacity"
    recoloured.GetScalarOpacity(0).AddPoint(750, 0.5)
    assert m.FieldNeedsUpdate(s.volume), "AddPoint on the same opacity function"
    assert m.UpdateField(s.volume) and m.GetPrecomputeCount() == 2
    assert not m.FieldNeedsUpdate(s.volume)
    s.render()
    assert m.GetPrecomputeCount() == 2, "the render after UpdateField does not recompute"
    s.volume.SetProperty(volume_property(opacity=((0, 0.0), (300, 0.0), (600, 0.5), (1000, 1.0))))
    assert m.FieldNeedsUpdate(s.volume), "SetProperty with a new opacity"
    assert m.UpdateField(s.volume) and m.GetPrecomputeCount() == 3
    s.render()
    assert m.GetPrecomputeCount() == 3, "the render after UpdateField does not recompute"


def test_update_field_before_the_first_render():
    m = new_mapper()
    s = Scene(m, image_data(shell_phantom(24)))
    assert m.FieldNeedsUpdate(s.volume)
    assert m.UpdateField(s.volume) and m.GetPrecomputeCount() == 1
    assert not m.FieldNeedsUpdate(s.volume)
    assert s.render()[..., 3].max() > 100 and m.GetPrecomputeCount() == 1


SPECS = core.parameter_specs()


def _other_value(spec, current):
    """A value of the parameter within its range that differs from `current`."""
    return spec["max"] if current != spec["max"] else spec["min"]


@pytest.mark.parametrize("spec", SPECS, ids=[s["name"] for s in SPECS])
def test_field_key_follows_the_parameter_table(spec):
    # Changing a parameter makes FieldNeedsUpdate() true exactly when its entry of
    # parameter_specs() says it invalidates the field (only while the parameter named by
    # enabled_by is > 0), and changing it back makes it false again.
    specs = {s["name"]: s for s in SPECS}
    name, enabler = spec["name"], spec["enabled_by"]
    m = new_mapper()
    s = Scene(m, image_data(shell_phantom(16)))
    get, put = getattr(m, "Get" + name), getattr(m, "Set" + name)
    cast = int if spec["integer"] else float
    states = [True]
    if enabler:
        assert getattr(m, "Get" + enabler)() == 0.0
        states = [False, True]
    for enabled in states:
        if enabled and enabler:
            e = specs[enabler]
            getattr(m, "Set" + enabler)(0.5 * (e["min"] + e["max"]))
        assert m.UpdateField(s.volume), m.GetLastErrorText()
        assert not m.FieldNeedsUpdate(s.volume)
        before = get()
        put(cast(_other_value(spec, before)))
        assert get() != before
        assert m.FieldNeedsUpdate(s.volume) == (spec["invalidates_field"] and enabled), (name, enabled)
        put(cast(before))
        assert not m.FieldNeedsUpdate(s.volume), name


@pytest.mark.parametrize("name", [s["name"] for s in SPECS if s["enabled_by"]])
def test_a_disabled_parameter_changes_no_field(name):
    # What the key leaves out while enabled_by is 0 indeed changes nothing: two mappers
    # apart only in that parameter draw the same image.
    spec = {s["name"]: s for s in SPECS}[name]
    cast = int if spec["integer"] else float
    images = []
    for value in (spec["min"], spec["max"]):
        m = new_mapper(**{name: cast(value)})
        images.append(Scene(m, image_data(shell_phantom(16))).render())
        assert m.GetPrecomputeCount() == 1
    assert images[0][..., 3].max() > 50
    assert np.array_equal(images[0], images[1])


ENUMS = core.enum_specs()


@pytest.mark.parametrize("spec", ENUMS, ids=[s["name"] for s in ENUMS])
def test_field_key_follows_the_enumeration_tables(spec):
    # The same for the enumerated properties: enum_specs()'s invalidates_field decides.
    # QualityPreset does not invalidate the field itself: the knobs it sets do, so here
    # every preset is selected and the field must follow exactly those knobs.
    name = spec["name"]
    m = new_mapper()
    s = Scene(m, image_data(shell_phantom(16)))
    assert m.UpdateField(s.volume)
    before = getattr(m, "Get" + name)()
    if name == "QualityPreset":
        assert not spec["invalidates_field"]
        for q in core.quality_presets():
            m.SetQualityPreset(q["value"])
            assert m.FieldNeedsUpdate(s.volume) == (
                (m.GetNumberOfLights(), m.GetFieldResolutionScale(), m.GetFieldPrecision()) != (24, 0.5, 0)), q
        m.SetQualityPreset(before)
        m.SetNumberOfLights(24)  # new_mapper's
        assert not m.FieldNeedsUpdate(s.volume)
        return
    getattr(m, "Set" + name)(next(e["value"] for e in spec["entries"] if e["value"] != before))
    assert m.FieldNeedsUpdate(s.volume) == spec["invalidates_field"], name
    getattr(m, "Set" + name)(before)
    assert not m.FieldNeedsUpdate(s.volume), name


def test_no_field_for_shading_that_does_not_read_it():
    s = Scene(new_mapper(), image_data(shell_phantom(24)))
    for mode in (Mapper.TRANSMITTED_ONLY, Mapper.PLAIN_DVR):
        s.mapper.SetShadingMode(mode)
        s.render()
    assert s.mapper.GetPrecomputeCount() == 0
    s.mapper.SetShadingMode(Mapper.FUSION)
    s.mapper.SetDim1(0.0)
    s.render()
    assert s.mapper.GetPrecomputeCount() == 0, "Dim1 = 0 needs no field"


# ---- the shader against the CPU reference ---------------------------------------------------


def diff_stats(a, b):
    d = np.abs(a[..., :3] - b[..., :3])
    return d.mean(), np.percentile(d, 99)


@pytest.mark.parametrize("mode,interp,exposure", [
    (Mapper.FUSION, Mapper.MASKED_TRILINEAR, 1.0),
    (Mapper.FUSION, Mapper.INVERSE_DISTANCE, 1.0),
    (Mapper.AMBIENT_ONLY, Mapper.TRILINEAR, 1.0),
    (Mapper.TRANSMITTED_ONLY, Mapper.MASKED_TRILINEAR, 1.0),
    (Mapper.PLAIN_DVR, Mapper.MASKED_TRILINEAR, 1.0),
    (Mapper.FUSION, Mapper.MASKED_TRILINEAR, 1.7),  # Exposure: the same scale on both paths
    (Mapper.AMBIENT_ONLY, Mapper.MASKED_TRILINEAR, 0.6),
    (Mapper.PLAIN_DVR, Mapper.MASKED_TRILINEAR, 1.7),  # not scaled on either
])
def test_gpu_matches_cpu_reference(mode, interp, exposure):
    m = new_mapper(ShadingMode=mode, AmbientInterpolation=interp, FieldResolutionScale=0.5, Exposure=exposure)
    s = Scene(m, image_data(shell_phantom(40), spacing=(1.0, 1.2, 0.8), origin=(-5, 3, 2)))
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"mode {mode} interpolation {interp} exposure {exposure}: mean |GPU - CPU| {mean:.3f}/255, "
          f"p99 {p99:.1f}/255")
    assert gpu[..., 3].max() > 100, "the volume is visible"
    assert mean <= 2.0 and p99 <= 8.0
    assert m.GetPrecomputeCount() <= 1, "switching backends does not recompute"


def test_gpu_matches_cpu_with_volume_transform_and_direction():
    img = image_data(shell_phantom(32))
    img.SetDirectionMatrix(0.8, -0.6, 0, 0.6, 0.8, 0, 0, 0, 1)
    m = new_mapper()
    s = Scene(m, img)
    s.volume.SetScale(1.5, 1.0, 0.7)
    s.volume.RotateX(25)
    s.ren.ResetCamera()
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"direction + vtkVolume matrix: mean {mean:.3f}/255, p99 {p99:.1f}/255")
    assert gpu[..., 3].max() > 100
    assert mean <= 2.0 and p99 <= 8.0


# ---- plain emission-absorption against VTK's own ray caster ----------------------------------


@pytest.mark.parametrize("dtype", [np.float32, np.uint16])
def test_plain_dvr_matches_vtk_gpu_ray_cast_mapper(dtype):
    img = image_data(shell_phantom(40, dtype=dtype))
    sd = 0.5
    ours = new_mapper(ShadingMode=Mapper.PLAIN_DVR, SampleDistance=sd)
    s1 = Scene(ours, img, volume_property())
    a = s1.render()
    vtk_mapper = vtkGPUVolumeRayCastMapper()
    vtk_mapper.AutoAdjustSampleDistancesOff()
    vtk_mapper.SetSampleDistance(sd)
    vtk_mapper.SetUseJittering(False)
    s2 = Scene(vtk_mapper, img, volume_property())
    b = s2.render()
    d = np.abs(a - b)
    print(f"{np.dtype(dtype).name}: mean |ours - VTK| RGB {d[..., :3].mean():.3f}/255, alpha {d[..., 3].mean():.3f}/255, "
          f"p99 {np.percentile(d[..., :3], 99):.1f}/255")
    assert b[..., 3].max() > 100, "VTK rendered the volume"
    assert d[..., :3].mean() <= 3.0
    assert d[..., 3].mean() <= 3.0


@pytest.mark.parametrize("backend", ["GPU", "CPU"])
@pytest.mark.parametrize("nz, dz", [(1, 0.2), (16, 1e-3)])
def test_slab_thinner_than_half_the_pixel_spacing_is_not_blank(backend, nz, dz):
    # The automatic sample distance takes a few samples across the thinnest extent
    # (shadowless::resolveSampleDistance); with Dr = h/2 alone these slabs got none.
    m = new_mapper(ShadingMode=Mapper.PLAIN_DVR)
    getattr(m, "SetRenderBackendTo" + backend)()
    img = image_data(np.full((nz, 12, 16), 800, np.float32), spacing=(1.0, 1.0, dz))
    opaque = volume_property(opacity=((0, 0.0), (500, 1.0), (1000, 1.0)))
    s = Scene(m, img, opaque, azimuth=0, elevation=0)
    a = s.render()[..., 3]
    print(f"{backend} 16x12x{nz} at z spacing {dz:g}: centre alpha {a[SIZE // 2, SIZE // 2]:.0f}/255")
    assert a[SIZE // 2, SIZE // 2] > 200


# ---- opaque geometry in the same renderer ----------------------------------------------------


def test_opaque_geometry_occludes_the_volume():
    img = image_data(shell_phantom(40))
    m = new_mapper(ShadingMode=Mapper.PLAIN_DVR)
    s = Scene(m, img, azimuth=0, elevation=0)
    without = s.render()
    sphere = vtkSphereSource()
    sphere.SetCenter(19.5, 19.5, 19.5)
    sphere.SetRadius(6.0)
    sphere.SetThetaResolution(32)
    sphere.SetPhiResolution(32)
    pm = vtkPolyDataMapper()
    pm.SetInputConnection(sphere.GetOutputPort())
    actor = vtkActor()
    actor.SetMapper(pm)
    actor.GetProperty().SetColor(0.0, 0.0, 1.0)
    s.ren.AddActor(actor)
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"with geometry: mean |GPU - CPU| {mean:.3f}/255, p99 {p99:.1f}/255")
    assert mean <= 2.0 and p99 <= 8.0
    c = SIZE // 2
    # In front of the sphere the volume still shows; behind it is hidden: the centre pixel
    # gets blue from the sphere and less volume colour than without the sphere.
    assert gpu[c, c, 2] > without[c, c, 2] + 5
    assert gpu[c, c, 0] < without[c, c, 0] - 5
    # Far from the sphere nothing changes.
    assert np.abs(gpu[5, 5] - without[5, 5]).max() <= 1.0


# ---- bad input: a clear error, no crash, nothing drawn ---------------------------------------


class _Errors:
    """Collects the VTK error messages an object reports (and keeps them off stderr)."""

    def __init__(self, obj):
        self.messages = []

        @calldata_type(VTK_STRING)
        def on_error(caller, event, data):
            self.messages.append(data)

        self._callback = on_error
        obj.AddObserver("ErrorEvent", on_error)

    def text(self):
        return " | ".join(self.messages)


def _render_bad(img, expect):
    m = new_mapper()
    errors = _Errors(m)
    s = Scene(m, img)
    out = s.render()
    assert expect in m.GetLastErrorText(), (m.GetLastErrorText(), errors.text())
    assert errors.messages, "the error was reported through VTK"
    assert out[..., 3].max() == 0, "nothing is drawn"
    return m


def test_bad_input_no_scalars():
    img = vtkImageData()
    img.SetDimensions(8, 8, 8)
    _render_bad(img, "no scalars")


def test_bad_input_multicomponent_scalars():
    img = vtkImageData()
    img.SetDimensions(8, 8, 8)
    arr = numpy_to_vtk(np.zeros((512, 3), np.float32), deep=1)
    arr.SetName("rgb")
    img.GetPointData().SetScalars(arr)
    _render_bad(img, "3 components")


def test_bad_input_empty_extent():
    img = vtkImageData()
    img.SetExtent(0, -1, 0, -1, 0, -1)
    _render_bad(img, "is empty")


def test_bad_input_blend_mode():
    m = new_mapper()
    m.SetBlendModeToIsoSurface()  # the projections render (test_mapper_vtk_features.py)
    _Errors(m)
    s = Scene(m, image_data(shell_phantom(16)))
    out = s.render()
    assert "blend mode ISOSURFACE_BLEND (5) is not supported" in m.GetLastErrorText()
    assert out[..., 3].max() == 0


def test_bad_input_not_image_data():
    # VTK's pipeline refuses the connection (the mapper's port requires vtkImageData)
    # and the mapper draws nothing; no crash.
    m = new_mapper()
    errors = _Errors(m)
    s = Scene(m, vtkPolyData())
    out = s.render()
    assert "vtkImageData" in errors.text() + m.GetLastErrorText(), errors.text()
    assert out[..., 3].max() == 0


def test_nan_scalars_render_without_nan_pixels():
    vol = shell_phantom(24)
    vol[5:9, 5:9, 5:9] = np.nan
    vol[12, 12, 12] = np.inf
    m = new_mapper()
    s = Scene(m, image_data(vol))
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    assert np.isfinite(gpu).all() and gpu[..., 3].max() > 50
    mean, p99 = diff_stats(gpu, cpu)
    assert mean <= 2.0 and p99 <= 8.0


# ---- clipping planes and empty-space skipping ------------------------------------------------


def test_clipping_plane_cuts_the_volume_on_gpu_and_cpu():
    from vtkmodules.vtkCommonDataModel import vtkPlane

    m = new_mapper(LightCutFaces=0)  # the rays only (test_mapper_vtk_features.py: the light too)
    s = Scene(m, image_data(shell_phantom(40)), azimuth=0, elevation=0)
    full = s.render()
    plane = vtkPlane()
    plane.SetOrigin(19.5, 19.5, 19.5)
    plane.SetNormal(1.0, 0.0, 0.0)  # keep x >= 19.5: the right half of the view
    m.AddClippingPlane(plane)
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"clipping plane: mean |GPU - CPU| {mean:.3f}/255, p99 {p99:.1f}/255")
    assert mean <= 2.0 and p99 <= 8.0
    c = SIZE // 2
    assert gpu[:, : c - 2, 3].max() == 0, "the clipped half is empty"
    assert gpu[:, c + 2:, 3].max() > 100, "the kept half is drawn"
    assert full[:, : c - 2, 3].max() > 100, "without the plane the left half is drawn"
    assert m.GetPrecomputeCount() == 1, "with LightCutFaces off, clipping does not recompute the field"


def test_empty_space_skipping_changes_no_sample():
    # A small ball in a large empty volume: most blocks are skipped on the GPU, while the
    # CPU reference visits every sample; the images must agree.
    n = 64
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float64)
    r = np.sqrt((x - 40) ** 2 + (y - 22) ** 2 + (z - 30) ** 2)
    vol = (1000.0 * np.exp(-((r / 7.0) ** 2))).astype(np.float32)
    m = new_mapper()
    s = Scene(m, image_data(vol))
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"sparse volume: mean |GPU - CPU| {mean:.3f}/255, p99 {p99:.1f}/255, max {np.abs(gpu - cpu).max():.0f}")
    assert gpu[..., 3].max() > 100
    assert mean <= 2.0 and p99 <= 8.0


# ---- what VTK users set: array selection, cell data, other interpreters ----------------------


def test_scalar_array_selection_and_cell_data():
    vol = shell_phantom(24)
    img = image_data(vol, name="first")
    second = numpy_to_vtk(np.ascontiguousarray(np.zeros_like(vol)).ravel(), deep=1)
    second.SetName("empty")
    img.GetPointData().AddArray(second)
    m = new_mapper()
    s = Scene(m, img)
    a = s.render()
    assert a[..., 3].max() > 100 and m.GetPrecomputeCount() == 1
    m.SetScalarModeToUsePointFieldData()
    m.SelectScalarArray("empty")
    b = s.render()
    assert b[..., 3].max() == 0, "the selected all-zero array is transparent"
    assert m.GetPrecomputeCount() == 2, "a different array recomputes the field"
    # The same values as cell data of a grid one point larger per axis.
    cells = vtkImageData()
    cells.SetDimensions(25, 25, 25)
    arr = numpy_to_vtk(np.ascontiguousarray(vol).ravel(), deep=1)
    arr.SetName("cells")
    cells.GetCellData().SetScalars(arr)
    mc = new_mapper()
    mc.SetScalarModeToUseCellData()
    sc = Scene(mc, cells)
    gpu = sc.render()
    mc.SetRenderBackendToCPU()
    cpu = sc.render()
    mean, p99 = diff_stats(gpu, cpu)
    assert gpu[..., 3].max() > 100 and mean <= 2.0 and p99 <= 8.0


def test_usable_from_pvpython():
    import shutil
    import subprocess

    pvpython = shutil.which("pvpython")
    assert pvpython, "pvpython (Debian's paraview package) is installed by scripts/setup.sh"
    site = os.path.dirname(os.path.dirname(shadowless.__file__))
    code = (
        "import sys; sys.path.insert(0, %r)\n"
        "import shadowless\n"
        "m = shadowless.vtkAmbientFieldVolumeMapper()\n"
        "print(m.GetClassName(), m.GetNumberOfLightsMaxValue())\n" % site
    )
    out = subprocess.run([pvpython, "-c", code], capture_output=True, text=True, timeout=120)
    assert "vtkOpenGLAmbientFieldVolumeMapper 4096" in out.stdout, out.stdout + out.stderr


def test_field_grid_is_reported_and_the_precompute_can_be_cancelled():
    vol = shell_phantom(24)
    m = new_mapper(FieldResolutionScale=0.5)
    s = Scene(m, image_data(vol, spacing=(1.0, 1.0, 2.0)))
    s.render()
    f = core.compute_field(vol, spacing=(1.0, 1.0, 2.0), lights=24, field_scale=0.5,
                           opacity=[(0, 0.0), (250, 0.0), (500, 0.3), (1000, 0.9)])
    assert list(m.GetFieldDimensions()) == list(f.dims)
    assert list(m.GetFieldSpacing()) == pytest.approx(list(f.spacing))
    # An observer of the mapper's progress aborts the next precompute.
    m.AddObserver("ProgressEvent", lambda obj, ev: obj.SetAbortExecute(1))
    m.SetNumberOfLights(48)
    errors = _Errors(m)
    out = s.render()
    assert "cancelled" in m.GetLastErrorText() and errors.messages
    assert out[..., 3].max() == 0 and m.GetPrecomputeCount() == 1
    # An abort stays an abort: renders of the same state do not restart it...
    m.RemoveAllObservers()
    out = s.render()
    assert "cancelled" in m.GetLastErrorText() and out[..., 3].max() == 0
    assert m.GetPrecomputeCount() == 1
    # ...a change of what the field depends on does.
    m.SetNumberOfLights(40)
    out = s.render()
    assert m.GetLastErrorText() == "" and out[..., 3].max() > 0 and m.GetPrecomputeCount() == 2
