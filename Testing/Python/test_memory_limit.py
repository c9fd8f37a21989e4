"""The precompute's memory limit (MemoryLimitGiB) through every door: shadowless.core
(check_field_memory, compute_field), the VTK mapper and the command line.

A field whose estimate is over the limit is refused before anything is allocated, with
one message that names the need, the limit and a remedy; 0 (the default) is the
automatic limit, min(8 GiB, half the available memory); the mapper draws nothing and
says why, does not recompute a field when only the limit changes, and tries again when
the limit is raised.
"""

import os

import numpy as np
import pytest

from conftest import OPACITY, ball, resident_mib, run_cli

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import Scene, grab, image_data, new_mapper, shell_phantom

GIB = 2.0 ** 30


def test_a_huge_volume_is_refused_without_allocating(core):
    before = resident_mib()
    with pytest.raises(ValueError) as e:
        core.check_field_memory((2048, 4096, 4096), dtype="float32")  # 128 GiB, never made
    msg = str(e.value)
    assert "volume 4096x4096x2048 float32 needs" in msg and "the memory limit is" in msg, msg
    assert "raise MemoryLimitGiB to at least" in msg and "FieldResolutionScale to 0.25" in msg, msg
    assert resident_mib() - before < 16.0
    # The remedies it names fit.
    need_quarter = float(msg.split("at least ")[1].split(" ")[0])
    fits = core.check_field_memory((2048, 4096, 4096), field_scale=0.25, memory_limit_gib=need_quarter)
    assert fits["need_bytes"] <= fits["limit_bytes"] == need_quarter * GIB


def test_check_field_memory_is_compute_fields_estimate(core):
    vol = ball(24, inside=100.0)
    for kw in (dict(), dict(field_scale=1.0, lights=12), dict(f0=0.3, lights=6)):
        check = core.check_field_memory(vol.shape, dtype=vol.dtype, **kw)
        whole = core.compute_field(vol, opacity=OPACITY, crop=False, **kw)
        assert check["need_bytes"] == whole.peak_working_bytes, kw
        # The crop's need is its own, under the whole grid's (the bound checked first).
        crop = core.compute_field(vol, opacity=OPACITY, **kw)
        # (equal when the reflected rays' budget, the whole grid's, is most of it)
        assert crop.peak_working_bytes <= check["need_bytes"], kw
        assert crop.peak_working_bytes < check["need_bytes"] or kw.get("f0"), kw


def test_compute_field_refuses_over_the_limit(core):
    vol = ball(24, inside=100.0)
    with pytest.raises(ValueError, match=r"volume 24x24x24 float32 needs .* "
                                         r"raise MemoryLimitGiB to at least 0.01"):
        core.compute_field(vol, opacity=OPACITY, memory_limit_gib=1e-6)
    with pytest.raises(ValueError, match=r"memory_limit_gib is -1; it must be in \[0, 16384\]"):
        core.compute_field(vol, opacity=OPACITY, memory_limit_gib=-1)
    assert core.compute_field(vol, opacity=OPACITY, memory_limit_gib=0.01).whole_dims == (12, 12, 12)  # the default half grid


def test_the_automatic_limit(core):
    spec = {s["name"]: s for s in core.parameter_specs()}["MemoryLimitGiB"]
    assert spec["default"] == 0 and spec["min"] == 0 and not spec["invalidates_field"]
    available = core.available_memory_gib()
    automatic = core.automatic_memory_limit_gib()
    print(f"\navailable {available:.2f} GiB, automatic limit {automatic:.2f} GiB")
    expected = 8.0 if available < 0 else min(8.0, 0.5 * available)
    assert automatic == pytest.approx(expected, rel=0.05)
    with open("/proc/meminfo") as f:
        meminfo = {line.split(":")[0]: float(line.split()[1]) for line in f}
    assert available <= meminfo["MemAvailable"] / 2 ** 20 * 1.05  # never more than the kernel says
    assert core.check_field_memory((24, 24, 24))["limit_bytes"] == pytest.approx(automatic * GIB, rel=0.05)


def test_the_mapper_draws_nothing_over_its_limit_and_retries_when_raised():
    vol = shell_phantom(128).astype(np.uint16)  # 4 MiB, its field a few MiB
    m = new_mapper()
    m.SetMemoryLimitGiB(1e-4)
    s = Scene(m, image_data(vol), size=32)
    background = grab(s.win)  # before any render: the cleared window
    img = s.render()
    err = m.GetLastErrorText()
    assert "needs" in err and "the memory limit is 0.0001 GiB" in err and "raise MemoryLimitGiB" in err, err
    assert m.GetPrecomputeCount() == 0
    assert img[..., :3].max() == 0, "something was drawn over the limit"
    s.render()
    assert m.GetPrecomputeCount() == 0, "a refused precompute was retried for the same limit"
    m.SetMemoryLimitGiB(0)  # automatic: the failure is forgotten, the field computed
    img = s.render()
    assert m.GetLastErrorText() == "" and m.GetPrecomputeCount() == 1
    assert img[..., :3].max() > 0 and background.shape == img.shape
    m.SetMemoryLimitGiB(1e-4)  # only the limit changed: the field is kept
    s.render()
    assert m.GetPrecomputeCount() == 1 and m.GetLastErrorText() == ""


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_cli_memory_limit(tmp_path, backend):
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    vti = tmp_path / "phantom.vti"
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(vti))
    w.SetInputData(image_data(shell_phantom(24)))
    assert w.Write() == 1
    out = tmp_path / "x.png"
    r = run_cli("render", vti, "-o", out, "--backend", backend, "--lights", "8",
                "--memory-limit-gib", "1e-6", "--no-progress")
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert lines[0].startswith("shadowless: error: ") and "raise MemoryLimitGiB" in lines[0], lines
    assert not os.path.exists(out)
    r = run_cli("render", vti, "-o", out, "--backend", backend, "--lights", "8",
                "--memory-limit-gib", "0.01", "--no-progress")
    assert r.returncode == 0 and out.is_file(), r.stderr
