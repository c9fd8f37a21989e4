#!/usr/bin/env python3
"""Key lights and the transmitted term (issue 13; not a test).

Part 1, contrast (the paper's Fig 11 claim): on the Fig 11 phantom (the soft shell over a
dense core of Testing/Cxx/AmbientFieldTestUtilities.h, MakeShellPhantom(48) with
MakePhantomProperty's transfer function, camera azimuth 30, elevation 20) and on the
lung1 CT (ct-bone preset, anterior view), the Michelson contrast (5th-95th percentile of
the red channel over the object pixels, alpha > 0.5) and the RMS-gradient contrast (RMS
of the red channel's gradient over object pixels, over the mean) of
  fusion (Dim1, Dim2) for (0.6, 0.4), (0.5, 0.5), (0.4, 0.6),
  ambient only (Dim1 = 1), transmitted only (Dim2 = 1),
for each reading of the transmitted term: headlight (1 - A), schlick, lambert.

Part 2, the paper's section 6.5.1 comparison on the CT, in one run: six shadowed key
lights alone (the +-x, +-y, +-z directions, intensity 1/3 each), three of them (those on
the camera's side) plus the field (Dim1 0.5), the field alone (Dim1 1), each against the
six-light-plus-field image (Dim1 0.5, the six at 1/6): frame time (the CPU ray caster, and
the fusion shader through the headless GL host where EGL is available), precompute time
(the field's 72-light sweep and the key lights' shadow sweeps) and the image error (RMSE,
mean |difference| over the image, SSIM of the red channel). Every weight set gives an
exposed surface facing half the lights about the same brightness.

Timings on a shared 2-core machine are noisy: compare the ratios of one run, not the
absolute times. Writes OUT/bench-keylights.md and .json (default docs/); images of part 2
in out/bench-keylights/.

Usage: .venv/bin/python bench/bench_keylights.py [--quick] [--ct PATH] [--out docs]
"""
import argparse
import json
import pathlib
import statistics
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"
READINGS = ["headlight", "schlick", "lambert"]
DIMS = [(0.6, 0.4), (0.5, 0.5), (0.4, 0.6)]
AXES = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
PAPER = {"six": 87.0, "three+field": 48.0, "field": 22.0}  # ms, the paper's Fig 15 (section 6.5.1)


def shell_phantom(n=48):
    """MakeShellPhantom(n) of Testing/Cxx/AmbientFieldTestUtilities.h, [z, y, x]."""
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float64)
    c = 0.5 * (n - 1)
    core_c = (c + 0.12 * n, c + 0.08 * n, c - 0.05 * n)
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
    shell = 400.0 * np.exp(-(((r - 0.36 * n) / (0.06 * n)) ** 2))
    rc = np.sqrt((x - core_c[0]) ** 2 + (y - core_c[1]) ** 2 + (z - core_c[2]) ** 2)
    dense = 1000.0 * np.exp(-((rc / (0.15 * n)) ** 2))
    return np.maximum(shell, dense).astype(np.float32)


PHANTOM_TF = dict(
    opacity=[(0.0, 0.0), (250.0, 0.0), (400.0, 0.05), (700.0, 0.4), (1000.0, 0.9)],
    color=[(0.0, 0.9, 0.6, 0.5), (400.0, 1.0, 0.8, 0.6), (1000.0, 1.0, 1.0, 0.95)],
)


def contrast(img):
    """(mean, Michelson 5-95%, RMS gradient / mean) of the red channel over object pixels."""
    red, alpha = img[..., 0].astype(np.float64), img[..., 3]
    obj = alpha > 0.5
    v = np.sort(red[obj])
    lo, hi = v[len(v) // 20], v[len(v) - 1 - len(v) // 20]
    gx = red[:, 1:] - red[:, :-1]
    gy = red[1:, :] - red[:-1, :]
    both = obj[:-1, :-1] & obj[:-1, 1:] & obj[1:, :-1]
    g2 = gx[:-1, :] ** 2 + gy[:, :-1] ** 2
    mean = v.mean()
    return mean, (hi - lo) / (hi + lo), float(np.sqrt(g2[both].mean()) / mean)


def contrast_rows(core, name, volume, kw, field, size, view):
    rows = []

    def one(label, reading, **p):
        img, _ = core.render(volume, field=field, width=size, height=size, transmitted=reading, **view, **kw, **p)
        m, mich, rms = contrast(img)
        rows.append(dict(volume=name, config=label, reading=reading, mean=m, michelson=mich, rms_gradient=rms))

    one("ambient only (Dim1 1)", "headlight", mode="ambient", dim1=1.0)
    for reading in READINGS:
        one("transmitted only (Dim2 1)", reading, mode="transmitted", dim2=1.0)
        for d1, d2 in DIMS:
            one(f"fusion ({d1}, {d2})", reading, mode="fusion", dim1=d1, dim2=d2)
    return rows


def paper_rows(core, volume, kw, field, size, view, gl, images, rounds=3):
    """The section 6.5.1 comparison; returns rows and the reference image."""
    cam = core.camera_framing(bounds(volume, kw), view["azimuth"], view["elevation"])
    to_eye = np.subtract(cam["position"], cam["focal_point"])
    front = sorted(AXES, key=lambda d: -np.dot(d, to_eye))[:3]
    configs = {
        "six+field (reference)": dict(dim1=0.5, lights=[(d, 1 / 6) for d in AXES]),
        "six": dict(dim1=0.0, lights=[(d, 1 / 3) for d in AXES]),
        "three+field": dict(dim1=0.5, lights=[(d, 1 / 3) for d in front]),
        "field": dict(dim1=1.0, lights=[]),
    }
    params = {}
    for label, c in configs.items():
        params[label] = (c["dim1"] > 0, dict(
            dim1=c["dim1"], dim2=0.0, mode="fusion", width=size, height=size, **view, **kw,
            key_lights=[dict(direction=d, intensity=i) for d, i in c["lights"]]))
    rows, ref = [], None
    for label, (uses_field, p) in params.items():
        img, st = core.render(volume, field=field if uses_field else None, **p)
        ref = img if ref is None else ref
        row = dict(config=label, lights=len(configs[label]["lights"]), uses_field=uses_field,
                   shadow_seconds=st["shadow_seconds"], cpu=[], gl=[])
        row.update(image_error(img, ref))
        rows.append(row)
        if images:
            from shadowless.io import write_png

            write_png(images / f"{label.split()[0]}.png", img)
    # Frame times round robin, one frame of each configuration per round, so that load from
    # other processes falls on all of them alike; the median of the rounds.
    for _ in range(rounds):
        for row in rows:
            uses_field, p = params[row["config"]]
            f = field if uses_field else None
            row["cpu"].append(core.render(volume, field=f, **p)[1]["seconds"])
            if gl:
                row["gl"].append(core.render(volume, field=f, backend=gl, timed_frames=1, **p)[1]["seconds"])
    for row in rows:
        row["cpu_ms"] = 1000 * statistics.median(row.pop("cpu"))
        g = row.pop("gl")
        if gl:
            row["gl_ms"] = 1000 * statistics.median(g)
    return rows


def image_error(img, ref):
    from skimage.metrics import structural_similarity

    d = img[..., :3].astype(np.float64) - ref[..., :3]
    ssim = structural_similarity(img[..., 0], ref[..., 0], data_range=1.0)
    return dict(rmse=float(np.sqrt((d ** 2).mean())), mean_abs=float(np.abs(d).mean()), ssim=float(ssim))


def bounds(volume, kw):
    nz, ny, nx = volume.shape
    n, sp, o = (nx, ny, nz), kw["spacing"], kw["origin"]
    return tuple(v for a in range(3) for v in (o[a], o[a] + (n[a] - 1) * sp[a]))


def table(rows, cols):
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(f"{r[c]:.3f}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller images and the CT at half size")
    ap.add_argument("--ct", default=str(DEFAULT_CT))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--images", default=str(ROOT / "out" / "bench-keylights"))
    ap.add_argument("--rounds", type=int, default=3, help="rounds of the comparison's frame times (default 3)")
    ap.add_argument("--comparison-only", action="store_true", help="skip the contrast tables")
    args = ap.parse_args()
    from shadowless import core
    from shadowless.io import read_volume

    gl = next((b["backend"] for b in core.gl_backends() if b["backend"] == "egl" and b["available"]), None)
    images = pathlib.Path(args.images)
    images.mkdir(parents=True, exist_ok=True)
    size = 128 if args.quick else 256
    t0 = time.perf_counter()

    phantom = shell_phantom(48)
    pkw = dict(spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), **PHANTOM_TF)
    pfield = core.compute_field(phantom, lights=72, field_scale=1.0, **pkw)
    rows = [] if args.comparison_only else contrast_rows(
        core, "Fig 11 phantom", phantom, pkw, pfield, size, dict(azimuth=30.0, elevation=20.0))

    ct, spacing, origin = read_volume(args.ct)
    if args.quick:
        ct = np.ascontiguousarray(ct[:, ::2, ::2])
        spacing = (2 * spacing[0], 2 * spacing[1], spacing[2])
    lo, hi = core.finite_range(ct)
    opacity, color = core.preset("ct-bone", lo, hi)
    ckw = dict(spacing=spacing, origin=origin, opacity=opacity, color=color)
    t1 = time.perf_counter()
    cfield = core.compute_field(ct, **ckw)
    field_seconds = time.perf_counter() - t1
    ct_view = dict(azimuth=30.0, elevation=-70.0)
    if not args.comparison_only:
        rows += contrast_rows(core, "lung1 CT", ct, ckw, cfield, size, ct_view)
    prows = paper_rows(core, ct, ckw, cfield, 2 * size, ct_view, gl, images, args.rounds)
    for r in prows:
        r["precompute_seconds"] = (field_seconds if r["uses_field"] else 0.0) + r["shadow_seconds"]

    # What a camera light (vtkLightKit's) costs per camera move: one sweep (the mapper keeps
    # the classified medium); two renders of a 1-pixel image with one and with three lights.
    sweeps = []
    for n in (1, 3):
        _, st = core.render(ct, field=None, width=1, height=1, dim1=0.0, dim2=0.0, **ckw,
                            key_lights=[dict(direction=d) for d in AXES[:n]])
        sweeps.append(st["shadow_seconds"])
    sweep_seconds = (sweeps[1] - sweeps[0]) / 2
    classify_seconds = sweeps[0] - sweep_seconds

    six = next(r for r in prows if r["config"] == "six")
    for r in prows:
        r["cpu_vs_six"] = r["cpu_ms"] / six["cpu_ms"]
        if gl:
            r["gl_vs_six"] = r["gl_ms"] / six["gl_ms"]
        r["paper_vs_six"] = PAPER[r["config"]] / PAPER["six"] if r["config"] in PAPER else None

    out = pathlib.Path(args.out)
    stem = "bench-keylights" + ("-quick" if args.quick else "") + ("-comparison" if args.comparison_only else "")
    pcols = ["config", "lights", "uses_field", "precompute_seconds", "cpu_ms", "cpu_vs_six"] + (
        ["gl_ms", "gl_vs_six"] if gl else []) + ["paper_vs_six", "rmse", "mean_abs", "ssim"]
    for r in prows:
        r["paper_vs_six"] = "-" if r["paper_vs_six"] is None else round(r["paper_vs_six"], 2)
    md = [
        "# Key lights and the transmitted term (bench/bench_keylights.py)", "",
        f"Command: `.venv/bin/python bench/bench_keylights.py{' '.join([''] + sys.argv[1:])}`; "
        f"{size}x{size} contrast images, {2 * size}x{2 * size} comparison images; CPU ray caster"
        + (f" and the fusion shader on the headless GL host ({gl})" if gl else "") +
        f"; total {time.perf_counter() - t0:.0f} s. Shared 2-core machine: compare ratios only.", "",
        "## Contrast: fusion against its two terms, per reading of the transmitted term", "",
        table(rows, ["volume", "config", "reading", "mean", "michelson", "rms_gradient"]), "",
        "## The paper's section 6.5.1 comparison on the CT", "",
        f"Field precompute (72 lights, half resolution): {field_seconds:.2f} s. One key light's shadow "
        f"sweep on the same grid: {sweep_seconds:.3f} s (what a camera light costs per camera move), "
        f"after classifying the medium once: {classify_seconds:.3f} s. Error against six+field.", "",
        table(prows, pcols), "",
    ]
    (out / f"{stem}.md").write_text("\n".join(md) + "\n")
    (out / f"{stem}.json").write_text(json.dumps(dict(contrast=rows, comparison=prows, gl=gl,
                                                      field_seconds=field_seconds, sweep_seconds=sweep_seconds,
                                                      classify_seconds=classify_seconds), indent=2) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    sys.exit(main())
