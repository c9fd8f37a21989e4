"""Bad input through shadowless.core, shadowless.io and the command line: every class of
docs/reliability.md ("Bad input") gets one line naming the input, the value and the limit
(ValueError / VolumeError / FileNotFoundError in Python; `shadowless: error: ...` and exit
status 2 from the CLI, never a traceback). Also: transfer-function nodes sharing one x
mean the same on the CPU path and in the VTK mapper (vtkPiecewiseFunction::AddPoint)."""

import gzip
import math

import numpy as np
import pytest

from conftest import assert_bad_input, ball, run_cli

from shadowless import core  # noqa: E402  (a missing build must fail, not skip)
from shadowless import io as sio  # noqa: E402

from vtkmodules.util.numpy_support import numpy_to_vtk  # noqa: E402
from vtkmodules.vtkCommonCore import vtkBitArray  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter  # noqa: E402

LIMITS = core.volume_limits()
SPECS = {s["name"]: s for s in core.parameter_specs()}
OPACITY = [(0.0, 0.0), (40.0, 0.0), (60.0, 0.6), (100.0, 0.6)]
FAST = dict(lights=4, field_scale=1)


def _g(v):
    """A number as the core's messages print it (10 significant digits, rangeMessage)."""
    return f"{v:.10g}"


def _vti(path, volume=None, spacing=(1.0, 1.0, 1.0), direction=None, scalars=None):
    volume = ball(12, inside=100.0) if volume is None else volume
    img = vtkImageData()
    nz, ny, nx = volume.shape[:3]
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*spacing)
    if direction is not None:
        img.SetDirectionMatrix(*np.ravel(direction))
    if scalars is None:
        components = volume.shape[3] if volume.ndim == 4 else 1
        scalars = numpy_to_vtk(np.ascontiguousarray(volume).reshape(-1, components), deep=True)
        scalars.SetName("scalars")
    img.GetPointData().SetScalars(scalars)
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(img)
    assert w.Write() == 1
    return path


def _nrrd(path, volume, sizes=None, spacings=None, extra="", data=None, encoding="raw"):
    nz, ny, nx = volume.shape
    fields = [
        "type: float", f"dimension: {len(sizes.split()) if sizes else 3}",
        f"sizes: {sizes or f'{nx} {ny} {nz}'}", f"encoding: {encoding}", "endian: little",
    ]
    if spacings is not None:
        fields.append(f"spacings: {spacings}")
    header = "NRRD0004\n" + "\n".join(fields) + "\n" + extra + "\n"
    payload = volume.astype("<f4").tobytes() if data is None else data
    if encoding == "gzip":
        payload = gzip.compress(payload)
    path.write_bytes(header.encode() + payload)
    return path


def _mha(path, volume, extra=""):
    nz, ny, nx = volume.shape
    header = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
              f"CompressedData = False\n{extra}ElementSpacing = 1 1 1\nDimSize = {nx} {ny} {nz}\n"
              "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n")
    path.write_bytes(header.encode() + volume.astype("<f4").tobytes())
    return path


def _cli_render(path, tmp_path, *extra):
    return run_cli("render", path, "-o", tmp_path / "out.png", "--backend", "cpu", "--no-progress",
                   "--lights", "4", *extra)


def _io_error(path, *needles, error=sio.VolumeError):
    with pytest.raises(error) as e:
        sio.read_volume(path)
    message = str(e.value)
    assert "\n" not in message
    for n in needles:
        assert str(n) in message, (n, message)
    return message


# ---- the Python API: keyword-only arguments and their defaults --------------------------


@pytest.mark.parametrize("fn", [core.compute_field, core.render])
def test_only_the_volume_is_positional(fn):
    v = ball(8, inside=100.0)
    with pytest.raises(TypeError, match="incompatible function arguments"):
        fn(v, (1.0, 1.0, 1.0))
    assert ", *, spacing" in fn.__doc__.splitlines()[0]


# ---- the Python API: volumes ------------------------------------------------------------


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, 1e-12, 1e12])
def test_spacing_outside_the_limits(axis, value):
    spacing = [1.0, 1.0, 1.0]
    spacing[axis] = value
    for fn, kw in ((core.compute_field, FAST), (core.render, dict(mode="dvr", width=4, height=4))):
        with pytest.raises(ValueError) as e:
            fn(ball(8, inside=100.0), spacing=spacing, opacity=OPACITY, **kw)
        message = str(e.value)
        assert message.startswith(fn.__name__ + ": spacing " + "xyz"[axis] + " is ")
        assert f" is {_g(value)}; it must be in " in message
        assert f"[{_g(LIMITS['spacing_min'])}, {_g(LIMITS['spacing_max'])}]" in message


def test_spacing_ratio_limit():
    ratio = LIMITS["spacing_ratio_max"]
    v = ball(8, inside=100.0)
    core.compute_field(v, spacing=(1.0, 1.0, 1.0 / ratio), opacity=OPACITY, **FAST)  # at the limit
    core.compute_field(v, spacing=(LIMITS["spacing_min"],) * 3, opacity=OPACITY, **FAST)
    with pytest.raises(ValueError) as e:
        core.compute_field(v, spacing=(1.0, 1.0, 0.5 / ratio), opacity=OPACITY, **FAST)
    message = str(e.value)
    assert f"is {_g(2 * ratio)} times wider along x than along z" in message
    assert f"the limit is {_g(ratio)}" in message
    with pytest.raises(ValueError, match="check_spacing: spacing must be 3 numbers"):
        core.check_spacing((1, 1))
    core.check_spacing((0.5, 0.5, 2.0))


def test_multi_component_volume_names_the_count():
    with pytest.raises(ValueError, match=r"shape \(8, 8, 8, 3\)\), i.e. 3 components per point"):
        core.compute_field(np.zeros((8, 8, 8, 3), np.float32), opacity=OPACITY)


def test_origin_must_be_finite():
    with pytest.raises(ValueError, match=r"origin must be 3 finite numbers, got \(0, nan, 0\)"):
        core.compute_field(ball(8), origin=(0, math.nan, 0), opacity=OPACITY)


# ---- the Python API: transfer functions and options -------------------------------------


@pytest.mark.parametrize("text, needle", [
    ("0.5", "item \"0.5\" must be scalar:opacity"),
    ("a:0.5", "\"a\" is not a number"),
    ("0:2", "opacity point 0 (0, 2) is invalid"),
    ("nan:0.5", "the scalar must be finite"),
    ("0:0,,1:1", "item \"\" must be scalar:opacity"),
    ("", "has no points"),
])
def test_malformed_opacity_text(text, needle):
    with pytest.raises(ValueError) as e:
        core.parse_opacity(text)
    assert needle in str(e.value)
    with pytest.raises(ValueError):
        core.compute_field(ball(8), opacity=text)


def test_malformed_tf_lists():
    with pytest.raises(ValueError, match=r"opacity must be a sequence of \(x, a\) pairs.*bad item"):
        core.compute_field(ball(8), opacity=[(0, 0.5, 1)])
    with pytest.raises(ValueError, match=r"color must be a sequence of \(x, r, g, b\)"):
        core.compute_field(ball(8), opacity=OPACITY, color=[(0, "red", 0, 0)])
    with pytest.raises(ValueError, match=r"colour point 0 \(0, 1.5, 0, 0\) is invalid"):
        core.compute_field(ball(8), opacity=OPACITY, color=[(0, 1.5, 0, 0)])


def test_unsorted_nodes_are_sorted():
    v = ball(12, inside=100.0)
    a = core.compute_field(v, opacity=OPACITY, **FAST).values
    b = core.compute_field(v, opacity=OPACITY[::-1], **FAST).values
    np.testing.assert_array_equal(a, b)


def test_duplicate_x_follows_vtk_on_the_cpu_path():
    # vtkPiecewiseFunction::AddPoint: the later node at x = 50 replaces the earlier one.
    assert core.parse_opacity("0:0,50:0,50:0.9,100:0.9") == [(0.0, 0.0), (50.0, 0.9), (100.0, 0.9)]
    v = _radial(24)
    kw = dict(mode="dvr", width=32, height=32, scalar_range=(0, 100))
    dup, _ = core.render(v, opacity=DUPLICATE, **kw)
    kept, _ = core.render(v, opacity=[(0, 0), (50, 0.9), (100, 0.9)], **kw)
    step, _ = core.render(v, opacity=[(0, 0), (49.999, 0), (50, 0.9), (100, 0.9)], **kw)
    np.testing.assert_array_equal(dup, kept)
    assert np.abs(dup - step).max() > 0.2  # keeping both nodes would draw this step


@pytest.mark.parametrize("name, arg, fn", [
    ("NumberOfLights", "lights", "compute_field"),
    ("DiscRadiusScale", "radius_scale", "compute_field"),
    ("F0", "f0", "compute_field"),
    ("Epsilon", "epsilon", "compute_field"),
    ("SpawnEpsilon", "spawn_epsilon", "compute_field"),
    ("ReflectionGenerations", "generations", "compute_field"),
    ("Dim1", "dim1", "render"),
    ("Dim2", "dim2", "render"),
    ("Exposure", "exposure", "render"),
    ("SampleDistance", "sample_distance", "render"),
    ("EarlyTerminationThreshold", "early_termination", "render"),
])
def test_option_out_of_range_message_is_the_cores(name, arg, fn):
    spec = SPECS[name]
    kind = int if spec["integer"] else float
    for value in (kind(spec["min"] - 1), kind(spec["max"] + 1), math.nan):
        if kind is int and not math.isfinite(value):
            continue
        with pytest.raises(ValueError) as expected:
            core.check_parameter(name, value, arg)
        assert str(expected.value) == (f"{arg} is {_g(value)}; it must be in [{_g(spec['min'])}, "
                                       f"{_g(spec['max'])}] ({name})")
        kw = dict(opacity=OPACITY, **{arg: value})
        if fn == "render":
            kw.update(mode="dvr", width=4, height=4)
        with pytest.raises(ValueError) as e:
            getattr(core, fn)(ball(8, inside=100.0), **kw)
        assert str(e.value) == f"{fn}: {expected.value}"
    core.check_parameter(name, spec["default"])


@pytest.mark.parametrize("kw, needle", [
    (dict(view_angle=0.0), "view_angle=0 must be in (0, 180) degrees"),
    (dict(view_angle=180.0), "view_angle=180 must be in (0, 180) degrees"),
    (dict(azimuth=math.inf), "azimuth and elevation must be finite, got inf, 0"),
    (dict(background=(0, 0, 2)), "background is 2; it must be in [0, 1]"),
    (dict(width=0), "width and height must be in [1, 16384], got 0 x 4"),
    (dict(mode="phong"), "mode='phong' is not allowed; allowed: fusion, ambient"),
    (dict(backend="vulkan"), "backend='vulkan' is not one of cpu, egl, osmesa, auto"),
    (dict(timed_frames=-1), "timed_frames=-1 must be in [0, 1000]"),
    (dict(scalar_range=(1, math.nan)), "scalar_range must be finite with min <= max"),
])
def test_render_options_out_of_range(kw, needle):
    args = dict(opacity=OPACITY, mode="dvr", width=4, height=4)
    args.update(kw)
    with pytest.raises(ValueError) as e:
        core.render(ball(8, inside=100.0), **args)
    assert needle in str(e.value)


def test_core_checks_name_the_function():
    # The core's own checks (the memory limit, the TF table) come with the function's name.
    with pytest.raises(ValueError, match=r"^compute_field: volume 16x16x16 float32 needs .* GiB "
                                         r"for its ambient field .* the memory limit is 1e-06 GiB"):
        core.compute_field(ball(16, inside=100.0), opacity=OPACITY, memory_limit_gib=1e-6)
    with pytest.raises(ValueError, match=r"^render: background is 2; it must be in \[0, 1\]$"):
        core.render(ball(8), opacity=OPACITY, mode="dvr", width=4, height=4, background=(0, 2, 0))


def test_camera_framing_checks_its_box_and_angles():
    with pytest.raises(ValueError, match=r"bounds must be 6 finite numbers .* min <= max, got \(1"):
        core.camera_framing((1, -1, 0, 1, 0, 1))
    with pytest.raises(ValueError, match=r"camera_framing: view_angle=200 must be in \(0, 180\)"):
        core.camera_framing((0, 1, 0, 1, 0, 1), view_angle=200)


# ---- shadowless.io: files -----------------------------------------------------------------


def test_missing_and_empty_files(tmp_path):
    _io_error(tmp_path / "nope.nrrd", "nope.nrrd", "does not exist", error=FileNotFoundError)
    for name in ("empty.nrrd", "empty.mha", "empty.vti", "empty.nii"):
        (tmp_path / name).write_bytes(b"")
        _io_error(tmp_path / name, name, "is empty (0 bytes)")


PNG = b"\x89PNG\r\n\x1a\n" + bytes(64)


@pytest.mark.parametrize("name, format_name", [
    ("x.nrrd", "NRRD"), ("x.mha", "MetaImage"), ("x.vti", "VTK XML image (.vti)"), ("x.nii", "NIfTI"),
])
def test_mislabelled_files_say_what_they_look_like(tmp_path, name, format_name):
    (tmp_path / name).write_bytes(PNG)
    _io_error(tmp_path / name, name, f"is not a readable {format_name} file: it looks like a PNG image")


def test_truncated_files(tmp_path):
    v = ball(12, inside=100.0)
    whole = _nrrd(tmp_path / "whole.nrrd", v).read_bytes()
    (tmp_path / "cut.nrrd").write_bytes(whole[:-1000])
    _io_error(tmp_path / "cut.nrrd", "cut.nrrd", "'sizes: 12 12 12'", "(6912 bytes)",
              "holds 5912 bytes", "truncated")
    whole = _mha(tmp_path / "whole.mha", v).read_bytes()
    (tmp_path / "cut.mha").write_bytes(whole[:-1000])
    _io_error(tmp_path / "cut.mha", "cut.mha", "'DimSize = 12 12 12'", "(6912 bytes)",
              "holds 5912 bytes", "truncated")
    detached = tmp_path / "detached.nhdr"
    detached.write_text("NRRD0004\ntype: float\ndimension: 3\nsizes: 12 12 12\nencoding: raw\n"
                        "data file: missing.raw\n\n")
    _io_error(detached, "missing.raw", "does not exist", error=FileNotFoundError)
    _nrrd(tmp_path / "cut.gz.nrrd", v, encoding="gzip")
    data = (tmp_path / "cut.gz.nrrd").read_bytes()
    (tmp_path / "cut.gz.nrrd").write_bytes(data[:len(data) // 2])
    _io_error(tmp_path / "cut.gz.nrrd", "cut.gz.nrrd", "gzip")


def test_malformed_nrrd_headers(tmp_path):
    v = ball(12, inside=100.0)
    (tmp_path / "a.nrrd").write_text("NRRD0004\ntype: float\ndimension: 3\nsizes: 12 12\n\n")
    _io_error(tmp_path / "a.nrrd", "a.nrrd", "'sizes: 12 12' must give 3 sizes")
    _io_error(_nrrd(tmp_path / "b.nrrd", v, extra="space directions: (1,0,0) (0,x,0) (0,0,1)\n"),
              "'(0,x,0)' is not a vector")
    (tmp_path / "c.nrrd").write_text("NRRD0004\ntype: float\nsizes: 2 2 2\n\n")
    _io_error(tmp_path / "c.nrrd", "c.nrrd", "no 'dimension' field")


def test_nrrd_spacing_zero_names_the_axis_not_components(tmp_path):
    # vtkNrrdReader takes an axis 0 of spacing 0 for 12 components; the message names it.
    v = ball(12, inside=100.0)
    _io_error(_nrrd(tmp_path / "x0.nrrd", v, spacings="0 1 1"), "x0.nrrd", "spacing x is 0",
              f"[{_g(LIMITS['spacing_min'])}, {_g(LIMITS['spacing_max'])}]")
    _io_error(_nrrd(tmp_path / "y0.nrrd", v, spacings="1 0 1"), "spacing y is 0")
    _io_error(_nrrd(tmp_path / "zn.nrrd", v, spacings="1 1 -2"), "spacing z is -2")
    _io_error(_nrrd(tmp_path / "tiny.nrrd", v, spacings="1 1 1e-12"), "spacing z is 1e-12")
    _io_error(_nrrd(tmp_path / "huge.nrrd", v, spacings="1e12 1 1"), "spacing x is 1e+12")
    _io_error(_nrrd(tmp_path / "nan.nrrd", v, spacings="1 nan 1"), "spacing y is nan")
    _io_error(_nrrd(tmp_path / "ratio.nrrd", v, spacings="1 1 1e-4"),
              "10000 times wider along x than along z",
              f"the limit is {_g(LIMITS['spacing_ratio_max'])}")
    _io_error(_nrrd(tmp_path / "none.nrrd", v,
                    extra="space directions: (1,0,0) none (0,0,1)\n"), "spacing y is 0")


@pytest.mark.parametrize("space, flip_y", [("left-posterior-superior", 1), ("left-anterior-superior", -1)])
@pytest.mark.parametrize("encoding", ["raw", "gzip"])
def test_narrow_nrrd_is_read_on_its_own_axes(tmp_path, space, flip_y, encoding):
    # vtkNrrdReader took a first axis of 9 points or fewer for components; ITK reads it as
    # the x axis, exactly as a wider file of the same space, and keeps the space: an
    # anterior y axis is LPS's -y.
    for nx in (8, 10):
        v = np.arange(6 * 7 * nx, dtype=np.float32).reshape(6, 7, nx)
        path = _nrrd(tmp_path / f"n{nx}.nrrd", v, encoding=encoding,
                     extra=f"space: {space}\nspace directions: (0.5,0,0) (0,2,0) (0,0,3)\n")
        got = sio.read_image(path)
        np.testing.assert_array_equal(got.volume, v)
        assert got.spacing == (0.5, 2.0, 3.0)
        np.testing.assert_array_equal(got.direction_matrix(), np.diag([1.0, flip_y, 1.0]))


def test_all_nan_nrrd_names_the_real_problem(tmp_path):
    # An 8^3 all-NaN file: vtkNrrdReader made 8 components of it; the problem is the values.
    path = _nrrd(tmp_path / "nan.nrrd", np.full((8, 8, 8), np.nan, np.float32))
    message = _io_error(path, "nan.nrrd", "none of its 512 float32 scalars is finite")
    assert "components" not in message
    v = np.full((8, 8, 8), np.nan, np.float32)
    v[3, 3, 3] = 1.0
    got, _, _ = sio.read_volume(_nrrd(tmp_path / "one.nrrd", v))
    assert np.isfinite(got).sum() == 1


def test_components(tmp_path):
    _io_error(_vti(tmp_path / "rgb.vti", np.zeros((6, 6, 6, 3), np.float32)), "rgb.vti",
              "have 3 components per point", "only single-component")
    v = np.zeros((3, 6, 6, 6), np.float32)
    _io_error(_nrrd(tmp_path / "vec.nrrd", v.reshape(18, 6, 6), sizes="3 6 6 6",
                    extra="kinds: RGB-color domain domain domain\n"),
              "NRRD axis 0 (kind 'RGB-color') holds 3 components per point")
    _io_error(_nrrd(tmp_path / "4d.nrrd", v.reshape(18, 6, 6), sizes="6 6 6 3"),
              "'sizes: 6 6 6 3' has 4 spatial axes", "at most 3")
    got, _, _ = sio.read_volume(_nrrd(tmp_path / "one.nrrd", v[0], sizes="1 6 6 6",
                                      extra="kinds: scalar domain domain domain\n"))
    assert got.shape == (6, 6, 6)


def test_no_scalars_and_unsupported_types(tmp_path):
    img = vtkImageData()
    img.SetDimensions(4, 4, 4)
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(tmp_path / "none.vti"))
    w.SetInputData(img)
    w.Write()
    _io_error(tmp_path / "none.vti", "none.vti", "has no point scalars")
    bits = vtkBitArray()
    bits.SetName("mask")
    bits.SetNumberOfTuples(64)
    _io_error(_vti(tmp_path / "bits.vti", np.zeros((4, 4, 4)), scalars=bits), "bits.vti",
              "scalars 'mask' are of VTK type bit, which is not supported")
    got, _, _ = sio.read_volume(_vti(tmp_path / "i8.vti", np.ones((4, 4, 4), np.int8)))
    assert got.dtype == np.int16  # widened losslessly to a type the core takes


def test_empty_and_inverted_extents(tmp_path):
    text = _vti(tmp_path / "ok.vti").read_text(encoding="latin-1")
    inverted = text.replace('Extent="0 11 0 11 0 11"', 'Extent="0 11 11 0 0 11"')
    assert inverted != text
    (tmp_path / "inverted.vti").write_text(inverted, encoding="latin-1")
    _io_error(tmp_path / "inverted.vti", "inverted.vti", "empty extent (0, 11, 11, 0, 0, 11)")
    with pytest.raises(ValueError, match=r"volume is empty \(shape \(0, 4, 4\)\)"):
        core.compute_field(np.zeros((0, 4, 4), np.float32), opacity=OPACITY)


ROTATION = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
REFLECTION = [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]
SHEAR = [[1, 0.2, 0], [0, 1, 0], [0, 0, 1]]


def test_direction_matrices(tmp_path):
    # A rotation, or a rotation and a reflection, is kept (read_image) and refused by
    # read_volume, whose triple cannot carry it; a shear or a scale is refused by both.
    for name, matrix in (("rot", ROTATION), ("mirror", REFLECTION)):
        got = sio.read_image(_vti(tmp_path / f"{name}.vti", direction=matrix))
        np.testing.assert_array_equal(got.direction_matrix(), matrix)
        _io_error(tmp_path / f"{name}.vti", f"{name}.vti", "is not the identity", "read_image")
    _io_error(_vti(tmp_path / "shear.vti", direction=SHEAR), "shear.vti",
              "(1, 0.2, 0, 0, 1, 0, 0, 0, 1) is not a rotation: max |D^T D - I| is 0.2",
              f"the limit {sio.DIRECTION_TOLERANCE:g}")
    v = ball(12, inside=100.0)
    mirror = sio.read_image(_mha(tmp_path / "mirror.mha", v, "TransformMatrix = 1 0 0 0 -1 0 0 0 1\n"))
    np.testing.assert_array_equal(mirror.direction_matrix(), np.diag([1.0, -1.0, 1.0]))
    _io_error(_mha(tmp_path / "shear.mha", v, "TransformMatrix = 1 0 0 0.5 1 0 0 0 1\n"),
              "shear.mha", "its TransformMatrix (1, 0, 0, 0.5, 1, 0, 0, 0, 1) is not a rotation")
    mirror = sio.read_image(_nrrd(tmp_path / "mirror.nrrd", v,
                                  extra="space: left-posterior-superior\n"
                                        "space directions: (-0.5,0,0) (0,0.5,0) (0,0,2)\n"))
    np.testing.assert_array_equal(mirror.direction_matrix(), np.diag([-1.0, 1.0, 1.0]))
    assert mirror.spacing == (0.5, 0.5, 2.0)
    _io_error(_nrrd(tmp_path / "shear.nrrd", v,
                    extra="space directions: (1,0,0) (0.5,1,0) (0,0,1)\n"), "is not a rotation")


# ---- the command line: one run per class ----------------------------------------------------


def test_cli_bad_files(tmp_path):
    v = ball(12, inside=100.0)
    assert_bad_input(_cli_render(tmp_path / "missing.nrrd", tmp_path), "missing.nrrd", "does not exist")
    (tmp_path / "empty.nrrd").write_bytes(b"")
    assert_bad_input(_cli_render(tmp_path / "empty.nrrd", tmp_path), "empty.nrrd", "is empty (0 bytes)")
    (tmp_path / "png.nrrd").write_bytes(PNG)
    assert_bad_input(_cli_render(tmp_path / "png.nrrd", tmp_path), "png.nrrd", "looks like a PNG image")
    whole = _nrrd(tmp_path / "whole.nrrd", v).read_bytes()
    (tmp_path / "cut.nrrd").write_bytes(whole[:-1000])
    assert_bad_input(_cli_render(tmp_path / "cut.nrrd", tmp_path), "cut.nrrd", "(6912 bytes)", "truncated")
    assert_bad_input(_cli_render(_nrrd(tmp_path / "sp0.nrrd", v, spacings="0 1 1"), tmp_path),
             "sp0.nrrd", "spacing x is 0", _g(LIMITS["spacing_min"]))
    assert_bad_input(_cli_render(_nrrd(tmp_path / "nan.nrrd", np.full((8, 8, 8), np.nan, np.float32)),
                         tmp_path), "nan.nrrd", "none of its 512 float32 scalars is finite")
    assert_bad_input(_cli_render(_vti(tmp_path / "rgb.vti", np.zeros((6, 6, 6, 3), np.float32)), tmp_path),
             "rgb.vti", "3 components per point")
    assert_bad_input(_cli_render(_vti(tmp_path / "thin.vti", spacing=(1, 1, 1e-12)), tmp_path),
             "thin.vti", "spacing z is 1e-12", _g(LIMITS["spacing_min"]))
    assert_bad_input(_cli_render(_vti(tmp_path / "shear.vti", direction=SHEAR), tmp_path),
             "shear.vti", "is not a rotation", f"the limit {sio.DIRECTION_TOLERANCE:g}")
    bits = vtkBitArray()
    bits.SetNumberOfTuples(64)
    assert_bad_input(_cli_render(_vti(tmp_path / "bits.vti", np.zeros((4, 4, 4)), scalars=bits), tmp_path),
             "bits.vti", "VTK type bit")


def test_cli_bad_options(tmp_path):
    path = _vti(tmp_path / "v.vti")
    lights = SPECS["NumberOfLights"]
    assert_bad_input(_cli_render(path, tmp_path, "--lights", "5000"), "argument --lights",
             f"is 5000; it must be in [{_g(lights['min'])}, {_g(lights['max'])}]")
    assert_bad_input(_cli_render(path, tmp_path, "--dim1", "nan"), "--dim1", "is nan; it must be in")
    assert_bad_input(_cli_render(path, tmp_path, "--opacity", "0:2"), "--opacity", "(0, 2) is invalid",
             "in [0, 1]")
    assert_bad_input(_cli_render(path, tmp_path, "--opacity", "0.5"), "--opacity",
             "item \"0.5\" must be scalar:opacity")
    assert_bad_input(_cli_render(path, tmp_path, "--background", "0,0,2"), "--background",
             "each of R,G,B must be in [0, 1]")
    assert_bad_input(_cli_render(path, tmp_path, "--view-angle", "0"), "view_angle=0", "(0, 180)")
    assert_bad_input(run_cli("render", path, "-o", tmp_path / "g.png", "--backend", "gpu",
                     "--view-angle", "190"), "view_angle=190", "(0, 180)")


# ---- nodes sharing one x: the CPU path and the VTK mapper agree ---------------------------

DUPLICATE = [(0, 0), (50, 0), (50, 0.9), (100, 0.9)]  # VTK keeps (50, 0.9): a ramp, no step


def _radial(n):
    """Values falling from 100 at the centre to 0 at the rim: every opacity node matters."""
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float64)
    c = (n - 1) / 2.0
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) / c
    return np.clip(100.0 * (1.0 - r), 0.0, 100.0).astype(np.float32)


def test_duplicate_x_same_image_in_the_mapper_and_on_the_cpu():
    from shadowless import scene

    try:
        scene.require_display()
    except scene.NoDisplayError as e:
        pytest.fail(f"this test renders through the VTK mapper (OpenGL): {e}", pytrace=False)
    import shadowless
    from vtkmodules.vtkRenderingCore import vtkVolume

    v = _radial(24)
    color = [(0, 1, 1, 1), (100, 1, 0.9, 0.8)]
    window, renderer = scene.offscreen_window(40, 40)
    mapper = shadowless.vtkAmbientFieldVolumeMapper()
    mapper.SetInputData(scene.image_data(v))
    mapper.SetShadingMode(mapper.PLAIN_DVR)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(scene.volume_property(DUPLICATE, color))  # VTK's own AddPoint rule
    renderer.AddVolume(volume)
    camera = scene.frame_camera(renderer, volume.GetBounds(), 30, 20)
    window.Render()
    gpu = scene.read_rgba(window)[..., :3] * 255.0
    cpu, _ = core.render(v, opacity=DUPLICATE, color=color, mode="dvr", width=40, height=40,
                         camera=scene.camera_dict(camera), scalar_range=tuple(core.finite_range(v)))
    cpu = np.rint(np.clip(cpu[..., :3], 0, 1) * 255.0)
    diff = np.abs(gpu - cpu)
    assert diff.max() <= 2 and diff.mean() < 0.5, (diff.max(), diff.mean())
    assert gpu.max() > 50
    window.Finalize()


def test_duplicate_x_same_image_from_the_cli_backends(tmp_path):
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy

    path = _vti(tmp_path / "radial.vti", _radial(24))
    images = {}
    for backend in ("cpu", "gpu"):
        png = tmp_path / f"{backend}.png"
        r = run_cli("render", path, "-o", png, "--backend", backend, "--no-progress",
                    "--mode", "dvr", "--opacity", "0:0,50:0,50:0.9,100:0.9", "--size", "32x32")
        assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
        reader = vtkPNGReader()
        reader.SetFileName(str(png))
        reader.Update()
        images[backend] = vtk_to_numpy(reader.GetOutput().GetPointData().GetScalars()).astype(int)
    diff = np.abs(images["gpu"] - images["cpu"])
    assert diff.max() <= 2 and diff.mean() < 0.5, (diff.max(), diff.mean())
    assert images["cpu"].max() > 50
