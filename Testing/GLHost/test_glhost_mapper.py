"""glhost.mapper_agreement and glhost.cli: the VTK-free GL host gives the VTK mapper's image;
the CLI's egl and osmesa backends (identical PNGs, GL stats, missing-library errors).

The same scene (mapper_scene.py: a ball with anisotropic spacing and an offset origin, a
ramp-like TF, 24 lights, field scale 1/2) is rendered by vtkAmbientFieldVolumeMapper in a
child process and by shadowless.core.render(backend=...) here, with the camera's own
world -> NDC matrix. Criterion of issue 5: mean |difference| <= 1/255 per mode (fusion,
ambient only, transmitted only, plain DVR, and Eq 13 from another side). The shader VTK
compiles must also be, character for character, the one the host compiles.

This process runs with DISPLAY unset (the ctest command unsets it): the host needs no X.
The VTK side uses the headless EGL VTK window when the build has one, else Xvfb.
"""

import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

from shadowless import core

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import mapper_scene as ms  # noqa: E402

CRITERION = 1.0  # mean |diff| in 8-bit levels (1/255)


def _vtk_has_window_without_x():
    code = ("import os; os.environ.pop('DISPLAY', None)\n"
            "from shadowless import scene\nscene.require_display()\n")
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True).returncode == 0


@pytest.fixture(scope="module")
def mapper_images(tmp_path_factory):
    assert "DISPLAY" not in os.environ, "run the GL host tests with DISPLAY unset"
    out = tmp_path_factory.mktemp("mapper") / "mapper.npz"
    cmd = [sys.executable, str(HERE / "mapper_scene.py"), str(out)]
    if not _vtk_has_window_without_x():
        xvfb = shutil.which("xvfb-run")
        assert xvfb, "the VTK mapper needs a window: no headless EGL VTK window here and no xvfb-run"
        cmd = [xvfb, "-a", "-s", "-screen 0 1280x1024x24 -noreset"] + cmd
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, f"mapper_scene.py failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    return dict(np.load(out))


@pytest.fixture(scope="module")
def field():
    return core.compute_field(ms.volume(), spacing=ms.SPACING, origin=ms.ORIGIN, opacity=ms.OPACITY,
                              color=ms.COLOR, lights=ms.LIGHTS, field_scale=ms.FIELD_SCALE)


def host_image(backend, name, world_to_ndc, field):
    mode, _s, interp, _i, _az, _el = ms.CASES[name]
    img, stats = core.render(
        ms.volume(), spacing=ms.SPACING, origin=ms.ORIGIN, opacity=ms.OPACITY, color=ms.COLOR,
        field=field, width=ms.SIZE[0], height=ms.SIZE[1], mode=mode, interpolation=interp,
        camera=dict(world_to_ndc=[float(v) for v in world_to_ndc]), backend=backend)
    return np.rint(img * 255.0).astype(np.uint8), stats


def test_shader_source_is_vtks(mapper_images):
    """The host compiles exactly the fragment shader VTK compiles for the mapper."""
    ours = core.gl_shader_sources()
    assert ours["fragment"] == str(mapper_images["fragment"])
    # The vertex shader: VTK's quad shader, up to the empty //VTK::TCoord::Flip line.
    strip = lambda s: [line.strip() for line in s.splitlines() if line.strip()]
    assert strip(ours["vertex"]) == strip(str(mapper_images["vertex"]))


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
@pytest.mark.parametrize("name", list(ms.CASES))
def test_host_matches_mapper(mapper_images, field, backend, name):
    ref = mapper_images[f"{name}_image"].astype(np.int32)
    ours, stats = host_image(backend, name, mapper_images[f"{name}_world_to_ndc"], field)
    assert ours.shape == ref.shape
    diff = np.abs(ours.astype(np.int32) - ref)
    mean, worst = diff[..., :3].mean(), int(diff.max())
    lit = int((ref[..., 3] > 0).sum())
    print(f"\n  {name:16s} {backend:7s} mean |host - mapper| {mean:.4f}/255 (alpha {diff[..., 3].mean():.4f}), "
          f"max {worst}/255, {lit} lit pixels, {stats['gl_renderer']}")
    assert lit > 0.1 * ref.shape[0] * ref.shape[1], "the scene must show the phantom"
    assert mean <= CRITERION and diff[..., 3].mean() <= CRITERION


def _cli(args, env_extra=None):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "shadowless.cli"] + [str(a) for a in args],
                          env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def phantom_file(tmp_path_factory):
    from shadowless import scene
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    path = tmp_path_factory.mktemp("cli") / "ball.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(scene.image_data(ms.volume(), ms.SPACING, ms.ORIGIN))
    assert w.Write() == 1
    return path


def test_cli_egl_and_osmesa_write_identical_pngs(phantom_file, tmp_path):
    """shadowless render --backend egl / osmesa: same PNG bytes, GL stats, no display."""
    import json

    outs = {}
    for backend in ("egl", "osmesa"):
        png, stats = tmp_path / f"{backend}.png", tmp_path / f"{backend}.json"
        r = _cli(["render", phantom_file, "-o", png, "--backend", backend, "--size", "96x80",
                  "--lights", "16", "--opacity", "0:0,0.3:0,1:0.35", "--stats", stats, "--no-progress"])
        assert r.returncode == 0, r.stderr
        assert f"({backend})" in r.stdout and "median of 3" in r.stdout
        s = json.loads(stats.read_text())
        assert s["backend"] == backend and s["gl_backend"] == backend and s["gl_renderer"]
        assert s["render_ms"] > 0 and s["first_render_ms"] > 0 and s["upload_ms"] >= 0
        outs[backend] = png.read_bytes()
    assert outs["egl"] == outs["osmesa"]


@pytest.mark.parametrize("backend,variable,package", [
    ("egl", "SHADOWLESS_LIBEGL", "libegl1 libegl-mesa0 libgl1-mesa-dri"),
    ("osmesa", "SHADOWLESS_LIBOSMESA", "libosmesa6"),
])
def test_cli_missing_library_names_the_package(phantom_file, tmp_path, backend, variable, package):
    missing = f"lib{backend}_shadowless_missing.so.1"
    r = _cli(["render", phantom_file, "-o", tmp_path / "x.png", "--backend", backend, "--size", "8x8"],
             {variable: missing})
    assert r.returncode == 2, (r.stdout, r.stderr)
    line = r.stderr.strip()
    assert line.startswith("shadowless: error: ") and "\n" not in line
    assert missing in line and package in line
    assert "field" not in r.stdout  # refused before the precompute
