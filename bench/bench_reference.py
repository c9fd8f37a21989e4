#!/usr/bin/env python3
"""Reference-renderer benchmark (not a test): its convergence in M and the converged
field's agreement with it (docs/reference.md).

1. Convergence: images of the reference for M = 8, 16, ..., 4096 directions against the
   M = 4096 image (ambient-only, so that the gather alone is judged; and fusion, whose
   curve is the same: its transmitted term does not depend on M), on a
   soft-ball phantom and on the chest CT downsampled 4x in-plane: RMSE, PSNR, SSIM over
   the object pixels (shadowless.compare) and seconds per image.
2. Agreement: the sweep's converged field (2048 lights, field scale 1) rendered by the
   CPU fusion caster against the reference (M = 512), on the same two volumes, for
   fusion and ambient-only images, plus a 72-light field at scale 1/2 (the defaults).

Writes docs/reference-bench.json, docs/reference-convergence.png and prints the tables.
Timings on a shared machine are noisy: compare ratios within one run only.

Usage:  .venv/bin/python bench/bench_reference.py [--quick] [--ct PATH] [--out docs]
"""
import argparse
import json
import math
import pathlib
import platform
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"


def soft_ball(n=32):
    """A soft ball (radius 0.3 n, edge 0.05 n) with a denser core, float32, spacing 1."""
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32) - (n - 1) / 2.0
    r = np.sqrt(x * x + y * y + z * z)
    v = 0.5 * (1.0 - np.tanh((r - 0.3 * n) / (0.05 * n))) + 0.5 * np.exp(-(r / (0.12 * n)) ** 2)
    opacity = [(0.0, 0.0), (0.1, 0.0), (1.0, 0.3), (1.5, 0.8)]
    color = [(0.0, 0.9, 0.8, 0.7), (1.5, 1.0, 1.0, 1.0)]
    return dict(volume=v.astype(np.float32), spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0),
                opacity=opacity, color=color, view=dict(azimuth=30.0, elevation=20.0), size=48)


def ct_downsampled(core, sio, path, factor=4):
    """The chest CT, every `factor`-th point in-plane (the slices kept), ct-bone."""
    v, sp, org = sio.read_volume(str(path))
    v = np.ascontiguousarray(v[:, ::factor, ::factor])
    sp = (sp[0] * factor, sp[1] * factor, sp[2])
    rng = tuple(core.finite_range(v))
    opacity, color = core.preset("ct-bone", *rng)
    return dict(volume=v, spacing=sp, origin=org, opacity=list(opacity), color=list(color),
                scalar_range=rng, view=dict(azimuth=0.0, elevation=-90.0), size=64)


def tf_of(case):
    keys = ("spacing", "origin", "opacity", "color", "scalar_range")
    return {k: case[k] for k in keys if k in case}


def convergence(core, compare, case, ms, mode, threads):
    kw = dict(width=case["size"], height=case["size"], mode=mode, threads=threads, **case["view"], **tf_of(case))
    images, seconds = {}, {}
    for m in ms:
        t = time.perf_counter()
        images[m], _ = core.render_reference(case["volume"], directions=m, **kw)
        seconds[m] = time.perf_counter() - t
        print(f"    {mode:8s} M = {m:4d}: {seconds[m]:7.2f} s", flush=True)
    truth = images[ms[-1]]
    rows = []
    for m in ms[:-1]:
        r = compare.compare_images(images[m], truth)
        rows.append(dict(directions=m, rmse=r["rmse"], psnr=r["psnr"], ssim=r["ssim"], seconds=seconds[m]))
    return rows, seconds[ms[-1]], images


def agreement(core, compare, case, reference_images, threads):
    """Fields rendered by the CPU caster against the reference (M = 512) images."""
    rows = []
    for lights, scale in ((2048, 1.0), (72, 0.5)):
        t = time.perf_counter()
        field = core.compute_field(case["volume"], lights=lights, field_scale=scale, threads=threads,
                                   **tf_of(case))
        pre = time.perf_counter() - t
        for mode, ref in reference_images.items():
            img, _ = core.render(case["volume"], field=field, width=case["size"], height=case["size"],
                                 mode=mode, threads=threads, **case["view"], **tf_of(case))
            r = compare.compare_images(img, ref)
            rows.append(dict(lights=lights, field_scale=scale, mode=mode, rmse=r["rmse"], psnr=r["psnr"],
                             ssim=r["ssim"], max_abs_diff=r["max_abs_diff"], pixels=r["pixels"],
                             precompute_seconds=pre))
            print(f"    field {lights:4d} lights, scale {scale:g}, {mode:8s}: RMSE {r['rmse']:.4f}, "
                  f"PSNR {r['psnr']:.2f} dB, SSIM {r['ssim']:.4f}", flush=True)
    return rows


def plot(results, path, truth):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for name, res in results.items():
        for mode, rows in res["convergence"].items():
            m = [r["directions"] for r in rows]
            axes[0].loglog(m, [r["rmse"] for r in rows], "o-", label=f"{name}, {mode}")
            axes[1].semilogx(m, [r["psnr"] for r in rows], "o-", label=f"{name}, {mode}")
    m = np.array([8, truth / 2])
    axes[0].loglog(m, 2e-2 * (m / 8.0) ** -1.0, "k:", label="1 / M")
    axes[0].set_xlabel("directions M")
    axes[0].set_ylabel(f"RMSE against M = {truth}")
    axes[1].set_xlabel("directions M")
    axes[1].set_ylabel(f"PSNR against M = {truth} (dB)")
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("Reference renderer: convergence in the number of gather directions")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="M up to 1024, smaller images")
    ap.add_argument("--ct", default=str(DEFAULT_CT))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args()
    from shadowless import compare, core
    from shadowless import io as sio

    ms = [8, 16, 32, 64, 128, 256, 512, 1024] + ([] if args.quick else [2048, 4096])
    cases = {"soft ball 32^3": soft_ball()}
    if pathlib.Path(args.ct).exists():
        cases["chest CT / 4 (128x128x48)"] = ct_downsampled(core, sio, args.ct)
    else:
        print(f"no CT at {args.ct}: phantom only", file=sys.stderr)
    if args.quick:
        for c in cases.values():
            c["size"] //= 2
    results = {}
    for name, case in cases.items():
        print(f"{name}: convergence", flush=True)
        res = dict(size=case["size"], convergence={}, truth_seconds={})
        refs = {}
        for mode in ("ambient", "fusion"):
            rows, truth_s, images = convergence(core, compare, case, ms, mode, args.threads)
            res["convergence"][mode] = rows
            res["truth_seconds"][mode] = truth_s
            refs[mode] = images[512]
        print(f"{name}: agreement with the reference (M = 512)", flush=True)
        res["agreement"] = agreement(core, compare, case, refs, args.threads)
        results[name] = res
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = dict(machine=platform.node(), python=platform.python_version(), quick=args.quick,
                directions=ms, note="timings on a shared machine: ratios within one run only")

    def finite(x):
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: finite(v) for k, v in x.items()}
        if isinstance(x, list):
            return [finite(v) for v in x]
        return x

    (out / "reference-bench.json").write_text(json.dumps(finite(dict(meta=meta, results=results)), indent=2) + "\n")
    plot(results, out / "reference-convergence.png", ms[-1])
    for name, res in results.items():
        print(f"\n{name}, {res['size']}x{res['size']}")
        for mode, rows in res["convergence"].items():
            print(f"  {mode}: " + ", ".join(f"M={r['directions']} {r['rmse']:.2e}" for r in rows))
    print(f"wrote {out / 'reference-bench.json'}, {out / 'reference-convergence.png'}")


if __name__ == "__main__":
    main()
