#!/usr/bin/env python3
"""The speed/accuracy trade study (not a test): what each knob of the ambient field costs
and buys, measured against a ground-truth image.

For every scene (the chest CT with the ct-bone and ct-skin presets, the brain MR with
mr-default, a synthetic phantom with a semi-transparent body) and two camera angles it
renders a reference and, for each configuration, records:

- precompute seconds, field memory (Field.bytes), field dimensions;
- frame ms on the CPU fusion caster (core.render, backend cpu) and on the GPU path (the
  mapper's fusion shader through the headless GL host on EGL, core.render backend egl,
  median of 3 draws after a first one);
- the field's error at visible surface points (where a camera ray's accumulated opacity
  reaches 0.5) and at interior points (random voxels of non-zero opacity): the mean
  |V - V_ref| / mean V_ref, V read trilinearly from the cell centres, V_ref the reference's
  own gather at the points (core.reference_transmittance, the same M); and the bias
  mean V / mean V_ref - 1 at the surface points (+: too bright);
- the image's RMSE, PSNR and SSIM over the object's pixels against the reference image
  (shadowless.compare.compare_images, as `shadowless compare`), at each angle (tables give
  the mean over the angles).

Configurations: one knob at a time around the base setting (the defaults, read from
shadowless.core) over light count {6, 12, 24, 72, 162, 512}, field scale {1, 1/2, 1/4},
precision {float32, float16}, field sampling {slab-entry, entry-exit-mean}, interpolation
{idw (Eq 13), masked trilinear, trilinear}, sample distance {h/4, h/2, h, 2h}, F0 {0,
0.04}; plus a joint grid of the knobs that decide the field's cost and error, light count
{12, 24, 72, 162} x field scale {1/4, 1/2, 1} x sampling (the data bench/error_model.py
fits); plus the quality presets (core.quality_presets()). h is the smallest in-plane
spacing.

The ground truth (REFERENCE below, the one switch) is "reference": the core's reference
renderer (core.render_reference: the fusion caster with the ambient term gathered from
--reference-directions shadow-ray directions at every sample, no field) at camera-ray
step h/4. Its own error is measured first (the convergence check: M against
--convergence-directions on the first scene). "standin" is the former stand-in, the
converged field (2048 lights, field scale 1) through the CPU fusion caster at step h/4.
Reference images are cached under --cache (keyed by scene, angle, size and M), so a rerun
costs only the sweep.

Volumes, sized so that the reference images take minutes on 2 cores: the CT (512x512x48,
0.57 x 0.57 x 5 mm) cut in-plane to the box of its voxels above -500 HU and averaged 4x4
in-plane (2.28 x 2.28 x 5 mm); the MR (256x256x25, 0.78 x 0.78 x 6.5 mm, read with
SimpleITK, y flipped to undo its reflected direction matrix) averaged 4x4 (3.1 mm); the
phantom 64^3 (1 mm). --quick: 6x6, 4x4, 48^3.

Brightness: the mean object brightness (pixels of alpha > 0.5, luminance, over black) per
shading mode and scene against plain DVR, and the exposure that equalises them; the
share of clipped pixels at that exposure (over-exposure in transparent media).
Artefacts: the "ripple" of the fused image (RMS of the high-pass difference to the
reference, object pixels) per field scale, sampling and interpolation on ct-skin.

Usage:  .venv/bin/python bench/bench_tradeoff.py [--quick] [--size 96] [--out docs]
            [--base lights=72,field_scale=0.5] [--field-arg KEY=VALUE ...]
            [--render-arg KEY=VALUE ...] [--scenes ct-bone,ct-skin,mr,phantom]
--quick: 64x64 images, one angle, smaller volumes, a reduced sweep;
writes OUT/tradeoff-quick.md instead of OUT/tradeoff.md. --base changes the setting the
sweep varies around; --field-arg/--render-arg pass any further compute_field()/render()
keyword (e.g. a setting another branch adds) to every configuration. --report JSON
rewrites the report from a previous run's JSON.

Timings on a shared machine are noisy: compare ratios within one run, not absolute times.
"""
import argparse
import json
import math
import os
import pathlib
import platform
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"
MR = ROOT / ".cache" / "data" / "brain1_image.nrrd"

#: The ground truth: "standin" (the converged field through the fusion caster) or
#: "reference" (the core's reference renderer). The one line to change.
REFERENCE = "reference"
STANDIN = dict(lights=2048, field_scale=1.0, precision="float32", f0=0.0, sampling="slab-entry")
STANDIN_SD_FACTOR = 0.25
REFERENCE_SD_FACTOR = 0.25  # the ground truth's camera-ray step over h (finer than any configuration's default)

#: The defaults (filled from shadowless.core by set_defaults(): the parameter table's and
#: render()'s); sd is the sample distance over h (the automatic one is h/2).
DEFAULT = dict(lights=None, field_scale=None, precision=None, f0=None, sampling=None, interpolation=None, sd=0.5)
FIELD_KEYS = ("lights", "field_scale", "precision", "f0", "sampling")
CFG_KEYS = FIELD_KEYS + ("interpolation", "sd")
SWEEP = dict(lights=[6, 12, 24, 72, 162, 512], field_scale=[1.0, 0.5, 0.25],
             precision=["float32", "float16"], interpolation=["idw", "masked-trilinear", "trilinear"],
             sd=[0.25, 0.5, 1.0, 2.0], f0=[0.0, 0.04], sampling=["slab-entry", "entry-exit-mean"])
#: The joint grid of the knobs the error model (bench/error_model.py) is fitted on.
JOINT = dict(lights=[12, 24, 72, 162], field_scale=[0.25, 0.5, 1.0], sampling=["slab-entry", "entry-exit-mean"])
QUICK_SWEEP = dict(lights=[12, 72, 162], field_scale=[1.0, 0.5, 0.25], precision=["float32", "float16"],
                   interpolation=["idw", "masked-trilinear"], sd=[0.5, 1.0], f0=[0.0],
                   sampling=["slab-entry", "entry-exit-mean"])
QUICK_JOINT = dict(lights=[24, 162], field_scale=[0.25, 1.0], sampling=["slab-entry", "entry-exit-mean"])
MODES = ["fusion", "ambient", "transmitted", "dvr"]
CLIP_MAX = 0.10  # the share of an object's pixels the default exposure may clip


# ---- scenes -------------------------------------------------------------------------------


def downsample_xy(v, spacing, k):
    """Average k x k in-plane blocks (the volume's x, y), keeping z: the study's volumes."""
    if k == 1:
        return v.astype(np.float32), spacing
    nz, ny, nx = v.shape
    v = v[:, : ny // k * k, : nx // k * k].astype(np.float32)
    v = v.reshape(nz, ny // k, k, nx // k, k).mean(axis=(2, 4))
    return v, (spacing[0] * k, spacing[1] * k, spacing[2])


def crop_to_body(v, spacing, origin, air=-500.0, margin=4):
    """The CT cut in-plane to the box of its voxels above `air` HU (the body and the
    table), plus a margin: the field's cost follows its grid, not the air around."""
    body = v > air
    ys, xs = np.where(body.any(axis=0))
    y0, y1 = max(ys.min() - margin, 0), min(ys.max() + margin + 1, v.shape[1])
    x0, x1 = max(xs.min() - margin, 0), min(xs.max() + margin + 1, v.shape[2])
    org = (origin[0] + x0 * spacing[0], origin[1] + y0 * spacing[1], origin[2])
    return np.ascontiguousarray(v[:, y0:y1, x0:x1]), org


def phantom(n):
    """A semi-transparent soft-tissue body (the CT phantom of bench_precompute) in air."""
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_precompute import synthetic

    v, spacing, origin = synthetic(n)
    return v.astype(np.float32), spacing, origin


def read_mr(path):
    """The brain MR through SimpleITK: its direction matrix is diag(1, -1, 1), a reflection
    shadowless.io refuses, so the y axis is flipped here, which makes it the identity."""
    import SimpleITK as sitk

    img = sitk.ReadImage(str(path))
    v = sitk.GetArrayFromImage(img).astype(np.float32)
    d = np.array(img.GetDirection()).reshape(3, 3)
    for a in range(3):
        if d[a, a] < 0:
            v = np.flip(v, axis=2 - a)
    return np.ascontiguousarray(v), tuple(img.GetSpacing()), (0.0, 0.0, 0.0)


def load_scenes(names, quick):
    from shadowless import core, io

    scenes = []
    ct = None
    for name in names:
        if name in ("ct-bone", "ct-skin"):
            if ct is None:
                raw, spacing, origin = io.read_volume(CT)
                raw, origin = crop_to_body(raw, spacing, origin)
                v, sp = downsample_xy(raw, spacing, 6 if quick else 4)
                ct = (v, sp, origin)
            v, sp, origin = ct
            op, col = core.preset(name, float(v.min()), float(v.max()))
            angles = [(0.0, -90.0), (40.0, -60.0)]
        elif name == "mr":
            raw, spacing, origin = read_mr(MR)
            v, sp = downsample_xy(raw, spacing, 4)
            op, col = core.preset("mr-default", float(v.min()), float(v.max()))
            angles = [(0.0, 0.0), (30.0, -70.0)]
        elif name == "phantom":
            v, sp, origin = phantom(48 if quick else 64)
            op, col = core.preset("ct-soft-tissue", float(v.min()), float(v.max()))
            angles = [(0.0, -90.0), (35.0, -50.0)]
        else:
            raise SystemExit(f"bench_tradeoff: unknown scene '{name}' (ct-bone, ct-skin, mr, phantom)")
        scenes.append(dict(name=name, volume=np.ascontiguousarray(v), spacing=tuple(sp), origin=tuple(origin),
                           opacity=op, color=col, angles=angles[:1] if quick else angles,
                           h=min(sp[0], sp[1])))
    return scenes


# ---- rendering ------------------------------------------------------------------------------


def tf_kwargs(s):
    return dict(spacing=s["spacing"], origin=s["origin"], opacity=s["opacity"], color=s["color"],
                scalar_range=(float(s["volume"].min()), float(s["volume"].max())))


def compute_field(core, s, fkey, field_args):
    lights, scale, precision, f0, sampling = fkey
    return core.compute_field(s["volume"], lights=lights, field_scale=scale, precision=precision, f0=f0,
                              sampling=sampling, **tf_kwargs(s), **field_args)


def render(core, s, field, angle, size, cfg, render_args, backend="cpu", mode="fusion", exposure=None):
    kw = dict(render_args)
    kw["exposure"] = 1.0 if exposure is None else exposure  # errors are measured before any exposure
    if backend != "cpu":
        kw.update(backend=backend, timed_frames=3)
    img, st = core.render(s["volume"], field=field if core.shading_reads_field(mode, 0.6) else None,
                          width=size, height=size, azimuth=angle[0], elevation=angle[1], mode=mode,
                          interpolation=cfg["interpolation"], sample_distance=cfg["sd"] * s["h"],
                          **tf_kwargs(s), **kw)
    return img, st


def reference_image(core, s, angle, size, args, cache, directions=None):
    """The ground truth for one scene and angle (REFERENCE), cached on disk under the
    scene, angle, size and M."""
    directions = directions or args.reference_directions
    which = REFERENCE if REFERENCE == "standin" else f"{REFERENCE}-{directions}"
    path = cache / f"{s['name']}-{angle[0]:g}-{angle[1]:g}-{size}-{which}.npz"
    if path.exists():
        d = np.load(path)
        return d["image"], float(d["seconds"])
    t0 = time.perf_counter()
    if REFERENCE == "reference":
        img, _ = core.render_reference(s["volume"], width=size, height=size, azimuth=angle[0], elevation=angle[1],
                                       directions=directions, exposure=1.0,
                                       sample_distance=REFERENCE_SD_FACTOR * s["h"], **tf_kwargs(s))
    else:
        field = standin_field(core, s)
        img, _ = core.render(s["volume"], field=field, width=size, height=size, azimuth=angle[0],
                             elevation=angle[1], sample_distance=STANDIN_SD_FACTOR * s["h"], exposure=1.0,
                             **tf_kwargs(s))
    seconds = time.perf_counter() - t0
    cache.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, image=img, seconds=seconds)
    return img, seconds


def convergence(core, s, args, cache, log):
    """The ground truth's own error: the reference at the study's M against M =
    --convergence-directions, first angle, at --convergence-size (the error per pixel does
    not depend on the image size)."""
    angle, size = s["angles"][0], args.convergence_size
    img, t_m = reference_image(core, s, angle, size, args, cache)
    ref, t_ref = reference_image(core, s, angle, size, args, cache, directions=args.convergence_directions)
    c = compare(img, ref)
    log(f"  {s['name']}: reference M = {args.reference_directions} against M = {args.convergence_directions} at "
        f"{size}x{size}: RMSE {c['rmse']:.2e}, PSNR {c['psnr']:.1f} dB, SSIM {c['ssim']:.4f} ({t_m:.0f} s, {t_ref:.0f} s)")
    return dict(scene=s["name"], angle=list(angle), size=size, directions=args.reference_directions,
                against=args.convergence_directions, seconds=t_m, seconds_against=t_ref, **c)


def standin_field(core, s):
    if "standin" not in s:
        s["standin"] = compute_field(core, s, tuple(STANDIN[k] for k in FIELD_KEYS), {})
    return s["standin"]


# ---- metrics ----------------------------------------------------------------------------------


def compare(img, ref):
    """RMSE, PSNR and SSIM (scikit-image) over the object's pixels (either image's alpha
    above 0), on RGB in [0, 1]: shadowless.compare.compare_images, the metric of
    `shadowless compare`."""
    from shadowless.compare import compare_images

    c = compare_images(img, ref)
    return dict(rmse=c["rmse"], psnr=c["psnr"] if math.isfinite(c["psnr"]) else 99.0, ssim=c["ssim"])


def luminance(img):
    return 0.2126 * img[..., 0] + 0.7152 * img[..., 1] + 0.0722 * img[..., 2]


def ripple(img, ref):
    """RMS of the high-pass (image minus its Gaussian blur, sigma 2 px) difference to the
    reference over the object: contours and grain the reference does not have."""
    from scipy.ndimage import gaussian_filter

    mask = ref[..., 3] > 0.5
    a, b = luminance(img), luminance(ref)
    ha, hb = a - gaussian_filter(a, 2.0), b - gaussian_filter(b, 2.0)
    return float(np.sqrt(np.mean((ha - hb)[mask] ** 2))) if mask.any() else 0.0


def opacity_per_unit(s, values):
    xs, ys = zip(*s["opacity"])
    return np.interp(values, xs, ys)


def sample_points(core, s, angle, n_rays=28, n_interior=500, seed=1):
    """Visible surface points (accumulated opacity 0.5 along camera rays through an
    n_rays^2 pixel grid) and interior points (random voxels of non-zero opacity), in
    dataset coordinates."""
    from scipy.ndimage import map_coordinates

    v, sp, org = s["volume"], np.array(s["spacing"]), np.array(s["origin"])
    dims = np.array(v.shape[::-1])
    bmax = org + (dims - 1) * sp
    bounds = [org[0], bmax[0], org[1], bmax[1], org[2], bmax[2]]
    cam = core.camera_framing(bounds, angle[0], angle[1])
    pos, fp, up = (np.array(cam[k], float) for k in ("position", "focal_point", "view_up"))
    fwd = (fp - pos) / np.linalg.norm(fp - pos)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    t = math.tan(math.radians(cam["view_angle"]) / 2)
    u = (np.arange(n_rays) + 0.5) / n_rays * 2 - 1
    uu, vv = np.meshgrid(u, u)
    dirs = fwd + t * (uu[..., None] * right + vv[..., None] * up)
    dirs = (dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)).reshape(-1, 3)
    step = 0.5 * s["h"]
    dist0 = np.linalg.norm(fp - pos) - 0.6 * np.linalg.norm(bmax - org)
    n_steps = int(1.2 * np.linalg.norm(bmax - org) / step) + 1
    A = np.zeros(len(dirs))
    hit = np.full((len(dirs), 3), np.nan)
    for k in range(n_steps):
        p = pos + (dist0 + k * step) * dirs
        idx = (p - org) / sp
        inside = np.all((idx >= 0) & (idx <= dims - 1), axis=1)
        val = map_coordinates(v, idx[:, ::-1].T, order=1, mode="nearest")
        a = np.where(inside, opacity_per_unit(s, val), 0.0)
        alpha = 1 - np.power(np.clip(1 - a, 1e-12, 1), step)
        newly = (A < 0.5) & (A + (1 - A) * alpha >= 0.5)
        hit[newly] = p[newly]
        A = A + (1 - A) * alpha
    surface = hit[~np.isnan(hit[:, 0])]
    rng = np.random.default_rng(seed)
    occ = np.argwhere(opacity_per_unit(s, v) > 0)
    pick = occ[rng.choice(len(occ), size=min(n_interior, len(occ)), replace=False)]
    interior = org + pick[:, ::-1] * sp
    return surface, interior


def field_at(field, pts, interpolation):
    """V at the points, interpolated as the CPU caster does (Field.at)."""
    return field.at(np.asarray(pts, float), interpolation)


def reference_values(core, s, pts, directions):
    """V_ref at the points: the reference's own gather (core.reference_transmittance)."""
    if len(pts) == 0:
        return np.zeros(0)
    return core.reference_transmittance(s["volume"], np.asarray(pts, float), directions=directions,
                                        **{k: v for k, v in tf_kwargs(s).items() if k != "color"})


def field_error(field, ref_values, pts, interpolation):
    """Mean |V - V_ref| / mean V_ref over the points."""
    if len(pts) == 0:
        return float("nan")
    a = field_at(field, pts, interpolation)
    return float(np.mean(np.abs(a - ref_values)) / max(np.mean(ref_values), 1e-12))


def field_bias(field, ref_values, pts, interpolation):
    """mean V / mean V_ref - 1 over the points: + is too bright."""
    if len(pts) == 0:
        return float("nan")
    return float(np.mean(field_at(field, pts, interpolation)) / max(np.mean(ref_values), 1e-12) - 1.0)


def optical_depth(core, s, field_scale):
    """The TF's optical depth per field cell at a field scale (core.optical_depth_per_cell)."""
    kw = {k: v for k, v in tf_kwargs(s).items() if k != "color"}
    return core.optical_depth_per_cell(s["volume"], field_scale=field_scale, **kw)


def scene_points(core, s, args, cache, log):
    """The visible surface and interior points of a scene and V_ref there, cached."""
    path = cache / f"{s['name']}-points-{args.reference_directions}.npz"
    if path.exists():
        d = np.load(path)
        return d["surface"], d["interior"], d["ref_surface"], d["ref_interior"]
    points = [sample_points(core, s, a) for a in s["angles"]]
    surface = np.concatenate([p[0] for p in points])
    interior = points[0][1]
    t0 = time.perf_counter()
    ref_surface = reference_values(core, s, surface, args.reference_directions)
    ref_interior = reference_values(core, s, interior, args.reference_directions)
    log(f"  {s['name']}: V_ref at {len(surface)} surface and {len(interior)} interior points in "
        f"{time.perf_counter() - t0:.1f} s")
    cache.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, surface=surface, interior=interior, ref_surface=ref_surface, ref_interior=ref_interior)
    return surface, interior, ref_surface, ref_interior


# ---- the sweep ----------------------------------------------------------------------------------


def set_defaults(core):
    import re

    specs = {x["name"]: x["default"] for x in core.parameter_specs()}
    precision = re.search(r"precision: str = '(\w+)'", core.compute_field.__doc__).group(1)
    DEFAULT.update(lights=int(specs["NumberOfLights"]), field_scale=specs["FieldResolutionScale"], precision=precision,
                   f0=specs["F0"], sampling=core.field_defaults()["sampling"],
                   interpolation=core.render_defaults()["interpolation"])


def configurations(base, quick, presets):
    sweep, joint = (QUICK_SWEEP, QUICK_JOINT) if quick else (SWEEP, JOINT)
    cfgs = {}

    def add(label, knob, **over):
        c = dict(base, **over)
        key = tuple(c[k] for k in CFG_KEYS)
        if key not in cfgs:
            cfgs[key] = dict(c, label=label, knob=knob)

    add("base", "base")
    for knob, values in sweep.items():
        for value in values:
            add(f"{knob}={value:g}" if not isinstance(value, str) else f"{knob}={value}", knob, **{knob: value})
    for lights in joint["lights"]:
        for scale in joint["field_scale"]:
            for sampling in joint["sampling"]:
                add(f"lights={lights},scale={scale:g},{sampling}", "joint", lights=lights, field_scale=scale,
                    sampling=sampling)
    for q in presets:
        add(f"preset {q['name']}", "preset", lights=q["lights"], field_scale=q["field_scale"],
            precision=q["precision"], interpolation=q["interpolation"], sampling=q.get("sampling", base["sampling"]),
            sd=(q["sample_distance"] / 1.0 if q["sample_distance"] > 0 else 0.5))
    # Field-sharing configurations next to each other: each field is computed once.
    return sorted(cfgs.values(), key=lambda c: tuple(str(c[k]) for k in FIELD_KEYS))


def run_scene(core, s, cfgs, args, cache, rows, log):
    size = args.size
    refs = [reference_image(core, s, a, size, args, cache) for a in s["angles"]]
    log(f"  {s['name']}: reference ({REFERENCE}) {sum(r[1] for r in refs):.1f} s for {len(refs)} angles")
    surface, interior, ref_surface, ref_interior = scene_points(core, s, args, cache, log)
    current_key, field = None, None
    for cfg in cfgs:
        fkey = tuple(cfg[k] for k in FIELD_KEYS)
        if fkey != current_key:
            field = compute_field(core, s, fkey, args.field_args)
            current_key = fkey
        row = dict(scene=s["name"], label=cfg["label"], knob=cfg["knob"], **{k: cfg[k] for k in CFG_KEYS},
                   precompute_s=field.seconds, field_bytes=int(field.bytes), field_dims=list(field.dims),
                   field_spacing=list(field.spacing),
                   err_surface=field_error(field, ref_surface, surface, cfg["interpolation"]),
                   err_interior=field_error(field, ref_interior, interior, cfg["interpolation"]),
                   bias_surface=field_bias(field, ref_surface, surface, cfg["interpolation"]),
                   optical_depth=optical_depth(core, s, cfg["field_scale"]))
        metrics, cpu_ms = [], []
        for angle, (ref, _) in zip(s["angles"], refs):
            img, st = render(core, s, field, angle, size, cfg, args.render_args)
            cpu_ms.append(1000 * st["seconds"])
            metrics.append(compare(img, ref))
            if angle == s["angles"][0] or args.keep_images:
                (cache / "images").mkdir(parents=True, exist_ok=True)
                np.save(cache / "images" / f"{s['name']}-{angle[0]:g}-{cfg['label'].replace(' ', '_')}.npy", img)
        row["cpu_ms"] = float(np.mean(cpu_ms))
        row["gpu_ms"] = gpu_ms(core, s, field, s["angles"][0], size, cfg, args) if not args.no_gpu else None
        for key in ("rmse", "psnr", "ssim"):
            row[key] = float(np.mean([m[key] for m in metrics]))
            row[key + "_by_angle"] = [m[key] for m in metrics]
        rows.append(row)
        log(f"    {cfg['label']:<28} pre {row['precompute_s']:6.2f} s  cpu {row['cpu_ms']:7.1f} ms  "
            f"gpu {row['gpu_ms'] or float('nan'):7.1f} ms  PSNR {row['psnr']:5.2f}  SSIM {row['ssim']:.4f}  "
            f"field err surf {row['err_surface']:.3f} int {row['err_interior']:.3f}")
    row = dict(scene=s["name"], label="reference", knob="reference", reference_seconds=sum(r[1] for r in refs),
               precompute_s=float("nan"), field_bytes=0, surface_points=len(surface), interior_points=len(interior),
               mean_vref_surface=float(np.mean(ref_surface)) if len(surface) else float("nan"))
    rows.append(row)


def gpu_ms(core, s, field, angle, size, cfg, args):
    try:
        _, st = render(core, s, field, angle, size, cfg, args.render_args, backend="egl")
    except (RuntimeError, ValueError) as e:
        print(f"bench_tradeoff: GPU path unavailable ({e}); --no-gpu skips it", file=sys.stderr)
        args.no_gpu = True
        return None
    return 1000 * st["seconds"]


def brightness(core, s, args, cache):
    """Mean object luminance per shading mode at exposure 1, the default field, first angle."""
    field = compute_field(core, s, tuple(DEFAULT[k] for k in FIELD_KEYS), args.field_args)
    cfg = dict(DEFAULT)
    angle = s["angles"][0]
    out = {}
    imgs = {}
    for mode in MODES:
        img, _ = render(core, s, field, angle, args.size, cfg, args.render_args, mode=mode, exposure=1.0)
        imgs[mode] = img
    mask = imgs["dvr"][..., 3] > 0.5
    for mode in MODES:
        out[mode] = float(luminance(imgs[mode])[mask].mean()) if mask.any() else float("nan")
    return out, imgs, field


def exposure_check(core, s, field, exposure, args):
    """Brightness ratio to plain DVR and clipped share at the chosen exposure."""
    cfg = dict(DEFAULT)
    angle = s["angles"][0]
    fus, _ = render(core, s, field, angle, args.size, cfg, args.render_args, exposure=exposure)
    dvr, _ = render(core, s, field, angle, args.size, cfg, args.render_args, mode="dvr")
    opaque = dvr[..., 3] > 0.5
    seen = dvr[..., 3] > 1.0 / 255.0
    thin = seen & (dvr[..., 3] < 0.5)
    clip = lambda img, m: float((img[..., :3].max(axis=-1) >= 254.5 / 255)[m].mean()) if m.any() else 0.0
    return dict(ratio=float(luminance(fus)[opaque].mean() / max(luminance(dvr)[opaque].mean(), 1e-9))
                if opaque.any() else float("nan"),
                clipped_fusion=clip(fus, seen), clipped_dvr=clip(dvr, seen),
                clipped_fusion_transparent=clip(fus, thin), clipped_dvr_transparent=clip(dvr, thin),
                transparent_share=float(thin.sum() / max(seen.sum(), 1)))


def artefacts(core, s, args, cache):
    """Ripple of the fused image against the reference image (cached by run_scene), per
    field scale, sampling rule and interpolation (ct-skin, first angle, 72 lights). The
    transmitted term is the same in both renderers, so the ripple is the ambient term's."""
    angle = s["angles"][0]
    refimg, _ = reference_image(core, s, angle, args.size, args, cache)
    out = []
    imgs = {"reference": refimg}
    for scale in (1.0, 0.5, 0.25):
        for sampling in ("slab-entry", "entry-exit-mean"):
            field = compute_field(core, s, (72, scale, "float32", 0.0, sampling), args.field_args)
            for interp in ("idw", "masked-trilinear", "trilinear"):
                if sampling != "slab-entry" and interp != "masked-trilinear":
                    continue
                cfg = dict(DEFAULT, interpolation=interp)
                img, _ = render(core, s, field, angle, args.size, cfg, args.render_args)
                out.append(dict(scene=s["name"], field_scale=scale, sampling=sampling, interpolation=interp,
                                ripple=ripple(img, refimg), precompute_s=field.seconds))
                imgs[(scale, interp) if sampling == "slab-entry" else (scale, interp, sampling)] = img
    return out, imgs


# ---- validation against the reference renderer ---------------------------------------------------


def validate(core, scenes, presets, args, out, cache, log):
    """The converged field (the stand-in), the presets and the former default (field scale
    1/2) against core.render_reference at a small size, first angle of each scene."""
    size, m = args.validate_size, args.validate_directions
    rows = []
    for s in scenes:
        angle = s["angles"][0]
        path = cache / f"{s['name']}-{angle[0]:g}-{angle[1]:g}-{size}-reference-{m}.npz"
        if path.exists():
            d = np.load(path)
            ref, seconds = d["image"], float(d["seconds"])
        else:
            t0 = time.perf_counter()
            ref, _ = core.render_reference(s["volume"], width=size, height=size, azimuth=angle[0], elevation=angle[1],
                                           directions=m, exposure=1.0, sample_distance=REFERENCE_SD_FACTOR * s["h"],
                                           **tf_kwargs(s))
            seconds = time.perf_counter() - t0
            cache.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(path, image=ref, seconds=seconds)
        log(f"  {s['name']}: reference renderer {size}x{size}, M = {m}: {seconds:.0f} s")
        cands = [("converged field (2048 lights, scale 1), step h/4", (2048, 1.0, "float32", 0.0, "slab-entry"),
                  "masked-trilinear", REFERENCE_SD_FACTOR)]
        cands += [(f"preset {q['name']}", (q["lights"], q["field_scale"], q["precision"], 0.0, DEFAULT["sampling"]),
                   q["interpolation"], 0.5) for q in presets]
        for label, fkey, interp, sd in cands:
            field = standin_field(core, s) if fkey[0] == 2048 else compute_field(core, s, fkey, args.field_args)
            img, _ = render(core, s, field, angle, size, dict(interpolation=interp, sd=sd), args.render_args)
            c = compare(img, ref)
            rows.append(dict(scene=s["name"], label=label, size=size, directions=m, reference_seconds=seconds,
                             precompute_s=field.seconds, **c))
            log(f"    {label:<48} PSNR {c['psnr']:5.2f}  SSIM {c['ssim']:.4f}")
    (out / "tradeoff-validation.json").write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def validation_section(out_dir):
    path = pathlib.Path(out_dir) / "tradeoff-validation.json"
    if not path.exists():
        return []
    rows = json.loads(path.read_text())
    out = ["## The stand-in and the presets against the reference renderer", "",
           "`bench/bench_tradeoff.py --validate` (the command in the JSON's rows): core.render_reference at "
           f"{rows[0]['size']}x{rows[0]['size']} with M = {rows[0]['directions']} gather directions, first angle, "
           "against the converged field and the presets rendered the same way. This checks how far the stand-in "
           "ground truth of the tables above is from the image the field approximates.", "",
           "| scene | image | reference s | PSNR dB | SSIM |", "|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scene']} | {r['label']} | {r['reference_seconds']:.0f} | {r['psnr']:.2f} | {r['ssim']:.4f} |")
    return out + [""]


# ---- the report -----------------------------------------------------------------------------------


def pareto(points):
    """Indices of the points (cost, error) no other point beats in both (lower is better)."""
    front = []
    for i, (c, e) in enumerate(points):
        if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for j, (c2, e2) in enumerate(points) if j != i):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def machine_info():
    load = os.getloadavg()
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), cpu)
    except OSError:
        pass
    return dict(cpu=cpu, cores=os.cpu_count(), load_before=list(load), python=sys.version.split()[0],
                platform=platform.platform(), date=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()))


def plot(rows, out_png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = sorted({r["scene"] for r in rows if r["knob"] != "reference"})
    fig, axes = plt.subplots(len(scenes), 2, figsize=(11, 3.2 * len(scenes)), squeeze=False)
    colours = dict(base="k", lights="C0", field_scale="C1", precision="C2", interpolation="C3", sd="C4",
                   f0="C5", joint="C6", preset="C9")
    for i, scene in enumerate(scenes):
        rs = [r for r in rows if r["scene"] == scene and r["knob"] != "reference"]
        for j, (cost, label) in enumerate((("precompute_s", "precompute s"), ("cpu_ms", "frame ms (CPU)"))):
            ax = axes[i][j]
            pts = [(r[cost], 1 - r["ssim"]) for r in rs]
            for r, (c, e) in zip(rs, pts):
                ax.scatter(c, e, color=colours.get(r["knob"], "grey"), s=40 if r["knob"] == "preset" else 18,
                           marker="*" if r["knob"] == "preset" else "o")
            front = pareto(pts)
            ax.plot([pts[k][0] for k in front], [pts[k][1] for k in front], "k--", lw=0.8)
            for k in front:
                ax.annotate(rs[k]["label"], pts[k], fontsize=6, xytext=(3, 3), textcoords="offset points")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(label)
            ax.set_ylabel("1 - SSIM")
            ax.set_title(f"{scene}: error against {label}", fontsize=9)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=k) for k, c in colours.items()]
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def montage(cache, rows, scenes, presets, out_png, artefact_imgs, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [q["name"] for q in presets]
    cols = 1 + 2 * len(names)
    fig, axes = plt.subplots(len(scenes) + (1 if artefact_imgs else 0), cols, figsize=(1.9 * cols, 2.0 * (len(scenes) + 1)),
                             squeeze=False)
    for i, s in enumerate(scenes):
        a = s["angles"][0]
        ref, _ = reference_image(None, s, a, args.size, args, cache)  # cached by run_scene
        axes[i][0].imshow(np.clip(ref[..., :3], 0, 1))
        axes[i][0].set_title(f"{s['name']}: reference", fontsize=7)
        for k, n in enumerate(names):
            p = cache / "images" / f"{s['name']}-{a[0]:g}-preset_{n}.npy"
            if not p.exists():  # the preset equals a sweep point: its label is that point's
                row = next((r for r in rows if r["scene"] == s["name"] and r["knob"] != "reference" and
                            (cache / "images" / f"{s['name']}-{a[0]:g}-{r['label'].replace(' ', '_')}.npy").exists()
                            and matches(r, presets[k])), None)
                p = cache / "images" / f"{s['name']}-{a[0]:g}-{row['label'].replace(' ', '_')}.npy" if row else p
            if not p.exists():
                continue
            img = np.load(p)
            axes[i][1 + k].imshow(np.clip(img[..., :3], 0, 1))
            axes[i][1 + k].set_title(n, fontsize=7)
            d = np.abs(img[..., :3] - ref[..., :3]).mean(axis=-1)
            axes[i][1 + len(names) + k].imshow(np.clip(4 * d, 0, 1), cmap="magma", vmin=0, vmax=1)
            axes[i][1 + len(names) + k].set_title(f"|{n} - ref| x4", fontsize=7)
    if artefact_imgs:
        r = len(scenes)
        keys = ["reference", (1.0, "masked-trilinear"), (0.5, "masked-trilinear"), (0.25, "masked-trilinear"),
                (0.5, "idw"), (0.5, "trilinear"), (0.5, "masked-trilinear", "entry-exit-mean")]
        for k, key in enumerate(keys[:cols]):
            img = artefact_imgs[key]
            axes[r][k].imshow(np.clip(img[..., :3], 0, 1))
            axes[r][k].set_title("ct-skin: " + (key if isinstance(key, str) else f"scale {key[0]:g} " + " ".join(key[1:])),
                                 fontsize=6)
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def matches(row, q):
    return (row["lights"] == q["lights"] and row["field_scale"] == q["field_scale"] and row["precision"] == q["precision"]
            and row["interpolation"] == q["interpolation"] and row["f0"] == 0.0
            and row.get("sampling", DEFAULT["sampling"]) == q.get("sampling", DEFAULT["sampling"])
            and abs(row["sd"] - (0.5 if q["sample_distance"] == 0 else row["sd"])) < 1e-9)


def fmt(x, spec):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def write_report(result, out_md):
    rows, info = result["rows"], result["info"]
    lines = [f"# The speed/accuracy trade study{' (quick run)' if info['quick'] else ''}", "",
             "Written by `bench/bench_tradeoff.py` (command below); every figure here comes from that run.", "",
             f"- Command: `{info['command']}`",
             f"- Machine: {info['machine']['cpu']}, {info['machine']['cores']} cores, load average "
             f"{', '.join(f'{x:.1f}' for x in info['machine']['load_before'])} before and "
             f"{', '.join(f'{x:.1f}' for x in info['load_after'])} after (shared with other jobs: "
             "timings are noisy; compare ratios within this run). GPU path: "
             f"{info.get('gl_renderer') or 'not measured'}.",
             f"- Run time {info['seconds'] / 60:.1f} min, {info['machine']['date']}; images {info['size']}x{info['size']}.",
             f"- Ground truth: `{info['reference']}` ({info['reference_text']}).",
             f"- Base setting the sweep varies around: {info['base']}; extra field arguments "
             f"{info['field_args'] or 'none'}, render arguments {info['render_args'] or 'none'}.",
             "- Error: PSNR and SSIM (scikit-image) over the object's pixels against the ground truth, mean over "
             "the camera angles; field error: mean |V - V_ref| / mean V_ref at visible surface points (accumulated "
             "opacity 0.5 along camera rays) and at random interior voxels of non-zero opacity, V_ref the "
             "reference's own gather at those points (core.reference_transmittance, the same M), V the field "
             "interpolated as the renderer does (Field.at); bias: mean V / mean V_ref - 1. Frame ms: CPU fusion caster (all threads), and the shader "
             "through the headless GL host on EGL (median of 3 draws). Field memory: Field.bytes.", ""]
    notes = ROOT / "bench" / "tradeoff_notes.md"
    if notes.exists():  # the conclusions drawn from the run, kept by hand (re-runs keep them)
        lines += [notes.read_text().rstrip(), ""]
    lines += convergence_section(result)
    lines += knob_section(rows, info["scenes"])
    for scene in info["scenes"]:
        lines += scene_table(rows, scene)
    lines += validation_section(pathlib.Path(out_md).parent)
    model = pathlib.Path(out_md).parent / "tradeoff-error-model.md"
    if model.exists():  # bench/error_model.py's fit and budget check on this run's JSON
        lines += [model.read_text().rstrip(), ""]
    lines += brightness_section(result)
    lines += artefact_section(result)
    lines += presets_section(result)
    pathlib.Path(out_md).write_text("\n".join(lines) + "\n")


def scene_table(rows, scene):
    rs = [r for r in rows if r["scene"] == scene and r["knob"] != "reference"]
    ref = next((r for r in rows if r["scene"] == scene and r["knob"] == "reference"), {})
    pts_pre = [(r["precompute_s"], 1 - r["ssim"]) for r in rs]
    pts_cpu = [(r["cpu_ms"], 1 - r["ssim"]) for r in rs]
    f_pre, f_cpu = set(pareto(pts_pre)), set(pareto(pts_cpu))
    out = [f"## {scene}", "",
           f"Ground truth: {ref.get('reference_seconds', float('nan')):.1f} s for its images (cached runs count the "
           f"first run's time); field errors at {ref.get('surface_points', 0)} visible surface points (mean V_ref "
           f"{ref.get('mean_vref_surface', float('nan')):.3f}) and {ref.get('interior_points', 0)} interior points.", "",
           "| configuration | lights | scale | precision | sampling | interp. | sd/h | F0 | precompute s | field MiB | "
           "CPU ms | GPU ms | field err surface | bias surface | field err interior | RMSE | PSNR dB | SSIM | front |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(rs):
        front = ("P" if i in f_pre else "") + ("F" if i in f_cpu else "")
        out.append(f"| {r['label']} | {r['lights']} | {r['field_scale']:g} | {r['precision']} | {r['sampling']} | "
                   f"{r['interpolation']} | {r['sd']:g} | {r['f0']:g} | {fmt(r['precompute_s'], '.2f')} | "
                   f"{r['field_bytes'] / 2**20:.2f} | {fmt(r['cpu_ms'], '.0f')} | {fmt(r['gpu_ms'], '.0f')} | "
                   f"{fmt(r['err_surface'], '.3f')} | {fmt(r.get('bias_surface'), '+.3f')} | "
                   f"{fmt(r['err_interior'], '.3f')} | {r['rmse']:.4f} | {r['psnr']:.2f} | {r['ssim']:.4f} | {front} |")
    out += ["", "front: P on the Pareto front of error (1 - SSIM) against precompute time, F against CPU frame "
            "time.", ""]
    return out


def convergence_section(result):
    c = result.get("convergence")
    if not c:
        return []
    return ["## The ground truth's own error", "",
            f"The reference at the study's M = {c['directions']} against M = {c['against']} ({c['scene']}, first "
            f"angle, {c['size']}x{c['size']}, object pixels): RMSE {c['rmse']:.2e}, PSNR {c['psnr']:.1f} dB, "
            f"SSIM {c['ssim']:.4f} ({c['seconds']:.0f} s and {c['seconds_against']:.0f} s). Differences from "
            "the ground truth smaller than this are not resolved by the study.", ""]


def knob_section(rows, scenes):
    """Per knob value: PSNR change against the base and cost ratios, per scene."""
    out = ["## What each knob buys", "",
           "Each value against the base setting of the same scene: PSNR change (dB, + is closer to the ground "
           "truth), precompute-time, CPU frame-time and field-memory ratios (x1 = the base's cost).", "",
           "| knob value | " + " | ".join(scenes) + " |", "|---|" + "---|" * len(scenes)]
    base = {r["scene"]: r for r in rows if r["knob"] == "base"}
    labels = []
    for r in rows:
        if r["knob"] not in ("base", "reference", "preset") and r["label"] not in labels:
            labels.append(r["label"])
    for label in labels:
        cells = []
        for scene in scenes:
            r = next((x for x in rows if x["scene"] == scene and x["label"] == label), None)
            b = base.get(scene)
            if r is None or b is None:
                cells.append("-")
                continue
            cells.append(f"{r['psnr'] - b['psnr']:+.1f} dB, pre x{r['precompute_s'] / max(b['precompute_s'], 1e-9):.2g}, "
                         f"frame x{r['cpu_ms'] / max(b['cpu_ms'], 1e-9):.2g}, mem x{r['field_bytes'] / max(b['field_bytes'], 1):.2g}")
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out + [""]


def brightness_section(result):
    b = result.get("brightness", {})
    if not b:
        return []
    out = ["## Brightness and exposure", "",
           "Mean luminance of the object's pixels (plain DVR alpha > 0.5, black background) at exposure 1, default "
           "field, first angle, and its ratio to plain DVR:", "",
           "| scene | " + " | ".join(MODES) + " | fusion / dvr | ambient / dvr | transmitted / dvr |",
           "|---|" + "---|" * (len(MODES) + 3)]
    for scene, m in b.items():
        out.append(f"| {scene} | " + " | ".join(f"{m[k]:.3f}" for k in MODES) + " | "
                   + " | ".join(f"{m[k] / m['dvr']:.2f}" for k in ("fusion", "ambient", "transmitted")) + " |")
    e = result["exposure"]
    out += ["", f"The exposure that equalises the mean brightness of fusion and plain DVR (median over the "
            f"scenes of dvr / fusion) is **{e['measured']:.2f}**. The rule for the default: the largest exposure in "
            f"quarter steps up to that one which clips at most {100 * e['clip_max']:.0f}% of any scene's object "
            f"pixels (alpha > 1/255): **{e['chosen']:g}**. Per candidate exposure:", "",
            "| exposure | scene | fusion / dvr | clipped pixels, fusion | clipped, dvr | transparent pixels "
            "(alpha < 0.5) | clipped there, fusion | clipped there, dvr |", "|---|---|---|---|---|---|---|---|"]
    for ex, per in e["checks"].items():
        for scene, c in per.items():
            out.append(f"| {ex} | {scene} | {c['ratio']:.2f} | {100 * c['clipped_fusion']:.1f}% | "
                       f"{100 * c['clipped_dvr']:.1f}% | {100 * c['transparent_share']:.0f}% | "
                       f"{100 * c['clipped_fusion_transparent']:.1f}% | {100 * c['clipped_dvr_transparent']:.1f}% |")
    return out + [""]


def artefact_section(result):
    a = result.get("artefacts", [])
    if not a:
        return []
    out = ["## Artefacts: ripple of the ambient term", "",
           "RMS of the high-pass difference (image minus its Gaussian blur, 2 px) between the fused image "
           "and the reference image, over the object's pixels, on the scene's first angle (72 lights; the "
           "transmitted term is the same in both, so the ripple is the ambient term's). The "
           "wood-grain contours show up as ripple; the montage's last row shows the images.", "",
           "| scene | field scale | sampling | interpolation | ripple | precompute s |", "|---|---|---|---|---|---|"]
    for r in a:
        out.append(f"| {r['scene']} | {r['field_scale']:g} | {r.get('sampling', '-')} | {r['interpolation']} | "
                   f"{r['ripple']:.4f} | "
                   f"{r['precompute_s']:.2f} |")
    return out + [""]


def presets_section(result):
    out = ["## The quality presets as measured", "",
           "| scene | preset | lights | scale | precision | precompute s | field MiB | CPU ms | GPU ms | PSNR dB | "
           "SSIM | field err surface |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        if r["knob"] == "preset" or (r["knob"] == "base"):
            out.append(f"| {r['scene']} | {r['label']} | {r['lights']} | {r['field_scale']:g} | {r['precision']} | "
                       f"{r['precompute_s']:.2f} | {r['field_bytes'] / 2**20:.1f} | {fmt(r['cpu_ms'], '.0f')} | "
                       f"{fmt(r['gpu_ms'], '.0f')} | {r['psnr']:.2f} | {r['ssim']:.4f} | {r['err_surface']:.3f} |")
    return out + ["", "(A preset equal to the base or to a sweep point appears under that label in the scene "
                  "tables; the base is Balanced.)", ""]


# ---- main ------------------------------------------------------------------------------------------


def parse_kv(items):
    out = {}
    for item in items or []:
        for part in item.split(","):
            k, _, v = part.partition("=")
            try:
                out[k.strip()] = json.loads(v)
            except json.JSONDecodeError:
                out[k.strip()] = v
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--size", type=int, default=None, help="image side (default 96, --quick 64)")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--cache", default=str(ROOT / "out" / "bench-tradeoff"))
    ap.add_argument("--scenes", default="ct-bone,ct-skin,mr,phantom")
    ap.add_argument("--base", action="append", help="KEY=VALUE,...: the setting to vary around")
    ap.add_argument("--field-arg", dest="field_args", action="append", help="KEY=VALUE for compute_field()")
    ap.add_argument("--render-arg", dest="render_args", action="append", help="KEY=VALUE for render()")
    ap.add_argument("--reference-directions", type=int, default=64,
                    help="M of the reference renderer (default 64, its error measured by the convergence check "
                    "against --convergence-directions; the core's default is 512)")
    ap.add_argument("--convergence-directions", type=int, default=512)
    ap.add_argument("--convergence-size", type=int, default=48)
    ap.add_argument("--no-convergence", action="store_true")
    ap.add_argument("--exposure", type=float, default=None, help="the default exposure to check (default: measured)")
    ap.add_argument("--no-gpu", action="store_true")
    ap.add_argument("--keep-images", action="store_true", help="keep every angle's images (default: the first)")
    ap.add_argument("--report", help="rewrite the report from this JSON")
    ap.add_argument("--validate", action="store_true",
                    help="only the check of the stand-in and the presets against core.render_reference")
    ap.add_argument("--validate-size", type=int, default=64)
    ap.add_argument("--validate-directions", type=int, default=64)
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    stem = "tradeoff-quick" if args.quick else "tradeoff"
    if args.report:
        result = json.loads(pathlib.Path(args.report).read_text())
        write_report(result, out / f"{stem}.md")
        return 0
    args.size = args.size or (64 if args.quick else 96)
    args.field_args, args.render_args = parse_kv(args.field_args), parse_kv(args.render_args)
    from shadowless import core

    t0 = time.time()
    info = dict(command="bench/bench_tradeoff.py " + " ".join(sys.argv[1:]), machine=machine_info(), quick=args.quick,
                size=args.size, reference=REFERENCE, field_args=args.field_args, render_args=args.render_args,
                reference_directions=args.reference_directions,
                reference_text="the converged field, 2048 lights, field scale 1, float32, F0 0, through the CPU "
                "fusion caster at sample distance h/4" if REFERENCE == "standin" else
                f"core.render_reference, M = {args.reference_directions} gather directions, camera-ray step h/4, "
                "no field")
    set_defaults(core)
    base = dict(DEFAULT, **parse_kv(args.base))
    info["base"] = base
    presets = core.quality_presets()
    cfgs = configurations(base, args.quick, presets)
    scenes = load_scenes(args.scenes.split(","), args.quick)
    if args.validate:
        out.mkdir(parents=True, exist_ok=True)
        validate(core, scenes, presets, args, out, pathlib.Path(args.cache), lambda m: print(m, flush=True))
        return 0
    info["scenes"] = [s["name"] for s in scenes]
    cache = pathlib.Path(args.cache)
    log = lambda m: print(m, flush=True)
    log(f"bench_tradeoff: {len(cfgs)} configurations x {len(scenes)} scenes, {args.size}x{args.size}, "
        f"load {info['machine']['load_before'][0]:.1f}")
    rows = []
    result = dict(info=info, rows=rows)
    if REFERENCE == "reference" and not args.no_convergence:
        result["convergence"] = convergence(core, scenes[0], args, cache, log)
    b, checks, fields = {}, {}, {}
    for s in scenes:
        log(f"{s['name']}: {s['volume'].shape[::-1]} points, spacing {s['spacing']}")
        b[s["name"]], _, fields[s["name"]] = brightness(core, s, args, cache)
        run_scene(core, s, cfgs, args, cache, rows, log)
    ratios = [m["dvr"] / m["fusion"] for m in b.values() if m["fusion"] > 0]
    measured = float(np.median(ratios))
    # The rule: the largest exposure in quarter steps, up to the one that equalises the
    # mean brightness (the median over the scenes), that clips at most CLIP_MAX of any
    # scene's object pixels.
    candidates = [1.0 + 0.25 * k for k in range(int((measured - 1.0) / 0.25) + 2)]
    for e in candidates:
        checks[e] = {s["name"]: exposure_check(core, s, fields[s["name"]], e, args) for s in scenes}
    ok = [e for e in candidates if all(c["clipped_fusion"] <= CLIP_MAX for c in checks[e].values())]
    chosen = args.exposure if args.exposure is not None else max(ok, default=1.0)
    if chosen not in checks:
        checks[chosen] = {s["name"]: exposure_check(core, s, fields[s["name"]], chosen, args) for s in scenes}
    result["brightness"] = b
    result["exposure"] = dict(measured=measured, chosen=chosen, clip_max=CLIP_MAX,
                              checks={f"{e:g}": c for e, c in sorted(checks.items())})
    artefact_imgs = None
    skin = next((s for s in scenes if s["name"] == "ct-skin"), None)
    if skin is not None:
        result["artefacts"], artefact_imgs = artefacts(core, skin, args, cache)
    if not args.no_gpu:
        info["gl_renderer"] = gl_renderer(core)
    info["seconds"] = time.time() - t0
    info["load_after"] = list(os.getloadavg())
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(result, indent=1, default=float) + "\n")
    plot(rows, out / f"{stem}.png")
    montage(cache, rows, scenes, presets, out / f"{stem}-montage.png", artefact_imgs, args)
    write_report(result, out / f"{stem}.md")
    log(f"wrote {out / (stem + '.md')}, .json, .png, -montage.png in {info['seconds'] / 60:.1f} min")
    return 0


def gl_renderer(core):
    try:
        v = np.zeros((4, 4, 4), np.float32)
        _, st = core.render(v, width=4, height=4, mode="dvr", opacity=[(0, 0), (1, 1)], backend="egl")
        return f"{st.get('gl_renderer')} ({st.get('gl_backend')})"
    except (RuntimeError, ValueError) as e:
        return f"unavailable: {e}"


if __name__ == "__main__":
    sys.exit(main())
