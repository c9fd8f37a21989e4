"""What a VTK or Slicer user sets on a volume mapper, against vtkGPUVolumeRayCastMapper.

Blend modes (the intensity projections render through VTK's own ray caster and need no
field), cropping (the 27 regions of vtkVolumeMapper, drawn as VTK's GPU mapper draws them,
on both of our backends), cut faces lit by the precompute (LightCutFaces) and the
mapper settings Slicer's displayable manager calls. Every comparison renders the same
scene with both mappers offscreen through the project's EGL window. Run with -s to see
the figures.
"""

import numpy as np
import pytest

import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (vtkGPUVolumeRayCastMapper)
from vtkmodules.vtkCommonCore import VTK_STRING
from vtkmodules.vtkCommonDataModel import vtkPlane
from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper, vtkVolumeMapper

from shadowless import scene as _scene

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import Mapper, Scene, image_data, new_mapper, shell_phantom, volume_property  # noqa: E402

SD = 0.5  # sample distance of both mappers
# Opacity everywhere above 100, so that every projection has something to show.
RAMP = volume_property(opacity=((0, 0.0), (100, 0.05), (600, 0.4), (1000, 0.9)),
                       color=((0, 0.2, 0.3, 0.9), (500, 1.0, 0.6, 0.3), (1000, 1.0, 1.0, 1.0)))


def vtk_mapper():
    m = vtkGPUVolumeRayCastMapper()
    m.AutoAdjustSampleDistancesOff()
    m.SetSampleDistance(SD)
    m.SetUseJittering(False)
    return m


def phantom_image():
    return image_data(shell_phantom(40) + 150.0)  # the background too lies in the TF's range


def render_pair(configure, settings=None, prop=RAMP, img=None):
    """The same scene with our mapper and VTK's, `configure(mapper)` applied to both."""
    img = img or phantom_image()
    ours = new_mapper(SampleDistance=SD, **(settings or {}))
    theirs = vtk_mapper()
    images = []
    for m in (ours, theirs):
        configure(m)
        images.append(Scene(m, img, prop).render())
    return ours, images[0], images[1]


def diff(a, b):
    d = np.abs(a - b)
    return d.mean(), d.max()


# ---- blend modes ---------------------------------------------------------------------------

BLENDS = {
    "MaximumIntensity": vtkVolumeMapper.MAXIMUM_INTENSITY_BLEND,
    "MinimumIntensity": vtkVolumeMapper.MINIMUM_INTENSITY_BLEND,
    "AverageIntensity": vtkVolumeMapper.AVERAGE_INTENSITY_BLEND,
    "Additive": vtkVolumeMapper.ADDITIVE_BLEND,
}


@pytest.mark.parametrize("name", BLENDS)
def test_intensity_projections_equal_vtk_and_compute_no_field(name):
    # The minimum projection of the phantom is its background: invert it for that one.
    img = image_data(1150.0 - shell_phantom(40)) if name == "MinimumIntensity" else phantom_image()
    ours, a, b = render_pair(lambda m: m.SetBlendMode(BLENDS[name]), img=img)
    mean, worst = diff(a, b)
    print(f"{name}: |ours - VTK| mean {mean:.3f}/255, max {worst:.0f}/255; VTK alpha max {b[..., 3].max():.0f}")
    assert b[..., 3].max() > 10 and len(np.unique(b[..., :4])) > 10, "VTK drew a non-trivial image"
    assert worst <= 1.0, "within 1/255 of vtkGPUVolumeRayCastMapper at every pixel"
    assert ours.GetPrecomputeCount() == 0 and ours.GetFieldMemoryBytes() == 0, "no field is computed"
    assert ours.GetLastErrorText() == ""


def test_projection_honours_clipping_cropping_and_the_average_range():
    plane = vtkPlane()
    plane.SetOrigin(17.0, 19.5, 19.5)
    plane.SetNormal(1.0, 0.2, 0.0)

    def configure(m):
        m.SetBlendMode(vtkVolumeMapper.AVERAGE_INTENSITY_BLEND)
        m.SetAverageIPScalarRange(300.0, 2000.0)
        m.AddClippingPlane(plane)
        m.CroppingOn()
        m.SetCroppingRegionPlanes(5, 30, 8, 34, 4, 28)
        m.SetCroppingRegionFlagsToCross()

    ours, a, b = render_pair(configure)
    mean, worst = diff(a, b)
    plain = Scene(vtk_mapper(), phantom_image(), RAMP)
    plain.mapper.SetBlendMode(vtkVolumeMapper.AVERAGE_INTENSITY_BLEND)
    uncut = plain.render()
    print(f"average, clipped and cropped: |ours - VTK| mean {mean:.3f}/255, max {worst:.0f}/255; "
          f"vs uncut {diff(a, uncut)[0]:.1f}/255")
    assert worst <= 1.0
    assert diff(a, uncut)[0] > 2.0, "the plane, the cropping and the range change the image"


def test_switching_back_to_composite_computes_the_field_then():
    m = new_mapper(SampleDistance=SD)
    m.SetBlendMode(vtkVolumeMapper.MAXIMUM_INTENSITY_BLEND)
    s = Scene(m, phantom_image(), RAMP)
    mip = s.render()
    assert m.GetPrecomputeCount() == 0
    m.SetBlendModeToComposite()
    composite = s.render()
    assert m.GetPrecomputeCount() == 1 and diff(mip, composite)[0] > 2.0


@pytest.mark.parametrize("blend", ["ISOSURFACE_BLEND", "SLICE_BLEND"])
def test_isosurface_and_slice_blends_are_refused_clearly(blend):
    m = new_mapper()
    m.SetBlendMode(getattr(vtkVolumeMapper, blend))
    s = Scene(m, phantom_image(), RAMP)
    img = s.render()
    err = m.GetLastErrorText()
    print(err)
    assert blend in err and "COMPOSITE_BLEND" in err
    assert img[..., 3].max() == 0 and m.GetPrecomputeCount() == 0


def test_the_cpu_backend_refuses_a_projection():
    m = new_mapper()
    m.SetBlendMode(vtkVolumeMapper.MAXIMUM_INTENSITY_BLEND)
    m.SetRenderBackendToCPU()
    img = Scene(m, phantom_image(), RAMP).render()
    assert "MAXIMUM_INTENSITY_BLEND" in m.GetLastErrorText() and "GPU" in m.GetLastErrorText()
    assert img[..., 3].max() == 0


# ---- cropping ----------------------------------------------------------------------------

CROPS = ["SubVolume", "Fence", "InvertedFence", "Cross", "InvertedCross"]
PLANES = (15.5, 24.0, 16.0, 23.5, 15.0, 24.5)


def crop(m, flags):
    m.CroppingOn()
    m.SetCroppingRegionPlanes(*PLANES)
    getattr(m, "SetCroppingRegionFlagsTo" + flags)()


@pytest.mark.parametrize("flags", CROPS)
def test_cropping_equals_vtk(flags):
    # PLAIN_DVR is VTK's unshaded composite (test_mapper.py): the cropping is all that differs.
    ours, a, b = render_pair(lambda m: crop(m, flags), {"ShadingMode": Mapper.PLAIN_DVR}, volume_property())
    mean, worst = diff(a, b)
    p99 = np.percentile(np.abs(a - b), 99)
    uncropped = Scene(vtk_mapper(), phantom_image(), volume_property()).render()
    print(f"crop {flags}: |ours - VTK| mean {mean:.3f}/255, p99 {p99:.1f}/255, max {worst:.0f}/255; "
          f"vs uncropped {diff(b, uncropped)[0]:.1f}/255")
    assert diff(b, uncropped)[0] > 1.0, "the cropping changes VTK's image"
    assert mean <= 0.5 and p99 <= 2.0


@pytest.mark.parametrize("flags", ["SubVolume", "InvertedCross"])
def test_cropping_gpu_equals_cpu_with_the_field(flags):
    m = new_mapper(LightCutFaces=0)
    crop(m, flags)
    s = Scene(m, phantom_image())
    gpu = s.render()
    m.SetRenderBackendToCPU()
    cpu = s.render()
    d = np.abs(gpu - cpu)
    print(f"crop {flags}, fusion: |GPU - CPU| mean {d.mean():.3f}/255, p99 {np.percentile(d, 99):.1f}/255")
    assert gpu[..., 3].max() > 100
    assert d.mean() <= 2.0 and np.percentile(d, 99) <= 8.0


def test_cropping_with_a_direction_matrix_equals_vtk():
    img = phantom_image()
    img.SetDirectionMatrix(-1, 0, 0, 0, 1, 0, 0, 0, -1)  # flipped x and z
    img.SetOrigin(39, 0, 39)
    ours, a, b = render_pair(lambda m: crop(m, "Fence"), {"ShadingMode": Mapper.PLAIN_DVR}, volume_property(),
                             img=img)
    mean, worst = diff(a, b)
    print(f"crop with direction: |ours - VTK| mean {mean:.3f}/255, max {worst:.0f}/255")
    assert b[..., 3].max() > 100 and mean <= 0.5 and np.percentile(np.abs(a - b), 99) <= 2.0


def test_cropping_planes_without_volume_are_an_error():
    m = new_mapper()
    m.CroppingOn()
    m.SetCroppingRegionPlanes(20, 10, 0, 39, 0, 39)
    img = Scene(m, phantom_image()).render()
    assert "CroppingRegionPlanes" in m.GetLastErrorText() and img[..., 3].max() == 0


# ---- cut faces are lit ---------------------------------------------------------------------

N = 40
# Half-way between points 18 and 19. The opacity steps at 500, the value trilinear
# interpolation takes half-way between 0 and 1000: a ball whose points up to x = 18 are
# set to 0 ends exactly on the plane, for the rays and for the precompute's sub-samples.
CUT_X = 18.5
SOLID = volume_property(opacity=((0, 0.0), (499, 0.0), (501, 0.9), (1000, 0.9)),
                        color=((0, 1.0, 1.0, 1.0), (1000, 1.0, 1.0, 1.0)))


def solid_ball(removed=False):
    z, y, x = np.mgrid[0:N, 0:N, 0:N].astype(np.float64)
    c = (N - 1) / 2.0
    v = np.where(np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) < 0.45 * N, 1000.0, 0.0)
    if removed:
        v[:, :, : int(CUT_X) + 1] = 0.0  # the points below the plane
    return image_data(v.astype(np.float32))


def cut_plane():
    p = vtkPlane()
    p.SetOrigin(CUT_X, 0.0, 0.0)
    p.SetNormal(1.0, 0.0, 0.0)  # keep x >= CUT_X
    return p


def face_ambient(img_data, light_cut, plane=True):
    """The mean ambient-only brightness of the cut face, seen head-on from -x."""
    m = new_mapper(ShadingMode=Mapper.AMBIENT_ONLY, Dim1=1.0, LightCutFaces=light_cut, NumberOfLights=72)
    if plane:
        m.AddClippingPlane(cut_plane())
    s = Scene(m, img_data, SOLID, azimuth=-90, elevation=0)
    rgba = s.render()
    c = rgba.shape[0] // 2
    face = rgba[c - 8: c + 8, c - 8: c + 8, 0] / 255.0  # the middle of the face disc
    return face.mean(), m


def test_a_cut_face_is_lit_as_if_the_data_were_removed():
    lit, m = face_ambient(solid_ball(), 1)
    removed, _ = face_ambient(solid_ball(removed=True), 0)
    dark, _ = face_ambient(solid_ball(), 0)
    print(f"cut face ambient: LightCutFaces on {lit:.3f}, data removed {removed:.3f}, off {dark:.3f}")
    assert removed > 0.2 and dark < 0.25 * removed, "the scene shows the effect"
    assert abs(lit - removed) <= 0.05 * removed, "within 5% of the removed-data ambient"
    assert m.GetPrecomputeCount() == 1


def test_a_plane_change_recomputes_and_a_camera_move_does_not():
    m = new_mapper(LightCutFaces=1)
    plane = cut_plane()
    m.AddClippingPlane(plane)
    s = Scene(m, solid_ball(), SOLID, azimuth=-90, elevation=0)
    s.render()
    assert m.GetPrecomputeCount() == 1
    s.ren.GetActiveCamera().Azimuth(20)
    s.render()
    assert m.GetPrecomputeCount() == 1, "a camera move keeps the field"
    s.volume.RotateZ(5)  # moves the plane in dataset coordinates
    s.render()
    assert m.GetPrecomputeCount() == 2, "the volume's matrix moves the cut"
    plane.SetOrigin(CUT_X + 3, 0, 0)
    assert m.FieldNeedsUpdate(s.volume)
    s.render()
    assert m.GetPrecomputeCount() == 3, "a plane change recomputes"
    m.CroppingOn()
    m.SetCroppingRegionPlanes(*PLANES)
    s.render()
    assert m.GetPrecomputeCount() == 4, "cropping cuts the light too"
    m.SetLightCutFaces(0)
    s.render()
    assert m.GetPrecomputeCount() == 5
    plane.SetOrigin(CUT_X, 0, 0)
    m.CroppingOff()
    s.render()
    assert m.GetPrecomputeCount() == 5, "with LightCutFaces off, the cut never recomputes"


def test_light_cut_faces_without_a_cut_computes_nothing_new():
    m = new_mapper()
    s = Scene(m, solid_ball(), SOLID)
    on = s.render()
    m.LightCutFacesOff()
    off = s.render()
    assert m.GetPrecomputeCount() == 1 and np.array_equal(on, off)


# ---- shading inputs and the settings Slicer calls -----------------------------------------


def _observe(mapper, event):
    texts = []

    def on(obj, ev, data):
        texts.append(data)

    on.CallDataType = VTK_STRING  # the message
    mapper.AddObserver(event, on)
    return texts


def test_lock_sample_distance_to_input_spacing_as_vtk():
    def configure(m):
        m.SetSampleDistance(6.0)  # not used: the lock takes the spacing-adjusted distance
        m.LockSampleDistanceToInputSpacingOn()

    ours, a, b = render_pair(configure, {"ShadingMode": Mapper.PLAIN_DVR}, volume_property())
    far = Scene(new_mapper(ShadingMode=Mapper.PLAIN_DVR, SampleDistance=6.0), phantom_image(),
                volume_property()).render()
    mean, worst = diff(a, b)
    print(f"LockSampleDistanceToInputSpacing: |ours - VTK| mean {mean:.3f}/255, max {worst:.0f}/255; "
          f"vs unlocked at 6.0: mean {diff(a, far)[0]:.1f}/255, max {diff(a, far)[1]:.0f}/255")
    assert mean <= 0.5 and diff(a, far)[1] > 10.0, "the lock, not SampleDistance 6, sets the step"


@pytest.mark.parametrize("setting, word", [("AutoAdjustSampleDistancesOn", "AutoAdjustSampleDistances"),
                                           ("UseJitteringOn", "UseJittering")])
def test_unsupported_sampling_settings_warn_once(setting, word):
    m = new_mapper(ShadingMode=Mapper.PLAIN_DVR)
    warnings = _observe(m, "WarningEvent")
    s = Scene(m, phantom_image())
    plain = s.render()
    getattr(m, setting)()
    first = s.render()
    s.render()
    print(warnings)
    assert sum(word in w for w in warnings) == 1, "one warning, naming the setting"
    assert np.array_equal(plain, first), "the fixed, unjittered sampling"


def test_a_mask_and_a_2d_transfer_function_are_refused():
    m = new_mapper()
    s = Scene(m, phantom_image())
    m.SetMaskInput(phantom_image())
    assert s.render()[..., 3].max() == 0 and "SetMaskInput" in m.GetLastErrorText()
    m.SetMaskInput(None)
    assert s.render()[..., 3].max() > 0 and m.GetLastErrorText() == ""
    s.prop.SetTransferFunctionModeTo2D()
    assert s.render()[..., 3].max() == 0 and "TF_2D" in m.GetLastErrorText()
