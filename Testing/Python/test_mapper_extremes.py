"""vtkAmbientFieldVolumeMapper at the edges of its input space: a camera inside the
volume, parallel projection, 1-pixel and very thin windows, the fusion weights at their
maxima with a float16 field, a 1x1x1 volume, one-voxel-thick volumes, all-NaN and
constant volumes.

Every case renders through both backends of the same mapper: the GPU image (the fusion
shader) must agree with the CPU one (the core's reference ray caster) as
TestAmbientFieldCPUBackend requires (mean |difference| <= 2/255, 99th percentile <= 8/255),
and the CPU backend's float output (RenderCPU) must be finite and within [0, 1].
SHADOWLESS_LONG_TESTS=1 adds a 4096 x 4096 window (about a minute on llvmpipe).
"""

import os

import numpy as np
import pytest

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import Mapper, Scene, image_data, new_mapper, shell_phantom, volume_property

LONG = os.environ.get("SHADOWLESS_LONG_TESTS") == "1"
FLAT = volume_property(opacity=((0, 0.5), (1000, 0.5)), color=((0, 1, 1, 1), (1000, 1, 1, 1)))


def both_backends(scene):
    """(GPU image, CPU image) through the window (0..255, rows bottom to top) and the CPU
    backend's float RGBA, after checking that neither reported an error."""
    m = scene.mapper
    m.SetRenderBackend(Mapper.GPU)
    gpu = scene.render()
    assert m.GetLastErrorText() == "", m.GetLastErrorText()
    m.SetRenderBackend(Mapper.CPU)
    cpu = scene.render()
    assert m.GetLastErrorText() == "", m.GetLastErrorText()
    w, h = scene.win.GetSize()
    buf = np.zeros(w * h * 4, np.float32)
    assert m.RenderCPU(scene.ren, scene.volume, buf, w, h), m.GetLastErrorText()
    rgba = buf.reshape(h, w, 4)
    assert np.isfinite(rgba).all(), "non-finite pixels"
    assert rgba.min() >= 0.0 and rgba.max() <= 1.0 + 1e-6, (rgba.min(), rgba.max())
    return gpu, cpu, rgba


def covered(img):
    return int((img[..., :3].max(axis=-1) > 2).sum())


def assert_agree(gpu, cpu, what):
    d = np.abs(gpu[..., :3] - cpu[..., :3])
    mean, p99 = d.mean(), np.percentile(d, 99)
    print(f"\n{what}: {covered(gpu)} of {gpu.shape[0] * gpu.shape[1]} pixels covered; "
          f"|GPU - CPU| mean {mean:.3f}, p99 {p99:.0f}, max {d.max():.0f} (/255)")
    assert mean <= 2.0 and p99 <= 8.0, f"{what}: |GPU - CPU| mean {mean:.2f}, p99 {p99:.1f} (/255)"


def thin_slab(axis, n=32):
    """The middle slice of the shell phantom along axis 0 (z), 1 (y) or 2 (x), kept 3-D."""
    vol = shell_phantom(n)
    index = [slice(None)] * 3
    index[axis] = slice(n // 2, n // 2 + 1)
    return np.ascontiguousarray(vol[tuple(index)])


# ---- cameras -------------------------------------------------------------------------------


@pytest.mark.parametrize("position, focal, up", [
    ((15.5, 15.5, 15.5), (16.5, 15.8, 15.7), (0, 0, 1)),  # at the centre, looking along x
    ((15.5, 15.5, 25.0), (15.5, 15.5, 0.0), (0, 1, 0)),   # inside, near the +z face
])
def test_camera_inside_the_volume(position, focal, up):
    s = Scene(new_mapper(), image_data(shell_phantom(32)), size=48)
    cam = s.ren.GetActiveCamera()
    cam.SetPosition(*position)
    cam.SetFocalPoint(*focal)
    cam.SetViewUp(*up)
    s.ren.ResetCameraClippingRange()
    gpu, cpu, _ = both_backends(s)
    assert covered(gpu) == 48 * 48, "inside the shell every ray meets it"
    assert_agree(gpu, cpu, f"camera at {position}")


@pytest.mark.parametrize("zoom, elevation", [(1.0, 20.0), (3.0, 20.0), (1.0, 90.0)])
def test_parallel_projection(zoom, elevation):
    s = Scene(new_mapper(), image_data(shell_phantom(32)), size=48, elevation=elevation)
    cam = s.ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    s.ren.ResetCamera()
    cam.Zoom(zoom)
    s.ren.ResetCameraClippingRange()
    gpu, cpu, _ = both_backends(s)
    assert covered(gpu) > 0
    assert_agree(gpu, cpu, f"parallel projection, zoom {zoom}, elevation {elevation}")


# ---- windows ---------------------------------------------------------------------------------


@pytest.mark.parametrize("width, height", [(1, 1), (1, 64), (64, 1)])
def test_tiny_and_thin_windows(width, height):
    s = Scene(new_mapper(), image_data(shell_phantom(32)), size=48)
    s.win.SetSize(width, height)
    gpu, cpu, rgba = both_backends(s)
    assert gpu.shape[:2] == (height, width) and rgba.shape[:2] == (height, width)
    assert_agree(gpu, cpu, f"{width} x {height} window")


@pytest.mark.skipif(not LONG, reason="4096 x 4096 takes about a minute on llvmpipe "
                    "(SHADOWLESS_LONG_TESTS=1)")
def test_4096_window():
    s = Scene(new_mapper(NumberOfLights=8), image_data(shell_phantom(8)), size=4096)
    gpu, cpu, _ = both_backends(s)
    assert covered(gpu) > 4096 * 4096 // 10
    assert_agree(gpu, cpu, "4096 x 4096 window")


# ---- shading extremes -------------------------------------------------------------------------


def test_fusion_weights_at_their_maxima_with_a_float16_field():
    m = new_mapper(FieldPrecision=Mapper.FLOAT16)
    m.SetDim1(1e9)  # clamped to the maximum
    m.SetDim2(1e9)
    assert m.GetDim1() == m.GetDim1MaxValue() and m.GetDim2() == m.GetDim2MaxValue()
    s = Scene(m, image_data(shell_phantom(32)), size=48)
    gpu, cpu, rgba = both_backends(s)
    # 8 x each light term overflows [0, 1] on most of the shell: clamped, not wrapped.
    assert rgba[..., :3].max() == pytest.approx(1.0)
    assert (rgba[..., :3] >= 1.0 - 1e-6).any(axis=-1).sum() > covered(gpu) // 4
    assert_agree(gpu, cpu, "Dim1 = Dim2 = 8, float16 field")


# ---- degenerate volumes -----------------------------------------------------------------------


def test_a_single_voxel_is_drawn_alike_by_both_backends():
    """1x1x1, opacity 0.5: the ray domain is a cube one spacing wide around the point;
    the mapper's bounds must be that cube, or VTK's clipping range flattens onto the point
    and neither backend draws anything."""
    s = Scene(new_mapper(), image_data(np.full((1, 1, 1), 500.0, np.float32)), FLAT, size=32)
    assert s.volume.GetBounds() == (-0.5, 0.5, -0.5, 0.5, -0.5, 0.5)
    gpu, cpu, rgba = both_backends(s)
    assert covered(gpu) > 100 and covered(cpu) > 100, (covered(gpu), covered(cpu))
    assert 0.3 < rgba[..., 3].max() < 0.7, "one unit of opacity 0.5: alpha near 0.5"
    assert_agree(gpu, cpu, "1x1x1")


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_one_voxel_thick_volumes(axis):
    vol = thin_slab(axis)
    spacing = (0.5, 0.5, 2.0)
    s = Scene(new_mapper(), image_data(vol, spacing=spacing), size=48)
    bounds = s.volume.GetBounds()
    thin = 2 - axis  # numpy [z, y, x] -> VTK x, y, z
    assert bounds[2 * thin + 1] - bounds[2 * thin] == pytest.approx(spacing[thin])
    gpu, cpu, _ = both_backends(s)
    assert covered(gpu) > 0, f"a slab one voxel thick along {'zyx'[axis]} is invisible"
    assert_agree(gpu, cpu, f"one voxel thick along {'zyx'[axis]}")


def test_an_all_nan_volume_is_transparent():
    s = Scene(new_mapper(), image_data(np.full((16, 16, 16), np.nan, np.float32)), size=32)
    gpu, cpu, rgba = both_backends(s)
    assert rgba.max() == 0.0 and covered(gpu) == 0 and covered(cpu) == 0


def test_nan_and_inf_voxels_are_transparent_among_finite_ones():
    vol = shell_phantom(32)
    vol[::3, ::2, :] = np.nan
    vol[1::5, :, ::4] = np.inf
    s = Scene(new_mapper(), image_data(vol), size=48)
    gpu, cpu, _ = both_backends(s)
    assert covered(gpu) > 0
    assert_agree(gpu, cpu, "NaN and Inf voxels")


def test_a_constant_volume_is_a_uniform_block():
    s = Scene(new_mapper(), image_data(np.full((16, 16, 16), 500.0, np.float32)), FLAT, size=32)
    gpu, cpu, _ = both_backends(s)
    assert covered(gpu) > 0
    assert_agree(gpu, cpu, "constant 500")
