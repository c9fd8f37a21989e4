"""The reference renderer from Python and the command line (core.render_reference,
``shadowless render --backend reference``) and the image metrics (shadowless.compare,
``shadowless compare``) on known pairs: identical images, a constant offset, a noise
pair whose metrics are computed here independently."""

import json
import math

import numpy as np
import pytest
from scipy.ndimage import uniform_filter

from conftest import COLOR, OPACITY, ball, run_cli

from shadowless import compare  # noqa: E402
from shadowless import core  # noqa: E402  (a missing build must fail, not skip)
from shadowless import io as sio  # noqa: E402

SMALL = dict(width=16, height=16, opacity=OPACITY, color=COLOR, threads=2)


# ---- core.render_reference ---------------------------------------------------------------


def test_render_reference_stats_and_defaults():
    v = ball(16, inside=100.0)
    image, stats = core.render_reference(v, directions=16, **SMALL)
    assert image.shape == (16, 16, 4) and image.dtype == np.float32
    assert np.all(np.isfinite(image)) and image[..., 3].max() > 0.5
    assert stats["backend"] == "reference" and stats["directions"] == 16
    assert stats["shadow_step"] == pytest.approx(0.5)  # half the spacing (1)
    assert stats["shadow_cutoff"] == core.reference_defaults()["shadow_cutoff"]
    assert stats["gathers"] > 0 and stats["shadow_rays"] == 16 * stats["gathers"]
    d = core.reference_defaults()
    assert (d["directions_min"], d["directions"], d["directions_max"]) == (1, 512, 4096)


def test_render_reference_is_keyword_only():
    with pytest.raises(TypeError):
        core.render_reference(ball(8), (1.0, 1.0, 1.0))


def test_render_reference_shares_the_fusion_caster():
    # Modes without an ambient term need no gather: core.render's image bit for bit.
    v = ball(16, inside=100.0)
    for mode in ("dvr", "transmitted"):
        a, st = core.render_reference(v, mode=mode, directions=8, **SMALL)
        b, _ = core.render(v, mode=mode, **SMALL)
        np.testing.assert_array_equal(a, b)
        assert st["gathers"] == 0


def test_render_reference_progress_and_cancel():
    v = ball(16, inside=100.0)
    seen = []
    core.render_reference(v, directions=8, progress=seen.append, **SMALL)
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)
    with pytest.raises(core.Cancelled):
        core.render_reference(v, directions=8, progress=lambda f: f < 0.3, **SMALL)


@pytest.mark.parametrize("kw, needle", [
    (dict(directions=0), "directions is 0; it must be in [1, 4096]"),
    (dict(directions=4097), "directions is 4097"),
    (dict(shadow_cutoff=0.5), "shadow_cutoff is 0.5"),
    (dict(shadow_step=0.75), "shadow_step is 0.75; it must be in (0, 0.5]"),
    (dict(shadow_step=float("nan")), "shadow_step is nan"),
])
def test_render_reference_bad_input(kw, needle):
    with pytest.raises(ValueError, match=re_escape(needle)):
        core.render_reference(ball(8), **{**SMALL, **kw})


def re_escape(text):
    import re

    return re.escape(text)


# ---- compare on known pairs --------------------------------------------------------------


def _object_image(seed=0, n=24):
    """An RGBA image whose object (alpha 1) is a disc over a black background."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[:n, :n]
    inside = (x - n / 2 + 0.5) ** 2 + (y - n / 2 + 0.5) ** 2 < (0.4 * n) ** 2
    rgba = np.zeros((n, n, 4), np.float32)
    # Multiples of 2^-8, so that adding 0.0625 below is exact in float32.
    rgba[inside, :3] = np.round((0.3 + 0.4 * rng.random((int(inside.sum()), 3))) * 256) / 256
    rgba[inside, 3] = 1.0
    return rgba, inside


def test_identical_images():
    a, inside = _object_image()
    r = compare.compare_images(a, a.copy())
    assert r["rmse"] == 0.0 and r["ssim"] == 1.0 and math.isinf(r["psnr"]) and r["identical"]
    assert r["pixels"] == int(inside.sum()) and r["mask"] == dict(image="alpha", reference="alpha")


def test_constant_offset():
    # RMSE is exactly the offset; PSNR = 20 log10(1 / offset).
    a, inside = _object_image()
    b = a.copy()
    b[inside, :3] += 0.0625
    r = compare.compare_images(b, a)
    assert r["rmse"] == pytest.approx(0.0625, rel=1e-12)
    assert r["psnr"] == pytest.approx(20.0 * math.log10(1.0 / 0.0625), rel=1e-12)
    assert r["max_abs_diff"] == pytest.approx(0.0625, rel=1e-12)
    assert r["pixels"] == int(inside.sum())


def _ssim_map(a, b, win=7, k1=0.01, k2=0.03):
    """SSIM of Wang et al. (2004) as scikit-image defines it (uniform win x win window,
    sample covariances, data range 1), written here independently, per channel."""
    c1, c2 = k1 ** 2, k2 ** 2
    norm = win * win / (win * win - 1.0)
    out = np.empty_like(a)
    for ch in range(a.shape[2]):
        x, y = a[..., ch], b[..., ch]
        ux, uy = uniform_filter(x, win), uniform_filter(y, win)
        vx = norm * (uniform_filter(x * x, win) - ux * ux)
        vy = norm * (uniform_filter(y * y, win) - uy * uy)
        vxy = norm * (uniform_filter(x * y, win) - ux * uy)
        out[..., ch] = ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2))
    return out


def test_noise_pair_against_an_independent_computation():
    a, inside = _object_image(1, 32)
    rng = np.random.default_rng(7)
    b = a.copy()
    b[inside, :3] = np.clip(b[inside, :3] + rng.normal(0.0, 0.05, (int(inside.sum()), 3)), 0, 1)
    r = compare.compare_images(b, a)
    d = (b[..., :3].astype(np.float64) - a[..., :3])[inside]
    mse = float(np.mean(d * d))
    assert r["rmse"] == pytest.approx(math.sqrt(mse), rel=1e-12)
    assert r["psnr"] == pytest.approx(10.0 * math.log10(1.0 / mse), rel=1e-12)
    expected_ssim = float(np.mean(_ssim_map(b[..., :3].astype(np.float64), a[..., :3].astype(np.float64))[inside]))
    assert r["ssim"] == pytest.approx(expected_ssim, abs=1e-9)
    assert 0.0 < r["ssim"] < 0.99


def test_object_pixels_without_alpha_differ_from_the_background():
    a, inside = _object_image()
    rgb = a[..., :3].copy()
    bg = (0.2, 0.4, 0.6)
    rgb[~inside] = bg
    r = compare.compare_images(rgb, rgb, background=bg)
    assert r["pixels"] == int(inside.sum()) and r["mask"]["image"] == "background"
    # Either image's object counts: a pixel that is object in only one of them is in.
    other = rgb.copy()
    other[0, 0] = (1.0, 1.0, 1.0)
    assert compare.compare_images(other, rgb, background=bg)["pixels"] == int(inside.sum()) + 1


def test_compare_errors():
    a, _ = _object_image(0, 24)
    b, _ = _object_image(0, 20)
    with pytest.raises(compare.CompareError, match="image is 24x24 pixels, reference 20x20: the sizes differ"):
        compare.compare_images(a, b)
    empty = np.zeros((8, 8, 4), np.float32)
    with pytest.raises(compare.CompareError, match="no object pixels"):
        compare.compare_images(empty, empty)


# ---- the command line --------------------------------------------------------------------


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """A small volume rendered by the reference and the cpu backend (PNG, EXR, stats)."""
    d = tmp_path_factory.mktemp("reference")
    vol = d / "ball.vti"
    _write_vti(vol, ball(16, inside=100.0))
    common = ["--preset", "mr-default", "--size", "16x16", "--no-progress", "--threads", "2"]
    r = run_cli("render", vol, "--backend", "reference", "--reference-directions", "16",
                "-o", d / "ref.png", "--exr", d / "ref.exr", "--stats", d / "ref.json", *common)
    assert r.returncode == 0, r.stderr
    r = run_cli("render", vol, "--backend", "cpu", "--lights", "24", "--field-scale", "1",
                "-o", d / "cpu.png", "--exr", d / "cpu.exr", *common)
    assert r.returncode == 0, r.stderr
    return d, vol


def _write_vti(path, volume):
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    img = vtkImageData()
    nz, ny, nx = volume.shape
    img.SetDimensions(nx, ny, nz)
    arr = numpy_to_vtk(np.ascontiguousarray(volume).reshape(-1), deep=True)
    arr.SetName("scalars")
    img.GetPointData().SetScalars(arr)
    w = vtkXMLImageDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(img)
    assert w.Write() == 1


def test_cli_reference_writes_png_exr_and_stats(rendered):
    d, _ = rendered
    stats = json.loads((d / "ref.json").read_text())
    assert stats["backend"] == "reference" and stats["lights"] is None and stats["field_dims"] is None
    ref = stats["reference"]
    assert ref["directions"] == 16 and ref["shadow_step"] == pytest.approx(0.5)
    assert ref["shadow_rays"] == 16 * ref["gathers"] and stats["render_ms"] > 0
    assert stats["parameters"]["reference_directions"] == 16 and "lights" not in stats["parameters"]
    png, has_alpha = sio.read_image(d / "ref.png")
    exr, exr_alpha = sio.read_image(d / "ref.exr")
    assert png.shape == (16, 16, 3) and not has_alpha and exr.shape == (16, 16, 4) and exr_alpha
    np.testing.assert_allclose(png, np.rint(np.clip(exr[..., :3], 0, 1) * 255) / 255, atol=1e-6)


def test_cli_compare(rendered, tmp_path):
    d, _ = rendered
    out = tmp_path / "c.json"
    r = run_cli("compare", d / "cpu.exr", d / "ref.exr", "--stats", out)
    assert r.returncode == 0, r.stderr
    s = json.loads(out.read_text())
    expected = compare.compare_files(d / "cpu.exr", d / "ref.exr")
    assert {"rmse", "psnr", "ssim", "pixels", "max_abs_diff"} <= set(s)
    assert s["rmse"] == pytest.approx(expected["rmse"]) and s["ssim"] == pytest.approx(expected["ssim"])
    assert f"RMSE {expected['rmse']:.6g}" in r.stdout
    # Identical inputs: PSNR inf, written as null (JSON has no infinity), identical true.
    r = run_cli("compare", d / "ref.png", d / "ref.png", "--stats", out)
    assert r.returncode == 0 and "PSNR inf dB" in r.stdout
    s = json.loads(out.read_text())
    assert s["psnr"] is None and s["identical"] and s["rmse"] == 0.0 and s["ssim"] == 1.0


@pytest.mark.parametrize("case, needle", [
    ("missing", "reference '{d}/nope.png' does not exist"),
    ("sizes", "the sizes differ"),
    ("empty", "no object pixels"),
])
def test_cli_compare_errors(rendered, tmp_path, case, needle):
    d, _ = rendered
    if case == "missing":
        args = (d / "ref.png", d / "nope.png")
    elif case == "sizes":
        core.write_exr(str(tmp_path / "small.exr"), np.zeros((8, 8, 4), np.float32))
        args = (d / "ref.exr", tmp_path / "small.exr")
    else:
        core.write_exr(str(tmp_path / "e.exr"), np.zeros((16, 16, 4), np.float32))
        args = (tmp_path / "e.exr", tmp_path / "e.exr")
    r = run_cli("compare", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadowless: error: ")
    assert needle.format(d=d) in lines[0]


@pytest.mark.parametrize("args, needle", [
    (("--backend", "reference", "--lights", "12"), "--lights: no effect with --backend reference"),
    (("--backend", "reference", "--interpolation", "idw"), "--interpolation: no effect"),
    (("--backend", "cpu", "--reference-directions", "8"), "--reference-directions needs --backend reference"),
    (("--backend", "reference", "--reference-directions", "0"), "--reference-directions is 0; it must be in [1, 4096]"),
])
def test_cli_reference_refuses_what_it_would_ignore(rendered, tmp_path, args, needle):
    _, vol = rendered
    r = run_cli("render", vol, "-o", tmp_path / "x.png", "--size", "8x8", *args)
    assert r.returncode == 2 and needle in r.stderr, r.stderr
