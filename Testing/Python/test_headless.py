"""vtkHeadlessEGLRenderWindow (Shadowless::RenderingHeadless): VTK rendering with no X server.

Each case runs in a fresh interpreter (the window class a process gets is decided once, at
the module's autoinit, from DISPLAY and SHADOWLESS_EGL; libEGL is loaded once): the
factory default without DISPLAY, the EGL image of a mapper scene against the same scene
on an X server (Xvfb), full VTK initialisation (no GLEW error, GetOpenGLVersion 4.5),
resizing, several windows in one process, and the errors for a missing libEGL and a bad
device index. Needs EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) and, for the comparison
with X, xvfb-run; scripts/setup.sh installs both.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
XVFB_ARGS = "-screen 0 1280x1024x24 -noreset"


def _env(display=None, **extra):
    env = os.environ.copy()
    env.pop("DISPLAY", None)
    env.pop("SHADOWLESS_EGL", None)
    env.pop("SHADOWLESS_LIBEGL", None)
    if display is not None:
        env["DISPLAY"] = display
    env["PYTHONPATH"] = os.pathsep.join([str(HERE), env.get("PYTHONPATH", "")])
    env["MESA_SHADER_CACHE_DISABLE"] = "true"
    env.update(extra)
    return env


def _run(code, env, prefix=()):
    """Run `code` in a new interpreter; returns (CompletedProcess, last stdout line as JSON)."""
    r = subprocess.run([*prefix, sys.executable, "-c", textwrap.dedent(code)], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"rc={r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    assert lines, r.stdout + r.stderr
    return r, json.loads(lines[-1])


# A mapper scene (the shell phantom, fusion) rendered with whatever window the process
# gets; prints the window class and writes the RGBA pixels to argv-like OUT.
SCENE = """
import json, sys
import numpy as np
import shadowless
from vtkmodules.vtkRenderingCore import vtkRenderWindow
from mapper_scenes import Scene, image_data, new_mapper, shell_phantom
scene = Scene(new_mapper(), image_data(shell_phantom(32)), size=80)
rgba = scene.render()
np.save(OUT, rgba.astype(np.uint8))
print(json.dumps({"window": scene.win.GetClassName(), "shape": list(rgba.shape)}))
"""


def _no_vtk_errors(stderr):
    bad = [ln for ln in stderr.splitlines() if "ERR|" in ln or "WARN|" in ln or "GLEW" in ln]
    assert not bad, "\n".join(bad)


def test_default_window_without_display():
    # No DISPLAY: vtkRenderWindow() and vtkRenderWindowInteractor() are the headless
    # classes once any Shadowless VTK class was touched; SHADOWLESS_EGL=0 keeps X's.
    code = """
    import json
    import shadowless
    shadowless.vtkAmbientFieldVolumeMapper  # loads the Shadowless VTK modules
    from vtkmodules.vtkRenderingCore import vtkRenderWindow, vtkRenderWindowInteractor
    import vtkmodules.vtkRenderingUI
    print(json.dumps({"window": vtkRenderWindow().GetClassName(),
                      "interactor": vtkRenderWindowInteractor().GetClassName(),
                      "default": bool(shadowless.vtkHeadlessEGLRenderWindow.IsDefaultForThisProcess())}))
    """
    _, out = _run(code, _env())
    assert out == {"window": "vtkHeadlessEGLRenderWindow",
                   "interactor": "vtkGenericRenderWindowInteractor", "default": True}
    _, out = _run(code, _env(display=":12345", SHADOWLESS_EGL="0"))
    assert out["window"] == "vtkXOpenGLRenderWindow" and out["default"] is False
    _, out = _run(code, _env(display=":12345", SHADOWLESS_EGL="1"))
    assert out["window"] == "vtkHeadlessEGLRenderWindow" and out["default"] is True


def test_full_initialisation_no_error():
    # The GLEW problem solved: no error logged, GetOpenGLVersion 4.5 (Mesa llvmpipe and
    # NVIDIA both give the 4.5 core context asked for first), the line width queried.
    code = """
    import json
    import shadowless
    from vtkmodules.vtkCommonCore import reference
    from vtkmodules.vtkFiltersSources import vtkConeSource
    from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkRenderer
    w = shadowless.vtkHeadlessEGLRenderWindow()
    w.SetSize(64, 48)
    ok = w.InitializeContext()
    cone = vtkConeSource(); m = vtkPolyDataMapper(); m.SetInputConnection(cone.GetOutputPort())
    a = vtkActor(); a.SetMapper(m); r = vtkRenderer(); r.AddActor(a); w.AddRenderer(r)
    for _ in range(3):
        w.Render()
    major, minor = reference(0), reference(0)
    w.GetOpenGLVersion(major, minor)
    caps = w.ReportCapabilities()
    print(json.dumps({"ok": ok, "version": [int(major), int(minor)], "error": w.GetLastErrorText(),
                      "description": w.GetContextDescription(), "current": w.IsCurrent(),
                      "line": w.GetMaximumHardwareLineWidth(),
                      "renderer": [l for l in caps.splitlines() if "renderer string" in l]}))
    """
    r, out = _run(code, _env())
    _no_vtk_errors(r.stderr)
    assert out["ok"] is True and out["error"] == "" and out["current"] is True
    assert out["version"] == [4, 5], out
    assert "OpenGL 4.5 core" in out["description"] and out["description"].startswith("EGL ")
    assert out["line"] >= 1.0
    assert out["renderer"], "ReportCapabilities gave no renderer string"


def test_egl_image_matches_xvfb(tmp_path):
    # The same mapper scene through EGL (no X server) and through VTK's X window on Xvfb.
    xvfb = shutil.which("xvfb-run")
    assert xvfb, "xvfb-run not found: install xvfb xauth (scripts/setup.sh does)"
    egl_png, x_png = tmp_path / "egl.npy", tmp_path / "x.npy"
    r, egl = _run(f"OUT = {str(egl_png)!r}\n" + SCENE, _env())
    _no_vtk_errors(r.stderr)
    _, x = _run(f"OUT = {str(x_png)!r}\n" + SCENE, _env(SHADOWLESS_EGL="0"),
                prefix=(xvfb, "-a", "-s", XVFB_ARGS))
    assert egl["window"] == "vtkHeadlessEGLRenderWindow"
    assert x["window"] == "vtkXOpenGLRenderWindow"
    a = np.load(egl_png).astype(np.int32)
    b = np.load(x_png).astype(np.int32)
    assert a.shape == b.shape == (80, 80, 4)
    assert (a[..., 3] > 0).sum() > 500, "the scene rendered nothing"
    diff = np.abs(a - b)
    assert diff.max() <= 1 and diff.mean() <= 1e-3, (diff.max(), diff.mean())


def test_resize_and_two_windows():
    # SetSize re-creates the pbuffer; two windows keep their own contexts and images.
    code = """
    import json
    import numpy as np
    import shadowless
    from mapper_scenes import Scene, image_data, new_mapper, shell_phantom
    img = image_data(shell_phantom(24))
    a, b = Scene(new_mapper(), img, size=40), Scene(new_mapper(Dim1=1.0, Dim2=0.0), img, size=40)
    ia, ib = a.render(), b.render()
    a.win.SetSize(72, 56)
    ia2 = a.render()
    ia3 = Scene(new_mapper(), img, size=40).render()
    print(json.dumps({"a": list(ia.shape), "a2": list(ia2.shape),
                      "same_window_same_image": bool(np.array_equal(ia, ia3)),
                      "windows_differ": float(np.abs(ia - ib).max()),
                      "covered2": int((ia2[..., 3] > 0).sum()), "covered": int((ia[..., 3] > 0).sum())}))
    """
    r, out = _run(code, _env())
    _no_vtk_errors(r.stderr)
    assert out["a"] == [40, 40, 4] and out["a2"] == [56, 72, 4]
    assert out["same_window_same_image"]
    assert out["windows_differ"] > 10, "the two windows' mappers (different Dim1) gave one image"
    assert out["covered2"] > out["covered"], "the resized window did not render at its new size"


def test_missing_libegl_is_a_clear_error():
    # No libEGL: a one-time error naming the packages; Render() draws nothing, no crash.
    code = """
    import json
    import shadowless
    w = shadowless.vtkHeadlessEGLRenderWindow()
    ok = w.InitializeContext()
    w.Render(); w.Render()
    print(json.dumps({"ok": ok, "error": w.GetLastErrorText()}))
    """
    r, out = _run(code, _env(SHADOWLESS_LIBEGL="libEGL_missing.so.1"))
    assert out["ok"] is False
    assert "dlopen(libEGL_missing.so.1) failed" in out["error"]
    assert "Install the Debian packages libegl1 libegl-mesa0 libgl1-mesa-dri" in out["error"]
    assert r.stderr.count("ERR|") == 1, r.stderr  # once, not once per Render()


def test_bad_device_index_is_a_clear_error():
    code = """
    import json
    import shadowless
    w = shadowless.vtkHeadlessEGLRenderWindow()
    w.SetDeviceIndex(1000)
    print(json.dumps({"ok": w.InitializeContext(), "error": w.GetLastErrorText(),
                      "index": w.GetDeviceIndex()}))
    """
    _, out = _run(code, _env())
    assert out["ok"] is False and out["index"] == 1000
    assert "EGL deviceIndex 1000 is out of range" in out["error"]
    assert "valid indices 0 to" in out["error"]
