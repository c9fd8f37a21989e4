"""The readers keep the image's geometry (shadowless.io.read_image) and the renderers honour
it: a flipped and a permuted NRRD, an oblique NIfTI and a synthetic DICOM series each
render as their identity counterparts transformed, compared numerically (world-space
voxel positions, then images through the CPU ray caster and the VTK mapper)."""

import numpy as np
import pytest

from conftest import assert_bad_input, run_cli

from shadowless import core  # noqa: E402  (a missing build must fail, not skip)
from shadowless import io as sio  # noqa: E402

sitk = pytest.importorskip("SimpleITK", reason="SimpleITK is the reader (scripts/setup.sh)")

SPACING = (0.9, 0.7, 1.3)
ORIGIN = (-12.0, 4.0, 30.0)
SHAPE = (14, 18, 22)  # [z, y, x]


def phantom():
    """CT-like int16: air, a bone ball off centre and a bone block in one corner, so that
    any flip or permutation of the axes shows."""
    nz, ny, nx = SHAPE
    z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    v = np.full(SHAPE, -1000, np.int16)
    ball = (x - 0.45 * nx) ** 2 + (y - 0.5 * ny) ** 2 + (z - 0.5 * nz) ** 2 < (0.3 * ny) ** 2
    v[ball] = 1200
    v[1:4, 2:5, nx - 6:nx - 2] = 800
    return v


def reoriented(volume, spacing, origin, direction):
    """The same world image stored on other axes: `direction` (a signed permutation, file
    axis a -> world axis) gives the file's array, spacing and origin."""
    d = np.asarray(direction, dtype=np.float64)
    world = np.argmax(np.abs(d), axis=0)  # file axis a -> world axis world[a]
    sign = d[world, range(3)]
    a = volume.transpose(2, 1, 0)  # [x, y, z]
    n = a.shape
    for w in range(3):
        if sign[list(world).index(w)] < 0:
            a = np.flip(a, axis=w)
    f = a.transpose(world)  # [file axis 0, 1, 2]
    o = [origin[w] + ((n[w] - 1) * spacing[w] if sign[list(world).index(w)] < 0 else 0.0)
         for w in range(3)]
    return np.ascontiguousarray(f.transpose(2, 1, 0)), tuple(spacing[w] for w in world), tuple(o)


def write_nrrd(path, volume, spacing, origin, direction):
    nz, ny, nx = volume.shape
    d = np.asarray(direction, dtype=np.float64) * np.asarray(spacing)
    dirs = " ".join("(" + ",".join(f"{v:.17g}" for v in d[:, a]) + ")" for a in range(3))
    header = ("NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\n"
              f"sizes: {nx} {ny} {nz}\nspace directions: {dirs}\n"
              f"space origin: ({','.join(f'{v:.17g}' for v in origin)})\n"
              "kinds: domain domain domain\nencoding: raw\nendian: little\n\n")
    path.write_bytes(header.encode() + volume.astype("<i2").tobytes())
    return path


def world_samples(image):
    """{world position (rounded): value} of every voxel."""
    nz, ny, nx = image.volume.shape
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    idx = np.stack([i.ravel(), j.ravel(), k.ravel(), np.ones(i.size)])
    w = (image.index_to_world() @ idx)[:3].T
    order = np.lexsort(np.round(w, 6).T[::-1])
    return np.round(w[order], 6), image.volume.ravel()[order]


def render_png(path, tmp_path, name, *extra):
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy

    out = tmp_path / f"{name}.png"
    r = run_cli("render", path, "-o", out, "--no-progress", "--size", "40x36", "--mode", "dvr",
                "--preset", "ct-bone", *extra)
    assert r.returncode == 0, r.stderr
    reader = vtkPNGReader()
    reader.SetFileName(str(out))
    reader.Update()
    img = reader.GetOutput()
    w, h, _ = img.GetDimensions()
    return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, 3)[::-1].astype(int)


FLIP_X = [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]
PERMUTED = [[0, 1, 0], [0, 0, -1], [1, 0, 0]]  # file axes -> world z, x, -y


@pytest.mark.parametrize("direction", [FLIP_X, PERMUTED], ids=["flipped", "permuted"])
def test_reoriented_nrrd_is_the_same_world_image(tmp_path, direction):
    v = phantom()
    base = sio.read_image(write_nrrd(tmp_path / "id.nrrd", v, SPACING, ORIGIN, np.eye(3)))
    f, s, o = reoriented(v, SPACING, ORIGIN, direction)
    moved = sio.read_image(write_nrrd(tmp_path / "re.nrrd", f, s, o, direction))
    np.testing.assert_array_equal(moved.direction_matrix(), direction)
    assert moved.volume.shape != base.volume.shape or not np.array_equal(moved.volume, base.volume)
    np.testing.assert_allclose(moved.world_bounds(), base.world_bounds(), atol=1e-9)
    wb, vb = world_samples(base)
    wm, vm = world_samples(moved)
    np.testing.assert_allclose(wm, wb, atol=1e-6)
    np.testing.assert_array_equal(vm, vb)
    # Rendered from the same camera, the two files give the same image on both paths.
    for backend, view in (("cpu", []), ("gpu", ["--view", "anterior", "--azimuth", "20"])):
        a = render_png(tmp_path / "id.nrrd", tmp_path, "a", "--backend", backend, *view)
        b = render_png(tmp_path / "re.nrrd", tmp_path, "b", "--backend", backend, *view)
        diff = np.abs(a - b)
        assert a.max() > 50 and diff.max() <= 1, (backend, view, diff.max())


def test_brain_mri_flipped_y_reads_and_renders():
    """The brain MRI's NRRD has y to anterior in LPS (direction diag(1, -1, 1)): refused as
    a reflection before, read now with its direction."""
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / ".cache" / "data" / "brain1_image.nrrd"
    if not path.is_file():
        pytest.skip("no brain MRI (scripts/fetch_data.sh)")
    image = sio.read_image(path)
    np.testing.assert_array_equal(image.direction_matrix(), np.diag([1.0, -1.0, 1.0]))
    assert image.volume.shape == (25, 256, 256)
    with pytest.raises(sio.VolumeError, match="is not the identity.*read_image"):
        sio.read_volume(path)


def rotation(axis, degrees):
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


OBLIQUE = rotation(2, 30.0) @ rotation(0, 20.0)


def test_oblique_nifti_renders_as_its_identity_counterpart_turned(tmp_path):
    from vtkmodules.vtkCommonMath import vtkMatrix4x4
    from vtkmodules.vtkIOImage import vtkNIFTIImageWriter

    from shadowless import scene

    v = phantom()
    # An independent writer: VTK's, with the placement as NIfTI's sform in RAS.
    ras = np.diag([-1.0, -1.0, 1.0])
    lps_origin = np.asarray(ORIGIN)
    m = vtkMatrix4x4()
    for r in range(3):
        for c in range(3):
            m.SetElement(r, c, (ras @ OBLIQUE)[r, c])
        m.SetElement(r, 3, (ras @ lps_origin)[r])
    writer = vtkNIFTIImageWriter()
    writer.SetFileName(str(tmp_path / "oblique.nii"))
    writer.SetInputData(scene.image_data(v, SPACING, (0.0, 0.0, 0.0)))
    writer.SetSFormMatrix(m)
    writer.SetQFormMatrix(m)
    writer.Write()
    image = sio.read_image(tmp_path / "oblique.nii")
    np.testing.assert_allclose(image.direction_matrix(), OBLIQUE, atol=1e-6)
    np.testing.assert_allclose(image.origin, ORIGIN, atol=1e-4)
    np.testing.assert_allclose(image.spacing, SPACING, rtol=1e-6)
    np.testing.assert_array_equal(image.volume, v)

    # The CLI renders it in LPS from an anterior camera, on the CPU (a world -> NDC matrix
    # times the data -> world matrix) and through the mapper (the image's direction
    # matrix): the same image.
    images = {b: render_png(tmp_path / "oblique.nii", tmp_path, b, "--backend", b, "--view",
                            "anterior", "--stats", tmp_path / f"{b}.json") for b in ("cpu", "gpu")}
    diff = np.abs(images["cpu"] - images["gpu"])
    assert images["cpu"].max() > 50 and diff.max() <= 2 and diff.mean() < 0.2, diff.max()
    # The identity counterpart, rendered by the core's own camera model from the camera
    # turned into the dataset frame: the same image again.
    import json

    cam = json.loads((tmp_path / "cpu.json").read_text())["camera"]
    to_data = np.linalg.inv(image.data_to_world())

    def point(p):
        return tuple((to_data @ np.append(p, 1.0))[:3])

    counterpart = dict(position=point(cam["position"]), focal_point=point(cam["focal_point"]),
                       view_up=tuple(to_data[:3, :3] @ np.asarray(cam["view_up"])),
                       view_angle=cam["view_angle"])
    opacity, color = core.preset("ct-bone", -1000, 1200)
    rgba, _ = core.render(v, spacing=SPACING, origin=ORIGIN, opacity=opacity, color=color,
                          width=40, height=36, mode="dvr", camera=counterpart)
    turned = np.rint(np.clip(rgba[..., :3], 0, 1) * 255).astype(int)
    diff = np.abs(turned - images["cpu"])
    assert diff.max() <= 2 and diff.mean() < 0.2, (diff.max(), diff.mean())


# ---- DICOM ----------------------------------------------------------------------------------


def write_dicom_series(directory, volume, spacing, origin, direction, uid, slope=1.0,
                       intercept=-1024.0, skip=(), shuffle=True):
    """A CT series with SimpleITK: one file per slice, ImagePositionPatient and
    ImageOrientationPatient from the geometry, the rescale slope and intercept (GDCM
    stores (v - intercept) / slope), file names in a shuffled order (the reader must sort
    by position)."""
    directory.mkdir(exist_ok=True)
    d = np.asarray(direction, dtype=np.float64)
    stored = volume.astype(np.int16)
    order = np.random.default_rng(7).permutation(volume.shape[0]) if shuffle else range(volume.shape[0])
    writer = sitk.ImageFileWriter()
    writer.KeepOriginalImageUIDOn()
    for n, k in enumerate(order):
        if k in skip:
            continue
        sl = sitk.GetImageFromArray(stored[k:k + 1])
        sl.SetSpacing(tuple(spacing))
        position = np.asarray(origin) + d[:, 2] * spacing[2] * k
        tags = {
            "0008|0060": "CT", "0020|000d": uid + ".1", "0020|000e": uid,
            "0020|0013": str(k + 1),
            "0020|0032": "\\".join(f"{p:.6f}" for p in position),
            "0020|0037": "\\".join(f"{c:.9f}" for c in list(d[:, 0]) + list(d[:, 1])),
            "0028|1053": f"{slope:g}", "0028|1052": f"{intercept:g}",
            "0018|0050": f"{spacing[2]:g}", "0008|0018": f"{uid}.{k + 100}",
        }
        for tag, value in tags.items():
            sl.SetMetaData(tag, value)
        writer.SetFileName(str(directory / f"s{uid[-3:].strip('.')}_{n:03d}.dcm"))
        writer.Execute(sl)
    return directory


UID = "1.2.826.0.1.3680043.2.1125.42"


def test_dicom_series_sorted_oriented_and_rescaled(tmp_path):
    v = phantom()
    d = rotation(0, 15.0)  # an oblique gantry tilt-like orientation
    write_dicom_series(tmp_path / "ct", v, SPACING, ORIGIN, d, UID)
    image = sio.read_image(tmp_path / "ct")
    assert image.series == UID and image.volume.dtype == np.int16
    np.testing.assert_array_equal(image.volume, v)  # sorted by position, rescaled to HU
    np.testing.assert_allclose(image.direction_matrix(), d, atol=1e-6)
    np.testing.assert_allclose(image.origin, ORIGIN, atol=1e-5)
    np.testing.assert_allclose(image.spacing, SPACING, rtol=1e-5)
    # Rendered as the same volume and geometry stored in a file (MetaImage, by ITK).
    ref = sitk.GetImageFromArray(v)
    ref.SetSpacing(SPACING)
    ref.SetOrigin(ORIGIN)
    ref.SetDirection(tuple(d.ravel()))
    sitk.WriteImage(ref, str(tmp_path / "ref.mha"))
    for backend in ("cpu", "gpu"):
        a = render_png(tmp_path / "ct", tmp_path, "a", "--backend", backend, "--view", "left")
        b = render_png(tmp_path / "ref.mha", tmp_path, "b", "--backend", backend, "--view", "left")
        assert a.max() > 50 and np.abs(a - b).max() <= 1, backend


def test_dicom_series_selection_and_gaps(tmp_path):
    v = phantom()
    write_dicom_series(tmp_path / "two", v, SPACING, ORIGIN, np.eye(3), UID)
    write_dicom_series(tmp_path / "two", v[::-1] // 2, SPACING, ORIGIN, np.eye(3), UID + "9")
    with pytest.raises(sio.VolumeError, match=r"holds 2 DICOM series: .*42 \(14 files\).*--series"):
        sio.read_image(tmp_path / "two")
    np.testing.assert_array_equal(sio.read_image(tmp_path / "two", series=UID).volume, v)
    assert sio.read_image(tmp_path / "two", series=UID + "9").series == UID + "9"
    assert_bad_input(run_cli("render", tmp_path / "two", "-o", tmp_path / "x.png", "--backend",
                             "cpu"), "holds 2 DICOM series", "--series UID")
    with pytest.raises(sio.VolumeError, match="--series '1.2.3' is none of the 2"):
        sio.read_image(tmp_path / "two", series="1.2.3")
    # A missing slice: not evenly spaced, refused with the gaps named.
    write_dicom_series(tmp_path / "gap", v, SPACING, ORIGIN, np.eye(3), UID, skip=(5,))
    with pytest.raises(sio.VolumeError, match=r"13 slices are not evenly spaced.*gaps from 1.3 to "
                                              r"2.6 mm.*limit of 1%"):
        sio.read_image(tmp_path / "gap")


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_fusion_of_a_reoriented_file_is_the_same_world_image(tmp_path, backend):
    """The ambient field belongs to the anatomy: the light rig is generated in the world and
    taken into the dataset frame by the direction matrix (worldToDataset, LightRig.h), and
    the field grid's in-plane spacing is that of the axes nearest world x and y. A flipped
    or a permuted file then samples the same world grid of values at the same world
    lights, so fusion renders equal the axial file's as DVR renders do (within 1/255).
    With the rig fixed to the index axes they differed by up to 35/255 (permuted, 64
    lights, this phantom; 1/255 flipped)."""
    v = phantom()
    write_nrrd(tmp_path / "id.nrrd", v, SPACING, ORIGIN, np.eye(3))
    extra = ["--mode", "fusion", "--lights", "64", "--backend", backend]
    if backend == "gpu":
        extra += ["--view", "anterior", "--azimuth", "20"]
    base = render_png(tmp_path / "id.nrrd", tmp_path, "a", *extra)
    for name, direction in (("flip", FLIP_X), ("perm", PERMUTED)):
        f, s, o = reoriented(v, SPACING, ORIGIN, direction)
        write_nrrd(tmp_path / f"{name}.nrrd", f, s, o, direction)
        diff = np.abs(render_png(tmp_path / f"{name}.nrrd", tmp_path, name, *extra) - base)
        print(f"fusion, {backend}, 64 lights, {name}: max {diff.max()}/255, mean {diff.mean():.3f}/255")
        assert base.max() > 50 and diff.max() <= 1, (name, diff.max(), diff.mean())


# ---- an oblique file: the same anatomy sampled on a turned grid --------------------------------

FINE_SPACING = (0.5, 0.5, 0.5)
FINE_SHAPE = (36, 36, 36)  # [z, y, x]


def anatomy(world):
    """HU at world points (N, 3): a smooth bone ball and an off-centre bone block, edges
    two to three voxels wide so that a grid turned by OBLIQUE samples it to within 1/255."""
    c = fine_centre()
    r = np.linalg.norm(world - (c + [-1.5, 0.0, 0.0]), axis=1)
    ball = 0.5 * (1 - np.tanh((r - 4.0) / 1.0))
    q = (world - (c + [4.5, -3.5, -4.5])) / [2.0, 1.6, 1.8]
    block = np.prod(0.5 * (1 - np.tanh((np.abs(q) - 1.0) / 0.5)), axis=1)
    return -1000.0 + 2200.0 * np.maximum(ball, block)


def fine_centre():
    return np.asarray(ORIGIN) + 0.5 * (np.asarray(FINE_SHAPE[::-1]) - 1) * FINE_SPACING


def sampled_image(direction):
    """The anatomy sampled on a FINE_SHAPE grid centred on it, its axes along `direction`."""
    d = np.asarray(direction, dtype=np.float64)
    n = np.asarray(FINE_SHAPE[::-1])
    origin = fine_centre() - d @ (0.5 * (n - 1) * np.asarray(FINE_SPACING))
    k, j, i = np.meshgrid(*[np.arange(m) for m in FINE_SHAPE], indexing="ij")
    index = np.stack([i.ravel(), j.ravel(), k.ravel()], 1) * FINE_SPACING
    values = anatomy(origin + index @ d.T).reshape(FINE_SHAPE).astype(np.float32)
    return sio.VolumeImage(volume=values, spacing=FINE_SPACING, origin=tuple(origin),
                           direction=tuple(d.ravel()))


SOFT_OPACITY = [(-1000, 0.0), (-200, 0.0), (600, 0.35), (1200, 0.6)]
SOFT_COLOR = [(-1000, 1.0, 1.0, 1.0), (1200, 1.0, 0.95, 0.9)]


def world_camera(size):
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the renderer's factory)
    from vtkmodules.vtkRenderingCore import vtkRenderer

    from shadowless import scene

    bounds = sampled_image(np.eye(3)).world_bounds()
    return scene.frame_camera(vtkRenderer(), bounds, 20.0, 10.0, 30.0, view="anterior"), bounds


def core_render(image, mode, size, direction):
    """core.render of `image` through the world camera; `direction` is what the core is
    told (the image's, or None: the rig fixed to the index axes, as before)."""
    from shadowless import scene

    cam, _ = world_camera(size)
    kw = dict(spacing=image.spacing, origin=image.origin, direction=direction, opacity=SOFT_OPACITY,
              color=SOFT_COLOR, scalar_range=(-1000.0, 1200.0))
    field = core.compute_field(image.volume, lights=8, **kw) if mode == "fusion" else None
    rgba, _ = core.render(image.volume, field=field, width=size[0], height=size[1], mode=mode,
                          camera=dict(world_to_ndc=scene.world_to_ndc(cam, *size, image.data_to_world())),
                          **kw)
    return np.rint(np.clip(rgba[..., :3], 0, 1) * 255).astype(int)


def test_fusion_of_an_oblique_file_is_the_identity_file_turned():
    """The same anatomy sampled on an axial grid and on one turned by OBLIQUE (a rotation of
    30 and 20 degrees) renders the same from one world camera. DVR differs by trilinear
    sampling alone (max 1/255); fusion adds the field grid's own sampling of the turned
    box (max 9/255, mean 0.13/255 measured with the entry-exit-mean rule, whose segment
    through a cell depends on the cell's orientation to the light; 6 and 0.06 with
    slab-entry): the tolerance, max 10 and mean 0.15, sits above both. With 8 lights the
    rig's orientation shows: fixed to the index axes (the rule before, direction not
    given) the field differs by a turn of the rig, max 24/255 and mean 0.32/255, more
    than twice the world rig's mean."""
    size = (80, 72)
    axial, oblique = sampled_image(np.eye(3)), sampled_image(OBLIQUE)
    dvr = np.abs(core_render(axial, "dvr", size, axial.direction) -
                 core_render(oblique, "dvr", size, oblique.direction))
    base = core_render(axial, "fusion", size, axial.direction)
    world = np.abs(core_render(oblique, "fusion", size, oblique.direction) - base)
    index = np.abs(core_render(oblique, "fusion", size, None) - base)
    print(f"oblique vs axial, 8 lights: dvr max {dvr.max()} mean {dvr.mean():.3f}; fusion, rig in the "
          f"world: max {world.max()} mean {world.mean():.3f}; rig on the index axes: max {index.max()} "
          f"mean {index.mean():.3f} (/255)")
    assert base.max() > 150 and dvr.max() <= 1
    assert world.max() <= 10 and world.mean() < 0.15, (world.max(), world.mean())
    assert index.mean() > 2.0 * world.mean(), "the test sees the rig's orientation"


def test_mapper_fusion_of_an_oblique_image_is_the_identity_image_turned():
    """Through vtkAmbientFieldVolumeMapper: the image's DirectionMatrix reaches the rig (the
    mapper's field key holds it), so the turned image renders as the axial one from the
    same world camera, within the tolerance above, and as the core renders it."""
    import shadowless
    from shadowless import scene
    from vtkmodules.vtkRenderingCore import vtkVolume

    size = (80, 72)

    def mapper_render(image):
        window, renderer = scene.offscreen_window(*size)
        m = shadowless.vtkAmbientFieldVolumeMapper()
        m.SetInputData(scene.image_data(image.volume, image.spacing, image.origin, direction=image.direction))
        m.SetNumberOfLights(8)
        m.SetSampleDistance(core.resolve_sample_distance(list(image.volume.shape[::-1]), image.spacing, 0.0,
                                                         direction=image.direction))
        vol = vtkVolume()
        vol.SetMapper(m)
        vol.SetProperty(scene.volume_property(SOFT_OPACITY, SOFT_COLOR))
        renderer.AddVolume(vol)
        cam, bounds = world_camera(size)
        renderer.SetActiveCamera(cam)
        renderer.ResetCameraClippingRange(bounds)
        window.Render()
        rgba = scene.read_rgba(window)
        assert m.GetLastErrorText() == "", m.GetLastErrorText()
        window.Finalize()
        return np.rint(np.clip(rgba[..., :3], 0, 1) * 255).astype(int)

    axial, oblique = sampled_image(np.eye(3)), sampled_image(OBLIQUE)
    a, b = mapper_render(axial), mapper_render(oblique)
    diff = np.abs(a - b)
    cpu = np.abs(b - core_render(oblique, "fusion", size, oblique.direction))
    print(f"mapper, oblique vs axial, 8 lights: max {diff.max()} mean {diff.mean():.3f}; "
          f"mapper vs core on the oblique image: max {cpu.max()} mean {cpu.mean():.3f} (/255)")
    assert a.max() > 150 and diff.max() <= 10 and diff.mean() < 0.15, (diff.max(), diff.mean())
    assert cpu.max() <= 3 and cpu.mean() < 0.2, (cpu.max(), cpu.mean())


def test_reference_gather_directions_follow_the_world():
    """The reference renderer's Fibonacci gather directions are fixed to the world as the
    field's lights are: the permuted file's reference image equals the axial one's (max
    0/255 measured, 16 directions); told no direction (the set on the index axes) it
    differs (max 12/255, mean 0.2/255)."""
    from shadowless import scene

    size = (40, 36)
    axial = sampled_image(np.eye(3))
    f, s, o = reoriented(axial.volume, axial.spacing, axial.origin, PERMUTED)
    permuted = sio.VolumeImage(volume=f, spacing=s, origin=o,
                               direction=tuple(np.asarray(PERMUTED, dtype=float).ravel()))
    cam, _ = world_camera(size)

    def reference(image, direction):
        kw = dict(spacing=image.spacing, origin=image.origin, direction=direction, opacity=SOFT_OPACITY,
                  color=SOFT_COLOR, scalar_range=(-1000.0, 1200.0))
        rgba, _ = core.render_reference(
            image.volume, width=size[0], height=size[1], directions=16,
            camera=dict(world_to_ndc=scene.world_to_ndc(cam, *size, image.data_to_world())), **kw)
        return np.rint(np.clip(rgba[..., :3], 0, 1) * 255).astype(int)

    base = reference(axial, axial.direction)
    world = np.abs(reference(permuted, permuted.direction) - base)
    index = np.abs(reference(permuted, None) - base)
    print(f"reference, permuted vs axial: world max {world.max()}, index axes max {index.max()} "
          f"mean {index.mean():.3f} (/255)")
    assert base.max() > 150 and world.max() <= 1
    assert index.max() > 4, "the test sees the gather set's orientation"


def test_a_field_of_another_direction_is_refused():
    image = sampled_image(OBLIQUE)
    kw = dict(spacing=image.spacing, origin=image.origin, opacity=SOFT_OPACITY, scalar_range=(-1000.0, 1200.0))
    field = core.compute_field(image.volume, lights=4, direction=image.direction, **kw)
    assert field.parameters["direction"] == pytest.approx(image.direction)
    with pytest.raises(ValueError, match="render: field was computed for another direction matrix"):
        core.render(image.volume, field=field, width=8, height=8, **kw)
    with pytest.raises(ValueError, match="direction matrix has determinant 0"):
        core.compute_field(image.volume, direction=[1, 0, 0, 1, 0, 0, 0, 0, 1], **kw)


def test_field_of_an_oriented_volume_is_placed_in_its_world(tmp_path):
    """`shadowless field` writes the field with the volume's direction (ParaView overlays
    the two); `render --field` takes it back into the dataset frame: the same image."""
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader

    v = phantom()
    f, s, o = reoriented(v, SPACING, ORIGIN, PERMUTED)
    path = write_nrrd(tmp_path / "perm.nrrd", f, s, o, PERMUTED)
    field = tmp_path / "field.vti"
    r = run_cli("field", path, "-o", field, "--lights", "8", "--no-progress")
    assert r.returncode == 0, r.stderr
    reader = vtkXMLImageDataReader()
    reader.SetFileName(str(field))
    reader.Update()
    m = reader.GetOutput().GetDirectionMatrix()
    np.testing.assert_array_equal([[m.GetElement(i, j) for j in range(3)] for i in range(3)], PERMUTED)
    fb = reader.GetOutput().GetBounds()
    vb = sio.read_image(path).world_bounds()
    pad = 0.5 * max(s) + 1e-6  # the field covers the cell box: half a voxel beyond the points
    for a in range(3):  # the field's cell centres lie inside the volume's world cell box
        assert vb[2 * a] - pad <= fb[2 * a] <= fb[2 * a + 1] <= vb[2 * a + 1] + pad
    extra = ["--mode", "fusion", "--backend", "cpu"]
    a = render_png(path, tmp_path, "a", "--lights", "8", *extra)
    b = render_png(path, tmp_path, "b", "--field", field, *extra)
    assert a.max() > 50 and np.abs(a - b).max() == 0
    other = write_nrrd(tmp_path / "id.nrrd", v, SPACING, ORIGIN, np.eye(3))
    assert_bad_input(run_cli("render", other, "-o", tmp_path / "x.png", "--field", field,
                             "--backend", "cpu"), "field.vti", "is not the volume's")


# ---- a mirrored direction: ours against VTK 9.2's vtkGPUVolumeRayCastMapper ---------------


def test_a_mirrored_direction_renders_the_anatomy_and_vtk_9_2_does_not():
    """One mirrored axis (determinant -1): the anatomical truth is the axial file rendered
    from the same world camera. Ours renders it (DVR and fusion, within 1/255);
    vtkGPUVolumeRayCastMapper (VTK 9.2) does not: it orients its proxy box's triangles by
    the determinant of the vtkVolume's matrix only (vtkOpenGLGPUVolumeRayCastMapper.cxx,
    RenderVolumeGeometry, "preservesOrientation", Kitware/VTK d309ca87d0 of 2016), while the
    box's corners go through the image's direction matrix (vtkVolumeTexture::ComputeBounds,
    TransformContinuousIndexToPhysicalPoint); a mirroring direction reverses the winding,
    back-face culling then keeps the far faces and the rays start where they should end.
    Unchanged on VTK's master as of 2026-08. A rotation by 180 degrees (determinant +1)
    is drawn right by both. If this test fails on VTK's side, VTK fixed it: update
    docs/io.md."""
    import shadowless
    from shadowless import scene
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
    from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper
    from vtkmodules.vtkRenderingCore import vtkVolume

    size = (80, 72)
    axial = sampled_image(np.eye(3))

    def stored(direction):
        f, s, o = reoriented(axial.volume, axial.spacing, axial.origin, direction)
        return sio.VolumeImage(volume=f, spacing=s, origin=o,
                               direction=tuple(np.asarray(direction, dtype=float).ravel()))

    def draw(image, ours, mode="dvr"):
        window, renderer = scene.offscreen_window(*size)
        if ours:
            m = shadowless.vtkAmbientFieldVolumeMapper()
            m.SetNumberOfLights(8)
            m.SetShadingMode(m.PLAIN_DVR if mode == "dvr" else m.FUSION)
        else:
            m = vtkGPUVolumeRayCastMapper()
            m.AutoAdjustSampleDistancesOff()
            m.SetUseJittering(False)
        m.SetSampleDistance(0.25)
        m.SetInputData(scene.image_data(image.volume, image.spacing, image.origin, direction=image.direction))
        vol = vtkVolume()
        vol.SetMapper(m)
        vol.SetProperty(scene.volume_property(SOFT_OPACITY, SOFT_COLOR))
        renderer.AddVolume(vol)
        cam, bounds = world_camera(size)
        renderer.SetActiveCamera(cam)
        renderer.ResetCameraClippingRange(bounds)
        window.Render()
        rgba = scene.read_rgba(window)
        window.Finalize()
        return np.rint(np.clip(rgba[..., :3], 0, 1) * 255).astype(int)

    truth = draw(axial, ours=False)
    assert truth.max() > 150 and np.abs(draw(axial, ours=True) - truth).max() <= 1, "ours = VTK's, axial"
    fusion_truth = draw(axial, ours=True, mode="fusion")
    for name, direction, det in (("mirrored x", FLIP_X, -1), ("mirrored z", np.diag([1.0, 1.0, -1.0]), -1),
                                 ("turned 180 about z", np.diag([-1.0, -1.0, 1.0]), 1)):
        image = stored(direction)
        ours = np.abs(draw(image, ours=True) - truth)
        fusion = np.abs(draw(image, ours=True, mode="fusion") - fusion_truth)
        vtk = np.abs(draw(image, ours=False) - truth)
        print(f"{name} (det {det:+d}) against the axial truth: ours dvr max {ours.max()}, fusion max "
              f"{fusion.max()}; VTK 9.2 dvr mean {vtk.mean():.2f} max {vtk.max()} (/255)")
        assert ours.max() <= 1 and fusion.max() <= 1, (name, ours.max(), fusion.max())
        if det > 0:
            assert vtk.max() <= 1, (name, "VTK draws a rotation right")
        else:
            assert vtk.mean() > 5.0, (name, "VTK 9.2 draws a mirrored direction wrong; fixed? see the docstring")


def test_a_whole_volume_of_another_direction_is_refused():
    """A piece's field is its whole volume's (SetWholeVolume), its lights fixed to the world
    by the direction matrix: a whole volume of another direction is an error, not a field
    lit from elsewhere."""
    import shadowless
    from shadowless import scene
    from vtkmodules.vtkRenderingCore import vtkVolume

    image = sampled_image(OBLIQUE)
    m = shadowless.vtkAmbientFieldVolumeMapper()
    m.SetNumberOfLights(4)
    m.SetInputData(scene.image_data(image.volume, image.spacing, image.origin, direction=image.direction))
    m.SetWholeVolume(scene.image_data(image.volume, image.spacing, image.origin))
    vol = vtkVolume()
    vol.SetMapper(m)
    vol.SetProperty(scene.volume_property(SOFT_OPACITY, SOFT_COLOR))
    assert not m.UpdateField(vol)
    assert "the whole volume's direction matrix is not the input's" in m.GetLastErrorText()
    m.SetWholeVolume(scene.image_data(image.volume, image.spacing, image.origin, direction=image.direction))
    assert m.UpdateField(vol), m.GetLastErrorText()
