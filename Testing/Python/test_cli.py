"""The shadowless command line (python -m shadowless.cli), run as a subprocess, and the
Python examples that render through the VTK mapper (Examples/Python).

`render --backend gpu` (the default) needs OpenGL for VTK: without a DISPLAY it renders
through EGL (vtkHeadlessEGLRenderWindow), with one on X; scripts/test.sh falls back to Xvfb
only where EGL is missing. Without either the gpu tests fail."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import assert_bad_input as _bad, ball, run_cli

from shadowless import core  # noqa: E402  (a missing build must fail, not skip)
vtk_np = pytest.importorskip("vtkmodules.util.numpy_support", reason="vtkmodules not importable")

from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402
from vtkmodules.vtkIOImage import vtkMetaImageWriter, vtkPNGReader  # noqa: E402
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLImageDataWriter  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "Examples" / "Python"
NO_DISPLAY = ("the gpu backend needs OpenGL: an EGL driver without DISPLAY, or an X display "
              "(xvfb-run); or use --backend cpu")
# The gpu cases fail (not skip) without OpenGL: CI renders through EGL (or Xvfb where EGL
# is missing), so a missing one is a broken set-up, never a reason to pass.
needs_display = pytest.mark.usefixtures("vtk_opengl")


def _require_vtk_opengl():
    from shadowless import scene

    try:
        scene.require_display()
    except scene.NoDisplayError as e:
        pytest.fail(f"this test renders through the gpu backend (VTK/OpenGL): {e}",
                    pytrace=False)


@pytest.fixture
def vtk_opengl():
    _require_vtk_opengl()

SPACING = (0.8, 0.8, 1.5)
ORIGIN = (-10.0, 5.0, 2.0)
# A CT-like int16 ball: air -1000 HU, bone 1200 HU (ct-bone makes it opaque).
SHAPE = (16, 28, 24)  # [z, y, x]
FAST = ["--lights", "8"]


def ct_ball():
    return ball(shape=SHAPE, radius=0.3, inside=1200, outside=-1000, dtype=np.int16)


def _image(volume):
    img = vtkImageData()
    nz, ny, nx = volume.shape
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*SPACING)
    img.SetOrigin(*ORIGIN)
    arr = vtk_np.numpy_to_vtk(np.ascontiguousarray(volume).reshape(-1), deep=True)
    arr.SetName("CT")
    img.GetPointData().SetScalars(arr)
    return img


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    vol = ct_ball()
    vti = d / "ball.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(vti))
    w.SetInputData(_image(vol))
    assert w.Write() == 1
    mha = d / "ball.mha"
    m = vtkMetaImageWriter()
    m.SetFileName(str(mha))
    m.SetCompression(False)
    m.SetInputData(_image(vol))
    m.Write()
    assert mha.is_file()
    return dict(vti=vti, mha=mha, volume=vol, dir=d)


def _read_vti(path):
    r = vtkXMLImageDataReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def _read_png(path):
    r = vtkPNGReader()
    r.SetFileName(str(path))
    r.Update()
    out = r.GetOutput()
    w, h, _ = out.GetDimensions()
    c = out.GetPointData().GetScalars().GetNumberOfComponents()
    a = vtk_np.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, c)
    return a[::-1]  # top row first


def _ok(r):
    assert r.returncode == 0, f"rc={r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert "Traceback" not in r.stderr


# ---- io ------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["vti", "mha"])
def test_read_volume(inputs, kind):
    from shadowless import io

    vol, spacing, origin = io.read_volume(inputs[kind])
    assert vol.shape == SHAPE and vol.dtype == np.int16
    np.testing.assert_array_equal(vol, inputs["volume"])
    np.testing.assert_allclose(spacing, SPACING)
    np.testing.assert_allclose(origin, ORIGIN)


def _nrrd(path, volume, big_endian=False):
    nz, ny, nx = volume.shape
    header = (
        "NRRD0004\ntype: short\ndimension: 3\n"
        f"sizes: {nx} {ny} {nz}\nspace: left-posterior-superior\n"
        f"space directions: ({SPACING[0]},0,0) (0,{SPACING[1]},0) (0,0,{SPACING[2]})\n"
        f"space origin: ({ORIGIN[0]},{ORIGIN[1]},{ORIGIN[2]})\n"
        f"encoding: raw\nendian: {'big' if big_endian else 'little'}\n\n"
    )
    data = volume.astype(">i2" if big_endian else "<i2").tobytes()
    path.write_bytes(header.encode() + data)
    return path


@pytest.mark.parametrize("big_endian", [False, True])
def test_read_nrrd(tmp_path, big_endian):
    from shadowless import io

    vol = ct_ball()
    vol2, spacing, origin = io.read_volume(_nrrd(tmp_path / "v.nrrd", vol, big_endian))
    np.testing.assert_array_equal(vol2, vol)
    np.testing.assert_allclose(spacing, SPACING)
    np.testing.assert_allclose(origin, ORIGIN)


@pytest.mark.parametrize("name", ["v.nii", "v.nii.gz"])
def test_read_nifti_applies_rescale(tmp_path, name):
    from vtkmodules.vtkIOImage import vtkNIFTIImageWriter

    from shadowless import io

    raw = (ct_ball() + 1000).astype(np.int16)  # 0 .. 2200
    w = vtkNIFTIImageWriter()
    w.SetFileName(str(tmp_path / name))
    w.SetInputData(_image(raw))
    w.SetRescaleSlope(1.0)
    w.SetRescaleIntercept(-1000.0)
    w.Write()
    image = io.read_image(tmp_path / name)
    assert image.volume.dtype == np.int16
    np.testing.assert_array_equal(image.volume, ct_ball())
    np.testing.assert_allclose(image.spacing, SPACING, rtol=1e-6)
    # vtkNIFTIImageWriter's default qform is the identity in NIfTI's RAS: LPS's x and y
    # reversed (ITK's world, shadowless.io's).
    np.testing.assert_array_equal(image.direction_matrix(), np.diag([-1.0, -1.0, 1.0]))


def test_read_volume_errors(tmp_path):
    from shadowless import io

    with pytest.raises(FileNotFoundError, match="nope.nrrd"):
        io.read_volume(tmp_path / "nope.nrrd")
    bad = tmp_path / "x.xyz"
    bad.write_text("hello")
    with pytest.raises(ValueError, match=r"x\.xyz.*\.nrrd.*\.mha.*\.vti.*\.nii"):
        io.read_volume(bad)
    junk = tmp_path / "junk.vti"
    junk.write_text("not xml")
    with pytest.raises(ValueError, match="junk.vti"):
        io.read_volume(junk)
    # multi-component scalars
    img = vtkImageData()
    img.SetDimensions(3, 3, 3)
    arr = vtk_np.numpy_to_vtk(np.zeros((27, 3), np.float32), deep=True)
    img.GetPointData().SetScalars(arr)
    multi = tmp_path / "multi.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(multi))
    w.SetInputData(img)
    w.Write()
    with pytest.raises(ValueError, match="3 components"):
        io.read_volume(multi)
    # no scalars
    empty = vtkImageData()
    empty.SetDimensions(3, 3, 3)
    nos = tmp_path / "noscalars.vti"
    w.SetFileName(str(nos))
    w.SetInputData(empty)
    w.Write()
    with pytest.raises(ValueError, match="no point scalars"):
        io.read_volume(nos)
    # a truncated file: VTK only warns ("File operation failed"); read_volume checks the
    # header's promise itself
    full = _nrrd(tmp_path / "full.nrrd", ct_ball()).read_bytes()
    (tmp_path / "cut.nrrd").write_bytes(full[: len(full) // 2])
    with pytest.raises(ValueError, match=r"cut.nrrd.*\(21504 bytes\).*truncated"):
        io.read_volume(tmp_path / "cut.nrrd")
    (tmp_path / "garbage.nrrd").write_text("hello")
    with pytest.raises(ValueError, match="garbage.nrrd.*NRRD"):
        io.read_volume(tmp_path / "garbage.nrrd")
    # a directory without DICOM files
    (tmp_path / "dicom").mkdir()
    with pytest.raises(ValueError, match="no DICOM series"):
        io.read_volume(tmp_path / "dicom")


def test_png_orientation(tmp_path):
    from shadowless import io

    rgba = np.zeros((6, 4, 4), np.float32)
    rgba[0, :, 0] = 1.0  # top row red
    rgba[-1, :, 2] = 0.5  # bottom row half blue
    io.write_png(tmp_path / "o.png", rgba)
    a = _read_png(tmp_path / "o.png")
    assert a.shape == (6, 4, 3)
    assert (a[0, :, 0] == 255).all() and (a[-1, :, 2] == 128).all() and a[0, :, 2].max() == 0


# ---- field ---------------------------------------------------------------------------


def test_field_command(inputs, tmp_path):
    out = tmp_path / "field.vti"
    stats = tmp_path / "field.json"
    r = run_cli("field", inputs["vti"], "-o", out, "--field-scale", "0.5", "--stats", stats,
                *FAST)
    _ok(r)
    assert r.stdout.count("\n") == 1 and r.stdout.startswith("shadowless:")
    img = _read_vti(out)
    expected = core.compute_field(inputs["volume"], spacing=SPACING, origin=ORIGIN,
                                  opacity=core.preset("ct-bone", -1000, 1200)[0],
                                  lights=8, field_scale=0.5)
    assert img.GetDimensions() == expected.dims
    np.testing.assert_allclose(img.GetSpacing(), expected.spacing)
    np.testing.assert_allclose(img.GetOrigin(), expected.first_cell_center)
    arr = img.GetPointData().GetArray("AmbientField")
    assert arr is not None and arr.GetNumberOfComponents() == 1
    values = vtk_np.vtk_to_numpy(arr)
    assert values.dtype == np.float32
    nx, ny, nz = expected.dims
    np.testing.assert_allclose(values.reshape(nz, ny, nx), expected.values, atol=1e-6)
    s = json.loads(stats.read_text())
    assert s["field_dims"] == list(expected.dims)
    assert s["render_ms"] is None and s["backend"] == "cpu"


# ---- render --------------------------------------------------------------------------

REQUIRED_STATS = ("precompute_seconds", "field_dims", "field_bytes", "lights",
                  "voxel_light_updates_per_second", "render_ms", "backend", "parameters",
                  "input_dims", "input_spacing", "load_seconds")


@needs_display
def test_render_progressive_reports_both_stages(inputs, tmp_path):
    """--progressive: the field through the mapper's asynchronous worker, a coarse stage's
    frame first; the stats say when the first lit frame and the requested field's came, and
    the image written is the one without --progressive, to the pixel."""
    common = ("--size", "40x30", "--azimuth", "30", "--lights", "64", "--field-scale", "1",
              "--no-progress")
    stats = tmp_path / "stats.json"
    _ok(run_cli("render", inputs["vti"], "-o", tmp_path / "p.png", "--stats", stats,
                "--progressive", *common))
    _ok(run_cli("render", inputs["vti"], "-o", tmp_path / "s.png", *common))
    s = json.loads(stats.read_text())
    for key in ("first_lit_seconds", "precompute_seconds", "first_lit_stage", "progressive_frames",
                "coarse_precompute_seconds", "field_precompute_seconds"):
        assert key in s, key
    frames = [f["stage"] for f in s["progressive_frames"]]
    assert frames in (["coarse", "requested"], ["requested"]), frames
    assert s["first_lit_stage"] == frames[0]
    assert 0 < s["first_lit_seconds"] <= s["precompute_seconds"]  # an ordering, not a timing
    assert s["precompute_count"] == 1 and s["lights"] == 64
    np.testing.assert_array_equal(_read_png(tmp_path / "p.png"), _read_png(tmp_path / "s.png"))
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "c.png", "--progressive", "--backend", "cpu"),
         "--progressive", "gpu")


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_render_command(inputs, tmp_path, backend):
    if backend == "gpu":
        _require_vtk_opengl()
    png = tmp_path / "img.png"
    exr = tmp_path / "img.exr"
    stats = tmp_path / "stats.json"
    r = run_cli("render", inputs["vti"], "-o", png, "--exr", exr, "--stats", stats,
                "--size", "40x30", "--azimuth", "30", "--elevation", "10", "--backend", backend,
                *FAST)
    _ok(r)
    line = r.stdout.strip()
    assert "\n" not in line and "render 40x30" in line and "ms" in line
    assert f"({backend})" in line
    # The progress: stderr is no terminal here (a pipe), so a line per 10% step, no '\r'.
    lines = r.stderr.splitlines()
    assert "\r" not in r.stderr and r.stderr.startswith("precompute ")
    assert lines[-1].startswith("precompute 100%") and 2 <= len(lines) <= 11, r.stderr

    a = _read_png(png)
    assert a.shape == (30, 40, 3) and a.dtype == np.uint8
    assert a.max() > 50  # the ball is visible

    s = json.loads(stats.read_text())
    for key in REQUIRED_STATS:
        assert key in s, key
    assert s["backend"] == backend
    assert s["field_dims"] and s["field_bytes"] > 0 and s["lights"] == 8
    # The same field grid either way (the gpu backend's mapper computes its own).
    expected = core.compute_field(inputs["volume"], spacing=SPACING, origin=ORIGIN,
                                  opacity=core.preset("ct-bone", -1000, 1200)[0], lights=8)
    assert s["field_dims"] == list(expected.dims) and s["field_bytes"] == expected.bytes
    np.testing.assert_allclose(s["field_spacing"], expected.spacing)
    if backend == "gpu":
        assert s["first_render_ms"] > 0 and "median of 3" in s["render_ms_method"]
        assert s["gl_renderer"] and s["precompute_count"] == 1
    assert s["precompute_seconds"] >= 0 and s["render_ms"] > 0
    assert s["voxel_light_updates_per_second"] > 0
    assert s["input_dims"] == [SHAPE[2], SHAPE[1], SHAPE[0]]
    np.testing.assert_allclose(s["input_spacing"], SPACING)
    assert s["parameters"]["preset"] == "ct-bone"  # auto: Hounsfield-like data
    assert s["parameters"]["size"] == [40, 30] and s["parameters"]["lights"] == 8

    assert exr.stat().st_size > 0
    try:
        import OpenEXR
    except ImportError:
        pytest.skip("the OpenEXR pip package is not importable (pip install 'openexr>=3.3,<4'); "
                    "EXR contents not checked")
    with OpenEXR.File(str(exr)) as f:
        pixels = f.channels()["RGBA"].pixels
    assert pixels.dtype == np.float32 and pixels.shape == (30, 40, 4)
    # The PNG is the EXR's RGB, clipped and rounded, with the same top row.
    expect = np.rint(np.clip(pixels[..., :3].astype(np.float64), 0, 1) * 255).astype(np.uint8)
    np.testing.assert_array_equal(a, expect)


@needs_display
def test_render_mha_dvr_default_size(inputs, tmp_path):
    png = tmp_path / "dvr.png"
    r = run_cli("render", inputs["mha"], "-o", png, "--mode", "dvr", "--preset", "ct-skin")
    _ok(r)
    assert _read_png(png).shape == (SHAPE[1], SHAPE[2], 3)  # axial x by y
    assert "field" not in r.stdout.split("|")[1]  # no precompute for dvr


def test_fusion_with_dim1_zero_computes_no_field(inputs, tmp_path):
    # shadowless.core.shading_reads_field: dim1 = 0 reads no field, so none is computed
    # (the command line used to precompute one for every fusion render).
    stats = tmp_path / "s.json"
    _ok(run_cli("render", inputs["vti"], "-o", tmp_path / "a.png", "--size", "24x24", "--no-progress",
                "--backend", "cpu", "--mode", "fusion", "--dim1", "0", "--stats", stats))
    assert json.loads(stats.read_text())["precompute_seconds"] is None


def test_render_with_precomputed_field(inputs, tmp_path):
    field = tmp_path / "f.vti"
    _ok(run_cli("field", inputs["vti"], "-o", field, "--no-progress", *FAST))
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    _ok(run_cli("render", inputs["vti"], "-o", a, "--size", "24x24", "--no-progress",
                "--backend", "cpu", *FAST))
    r = run_cli("render", inputs["vti"], "-o", b, "--size", "24x24", "--field", field,
                "--backend", "cpu")
    _ok(r)
    assert "\r" not in r.stderr and "warning" not in r.stderr
    np.testing.assert_array_equal(_read_png(a), _read_png(b))
    # A field computed for another opacity still renders, with a one-line warning.
    r = run_cli("render", inputs["vti"], "-o", b, "--size", "24x24", "--field", field,
                "--opacity", "-1000:0,0:0.5", "--backend", "cpu")
    _ok(r)
    assert r.stderr.startswith("shadowless: warning: render: the field was computed for another")
    assert r.stderr.count("\n") == 1


@needs_display
def test_negative_values(inputs, tmp_path):
    # CT transfer functions start below zero: '--opacity -1000:0,...' must not look like
    # an option to argparse.
    stats = tmp_path / "s.json"
    r = run_cli("render", inputs["vti"], "-o", tmp_path / "n.png", "--mode", "dvr",
                "--opacity", "-1000:0,0:0.5", "--color", "-1000:1:1:1", "--scalar-range",
                "-1000,1200", "--azimuth", "-30", "--elevation", "-20.5", "--stats", stats)
    _ok(r)
    p = json.loads(stats.read_text())["parameters"]
    assert p["opacity"] == [[-1000, 0], [0, 0.5]] and p["color"] == [[-1000, 1, 1, 1]]
    assert p["scalar_range"] == [-1000, 1200] and p["azimuth"] == -30 and p["elevation"] == -20.5


def test_help_and_version():
    r = run_cli("--help")
    assert r.returncode == 0 and "render" in r.stdout and "field" in r.stdout
    r = run_cli("render", "--help")
    assert r.returncode == 0
    spec = {s["name"]: s for s in core.parameter_specs()}
    assert f"default {spec['NumberOfLights']['default']:g}" in r.stdout
    assert "--backend" in r.stdout and "--exr" in r.stdout
    r = run_cli("--version")
    assert r.returncode == 0 and core.__version__ in r.stdout


# ---- bad input -----------------------------------------------------------------------


def test_missing_input(tmp_path):
    missing = tmp_path / "does-not-exist.nrrd"
    _bad(run_cli("render", missing, "-o", tmp_path / "x.png"), missing)
    _bad(run_cli("field", missing, "-o", tmp_path / "x.vti"), missing)


def test_bad_size(inputs, tmp_path):
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--size", "12by5"),
         "--size", "12by5")
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--size", "0x10"),
         "--size", "0x10")


def test_unknown_preset(inputs, tmp_path):
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--preset", "nope"),
         "--preset", "nope", "ct-bone")


def test_bad_opacity(inputs, tmp_path):
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--opacity", "abc"),
         "--opacity", "abc")
    _bad(run_cli("field", inputs["vti"], "-o", tmp_path / "x.vti", "--color", "0:1:2"),
         "--color", "0:1:2")


def test_other_bad_inputs(inputs, tmp_path):
    spec = {s["name"]: s for s in core.parameter_specs()}["NumberOfLights"]
    _bad(run_cli("field", inputs["vti"], "-o", tmp_path / "x.vti", "--lights", "0"),
         "--lights", f"{spec['max']:g}")
    _bad(run_cli("field", inputs["vti"], "-o", tmp_path / "x.vti", "--field-scale", "0.3"),
         "--field-scale", "0.3", "0.25")
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.jpg"), "x.jpg", ".png")
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "no" / "x.png"), "does not exist")
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--backend", "opengl"),
         "--backend", "opengl", "gpu", "cpu")
    _bad(run_cli("field", inputs["vti"], "-o", tmp_path / "x.vti", "--backend", "cpu"),
         "--backend")  # the precompute always runs on the CPU: no such option
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--field", inputs["vti"]),
         "--field needs --backend cpu")
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--audit"),
         "--audit needs --backend cpu")
    bad = tmp_path / "volume.xyz"
    bad.write_text("x")
    _bad(run_cli("render", bad, "-o", tmp_path / "x.png"), "volume.xyz", ".nrrd")
    _bad(run_cli("render", inputs["vti"], "-o", tmp_path / "x.png", "--field", inputs["mha"],
                 "--backend", "cpu"), "ball.mha")
    _bad(run_cli("render"), "INPUT")
    _bad(run_cli("frobnicate"), "frobnicate")


# ---- the gpu backend (the VTK mapper) ---------------------------------------------------


@needs_display
@pytest.mark.parametrize("extra", [
    ["--size", "40x30", "--azimuth", "40", "--elevation", "25", "--view-angle", "40"],
    ["--size", "24x36", "--elevation", "-90", "--mode", "transmitted", "--nearest",
     "--background", "0.2,0.3,0.4", "--scalar-range", "-1000,1000"],
])
def test_gpu_matches_cpu(inputs, tmp_path, extra):
    # The same camera framing, transfer function and parameters mapped onto the mapper's
    # setters: the mapper draws what the CPU caster computes, up to the 8-bit framebuffer.
    images = {}
    for backend in ("cpu", "gpu"):
        png = tmp_path / f"{backend}.png"
        _ok(run_cli("render", inputs["vti"], "-o", png, "--backend", backend, "--no-progress",
                    *extra, *FAST))
        images[backend] = _read_png(png).astype(int)
    assert images["gpu"].shape == images["cpu"].shape
    diff = np.abs(images["gpu"] - images["cpu"])
    assert diff.max() <= 2 and diff.mean() < 0.5, (diff.max(), diff.mean())
    assert images["gpu"].max() > 50


def _free_display():
    for n in range(4000, 4100):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            return f":{n}"
    pytest.skip("no free X display number")


def test_gpu_needs_display(inputs, tmp_path):
    # Without DISPLAY the gpu backend renders through EGL; with no EGL either it fails on
    # one line naming the packages (VTK's X window would abort the process instead).
    env = os.environ.copy()
    env.pop("DISPLAY", None)
    env.pop("SHADOWLESS_EGL", None)
    env["SHADOWLESS_LIBEGL"] = "libEGL_missing.so.1"  # as on a machine without libegl1
    out = tmp_path / "x.png"
    _bad(run_cli("render", inputs["vti"], "-o", out, env=env), "libEGL_missing.so.1",
         "Install the Debian packages libegl1 libegl-mesa0 libgl1-mesa-dri", NO_DISPLAY)
    env.pop("SHADOWLESS_LIBEGL")
    env["DISPLAY"] = _free_display()  # set, but no server answers
    _bad(run_cli("render", inputs["vti"], "-o", out, env=env), "cannot open the X display",
         NO_DISPLAY)
    assert not out.exists()
    # The cpu backend needs no display.
    env.pop("DISPLAY")
    _ok(run_cli("render", inputs["vti"], "-o", out, "--backend", "cpu", "--mode", "dvr",
                "--size", "16", env=env))
    assert out.is_file()


# ---- the Python examples (Examples/Python) -------------------------------------------------


def _run_example(*args):
    r = subprocess.run([sys.executable, *[str(a) for a in args]], capture_output=True, text=True,
                       timeout=180)
    assert r.returncode == 0, f"rc={r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert "Traceback" not in r.stderr
    return r


@needs_display
def test_example_render_ct(inputs, tmp_path):
    r = _run_example(EXAMPLES / "render_ct.py", inputs["vti"], "-o", tmp_path / "ct", "--size", "48",
                     "--frames", "2", "--lights", "8")
    for step in ("load", "precompute", "first frame", "frames", "read back", "wrote"):
        assert step in r.stdout, step
    assert "precomputes so far: 1" in r.stdout
    a = _read_png(tmp_path / "ct.png")
    assert a.shape == (48, 48, 3) and a.max() > 50
    assert (tmp_path / "ct.exr").stat().st_size > 0


@needs_display
def test_example_viewer_offscreen(inputs, tmp_path):
    r = _run_example(EXAMPLES / "viewer.py", inputs["vti"], "--offscreen-test", "--size", "48",
                     "--lights", "8", "--save", tmp_path)
    assert "offscreen test: presets ct-bone and ct-skin" in r.stdout
    a, b = (_read_png(tmp_path / f"viewer_{p}.png") for p in ("ct-bone", "ct-skin"))
    assert a.shape == b.shape == (48, 48, 3) and a.max() > 50 and b.max() > 50


def test_ctrl_c_cancels(tmp_path):
    # A precompute long enough to interrupt: 48^3, many lights, full resolution.
    vol = ball(48, radius=0.4, inside=1200, outside=-1000, dtype=np.int16)
    path = tmp_path / "big.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(_image(vol))
    w.Write()
    proc = subprocess.Popen(
        [sys.executable, "-m", "shadowless.cli", "field", str(path), "-o", str(tmp_path / "f.vti"),
         "--lights", "4096", "--field-scale", "1", "--threads", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    # Wait for the progress bar, then interrupt.
    first = proc.stderr.read(1)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    err = first + err
    if proc.returncode == 0:
        pytest.skip("the precompute finished before SIGINT arrived")
    assert proc.returncode == 130, err
    assert "shadowless: cancelled" in err and "Traceback" not in err
    assert not (tmp_path / "f.vti").exists()
