"""The command line's camera and output: --view (anatomical), --view-up, --zoom, --parallel,
azimuth and elevation composing as VTK's camera calls do, the progress on a terminal and
in a log, and help texts that say which window the gpu backend renders in."""

import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import assert_bad_input, ball, run_cli

from shadowless import cli, core, scene  # noqa: E402  (a missing build must fail, not skip)

from vtkmodules.vtkRenderingCore import vtkCamera, vtkRenderer  # noqa: E402

BOUNDS = (-10.0, 14.0, 2.0, 30.0, -5.0, 9.0)


def _vtk_calls(start_dop, start_up, azimuth, elevation, zoom=1.0, parallel=False):
    """The camera VTK's own calls give: the start, ResetCamera, Azimuth, Elevation,
    OrthogonalizeViewUp, Zoom."""
    renderer = vtkRenderer()
    cam = renderer.GetActiveCamera()
    cam.SetFocalPoint(0.0, 0.0, 0.0)
    cam.SetPosition(*(-np.asarray(start_dop, dtype=float)))
    cam.SetViewUp(*start_up)
    cam.SetParallelProjection(parallel)
    renderer.ResetCamera(BOUNDS)
    cam.Azimuth(azimuth)
    cam.Elevation(elevation)
    cam.OrthogonalizeViewUp()
    cam.Zoom(zoom)
    return cam


def _same_camera(a, b):
    np.testing.assert_allclose(a.GetFocalPoint(), b.GetFocalPoint(), atol=1e-9)
    np.testing.assert_allclose(a.GetPosition(), b.GetPosition(), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a.GetViewUp(), b.GetViewUp(), atol=1e-9)
    np.testing.assert_allclose(a.GetViewAngle(), b.GetViewAngle(), rtol=1e-12)


@pytest.mark.parametrize("view", [None, *scene.VIEWS])
@pytest.mark.parametrize("azimuth, elevation", [(0, 0), (35, 0), (0, -50), (120, 70)])
def test_views_azimuth_elevation_compose_as_vtk_calls(view, azimuth, elevation):
    dop, up = scene.VIEWS[view] if view else scene.DEFAULT_VIEW
    got = scene.frame_camera(vtkRenderer(), BOUNDS, azimuth, elevation, 30.0, view=view,
                             zoom=1.5)
    _same_camera(got, _vtk_calls(dop, up, azimuth, elevation, zoom=1.5))
    assert got.GetViewAngle() == pytest.approx(20.0)  # Zoom divides the view angle


def test_view_up_and_parallel_compose_as_vtk_calls():
    got = scene.frame_camera(vtkRenderer(), BOUNDS, 25, 10, 30.0, view="anterior",
                             view_up=(1.0, 0.0, 1.0), zoom=2.0, parallel=True)
    want = _vtk_calls((0, 1, 0), (1 / 2 ** 0.5, 0, 1 / 2 ** 0.5), 25, 10, zoom=2.0, parallel=True)
    _same_camera(got, want)
    assert got.GetParallelProjection() == 1
    # The parallel scale frames the bounding sphere (the core's), halved by the zoom.
    radius = 0.5 * np.linalg.norm(np.subtract(BOUNDS[1::2], BOUNDS[0::2]))
    assert got.GetParallelScale() == pytest.approx(radius / 2.0)


def test_anatomical_views_look_from_the_named_side():
    # LPS: anterior is -y; the camera looking at the face stands at -y.
    cam = scene.frame_camera(vtkRenderer(), BOUNDS, view="anterior")
    assert cam.GetPosition()[1] < BOUNDS[2] and cam.GetViewUp() == pytest.approx((0, 0, 1))
    cam = scene.frame_camera(vtkRenderer(), BOUNDS, view="left")
    assert cam.GetPosition()[0] > BOUNDS[1]  # the patient's left is +x
    # The default camera is the superior view (looking down -z with y, posterior, up).
    _same_camera(scene.frame_camera(vtkRenderer(), BOUNDS),
                 scene.frame_camera(vtkRenderer(), BOUNDS, view="superior"))


def test_bad_view_up_and_zoom():
    with pytest.raises(ValueError, match=r"view up \(0, 0, 2\) is zero or along the direction"):
        scene.frame_camera(vtkRenderer(), BOUNDS, view_up=(0, 0, 2))
    with pytest.raises(ValueError, match=r"zoom=0.1 must be > 0 and keep the view angle"):
        scene.frame_camera(vtkRenderer(), BOUNDS, zoom=0.1)


@pytest.fixture(scope="module")
def volume_file(tmp_path_factory):
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    path = tmp_path_factory.mktemp("cam") / "ball.vti"
    v = ball(shape=(12, 16, 20), radius=0.3, inside=1200, outside=-1000, dtype=np.int16)
    v[1:4, 1:4, 1:4] = 1200  # a corner block: views differ
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(scene.image_data(v, (1.0, 0.8, 1.5)))
    assert w.Write() == 1
    return path


def _png(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    r = vtkPNGReader()
    r.SetFileName(str(path))
    r.Update()
    w, h, _ = r.GetOutput().GetDimensions()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(h, w, -1).astype(int)


def test_cli_camera_options_reach_the_image_and_the_stats(volume_file, tmp_path):
    base = ["--backend", "cpu", "--mode", "dvr", "--size", "32x28", "--no-progress"]
    images = {}
    for name, extra in {"default": [], "anterior": ["--view", "anterior"],
                        "zoom": ["--zoom", "2"], "parallel": ["--parallel"],
                        "up": ["--view-up", "1,0,0"]}.items():
        out = tmp_path / f"{name}.png"
        stats = tmp_path / f"{name}.json"
        r = run_cli("render", volume_file, "-o", out, "--stats", stats, *base, *extra)
        assert r.returncode == 0, r.stderr
        images[name] = _png(out)
        s = json.loads(stats.read_text())
        assert s["camera"]["parallel"] == (name == "parallel")
        if name == "zoom":
            assert s["camera"]["view_angle"] == pytest.approx(15.0)
        if name == "up":
            assert s["camera"]["view_up"] == pytest.approx([1.0, 0.0, 0.0])
    for name in ("anterior", "zoom", "parallel", "up"):
        assert np.abs(images[name] - images["default"]).max() > 50, name
    assert_bad_input(run_cli("render", volume_file, "-o", tmp_path / "x.png", *base,
                             "--view-up", "0,0,1"), "view up (0, 0, 1) is zero or along")
    assert_bad_input(run_cli("render", volume_file, "-o", tmp_path / "x.png", *base,
                             "--view", "frontal"), "--view", "frontal", "anterior")
    assert_bad_input(run_cli("render", volume_file, "-o", tmp_path / "x.png", *base,
                             "--zoom", "-1"), "--zoom", "must be > 0")


def test_progress_on_a_terminal_and_in_a_log():
    for terminal in (True, False):
        stream = io.StringIO()
        bar = cli.ProgressBar("precompute", stream=stream, terminal=terminal, interval=0.0)
        for i in range(1001):
            bar(i / 1000.0)
        bar.close()
        text = stream.getvalue()
        if terminal:  # one line redrawn in place, ended by one newline
            assert text.startswith("\rprecompute [") and text.count("\n") == 1
            assert "100.0%" in text
        else:  # a line per 10% step: 11 lines, no '\r'
            lines = text.splitlines()
            assert "\r" not in text and len(lines) == 11
            assert lines[0].startswith("precompute   0%") and lines[-1].startswith("precompute 100%")


def test_help_says_which_window_the_gpu_backend_uses():
    r = run_cli("render", "--help")
    text = " ".join(r.stdout.split())
    assert r.returncode == 0 and " ".join(cli.WINDOW_RULE.split()) in text
    # The rule the help states is the one the process applies.
    probe = "from shadowless import scene; print(scene.uses_egl())"
    for env, egl in (({"DISPLAY": ""}, True), ({"DISPLAY": ":99"}, False),
                     ({"DISPLAY": ":99", "SHADOWLESS_EGL": "1"}, True),
                     ({"DISPLAY": "", "SHADOWLESS_EGL": "0"}, False)):
        e = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "SHADOWLESS_EGL")}
        e.update(env)
        out = subprocess.run([sys.executable, "-c", probe], env=e, capture_output=True, text=True)
        assert out.stdout.strip() == str(egl), (env, out.stdout, out.stderr)
    for flag in ("--view", "--view-up", "--zoom", "--parallel", "--series", "Azimuth",
                 "OrthogonalizeViewUp"):
        assert flag in r.stdout, flag


def test_gpu_exr_is_read_from_a_float_framebuffer(volume_file, tmp_path):
    scene.require_display()  # the gpu backend: EGL without DISPLAY (fails, not skips)
    OpenEXR = pytest.importorskip("OpenEXR", reason="pip install 'openexr>=3.3,<4'")
    png, exr, stats = tmp_path / "g.png", tmp_path / "g.exr", tmp_path / "g.json"
    r = run_cli("render", volume_file, "-o", png, "--exr", exr, "--stats", stats, "--size",
                "32x28", "--backend", "gpu", "--mode", "dvr", "--no-progress")
    assert r.returncode == 0, r.stderr
    with OpenEXR.File(str(exr)) as f:
        rgba = f.channels()["RGBA"].pixels
    assert rgba.dtype == np.float32 and rgba.shape == (28, 32, 4)
    visible = rgba[..., 0][rgba[..., 3] > 0.01]
    assert visible.size > 20 and np.isfinite(rgba).all()
    # Not an 8-bit read-back: most values lie off the multiples of 1/255.
    off = np.abs(visible * 255.0 - np.rint(visible * 255.0)) > 1e-3
    assert off.mean() > 0.5, off.mean()
    assert "float32" in json.loads(stats.read_text())["exr_note"]
    # The PNG is the EXR rounded to 8 bits.
    want = np.rint(np.clip(rgba[..., :3].astype(np.float64), 0, 1) * 255).astype(int)
    np.testing.assert_array_equal(_png(png)[::-1], want)
