#!/usr/bin/env python3
"""Precompute benchmark (not a test): ambient-field time and voxel-light updates per second.

Runs every configuration in its own process, so that the peak resident memory it reports
belongs to that configuration alone, and writes docs/bench-precompute.md and
docs/bench-precompute.png. Volumes: the real chest CT (lung1, 512x512x48 int16) and
synthetic CT-like int16 volumes of 128^3 and 256^3. Axes: light count (12, 72, 512),
field scale (1, 1/2, 1/4), precision (float32, float16), plus F0 = 0.04 and 1 thread.

Usage:  .venv/bin/python bench/bench_precompute.py [--quick] [--ct PATH] [--out docs]
"""
import argparse
import json
import os
import pathlib
import platform
import resource
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"


def synthetic(n):
    """An int16 CT-like phantom: air, a soft-tissue body with lungs and a bone shell."""
    import numpy as np

    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32) / (n - 1) - 0.5
    r = np.sqrt(x * x + 1.4 * y * y + 0.6 * z * z)
    v = np.full((n, n, n), -1000.0, np.float32)
    v[r < 0.45] = 40.0
    lung = (np.sqrt((np.abs(x) - 0.18) ** 2 + y * y + 0.5 * z * z) < 0.14)
    v[lung] = -800.0
    v[(r > 0.40) & (r < 0.44)] = 700.0
    return v.astype(np.int16), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)


def _status_kib(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


def reset_peak_rss():
    """Reset the kernel's peak-RSS mark (VmHWM) to the current RSS; return that RSS in KiB.

    Without the reset the peak would still hold the input's load and the phantom's
    temporaries, hiding the precompute's own peak."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)  # return freed heap, so new pages count
    except (OSError, AttributeError):
        pass
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass
    return _status_kib("VmRSS")


def peak_rss_kib():
    return _status_kib("VmHWM") or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def child(cfg):
    import numpy as np
    from shadowless import core
    from shadowless.io import read_volume

    if cfg["volume"] == "lung1":
        volume, spacing, origin = read_volume(cfg["ct"])
    else:
        volume, spacing, origin = synthetic(int(cfg["volume"].split("^")[0]))
    rss0 = reset_peak_rss()
    opacity, color = core.preset("ct-bone", float(volume.min()), float(volume.max()))
    best = None
    for _ in range(cfg["repeats"]):
        t0 = time.perf_counter()
        f = core.compute_field(volume, spacing=spacing, origin=origin, opacity=opacity, color=color,
                               lights=cfg["lights"], field_scale=cfg["scale"], precision=cfg["precision"],
                               f0=cfg["f0"], threads=cfg["threads"])
        wall = time.perf_counter() - t0
        if best is None or f.seconds < best["seconds"]:
            best = {
                "seconds": f.seconds, "wall": wall, "updates": f.voxel_light_updates,
                "dims": list(f.dims), "bytes": f.bytes, "estimate": f.peak_working_bytes,
                "classify": getattr(f, "classify_seconds", float("nan")),
                "sweep": getattr(f, "sweep_seconds", float("nan")),
                "reflect": getattr(f, "reflect_seconds", float("nan")),
            }
        del f
    best["peak_mib"] = (peak_rss_kib() - rss0) / 1024.0
    best["input"] = list(volume.shape[::-1])
    print(json.dumps(best))


def bandwidth_gbs():
    """Streaming copy bandwidth of this machine (numpy, 256 MiB), for the bound analysis."""
    import numpy as np

    a = np.ones(64 * 1024 * 1024, np.float32)
    b = np.empty_like(a)
    best = 1e9
    for _ in range(5):
        t0 = time.perf_counter()
        np.copyto(b, a)
        best = min(best, time.perf_counter() - t0)
    return 2 * a.nbytes / best / 1e9


def configs(quick, ct):
    vols = ["128^3", "256^3"] + (["lung1"] if ct else [])
    out = []
    for vol in vols:
        for scale in (1.0, 0.5, 0.25):
            for lights in (12, 72, 512):
                if quick and (lights == 512 or scale == 1.0 and vol != "128^3"):
                    continue
                out.append(dict(volume=vol, scale=scale, lights=lights, precision="float32", f0=0.0, threads=0))
        out.append(dict(volume=vol, scale=0.5, lights=72, precision="float16", f0=0.0, threads=0))
        out.append(dict(volume=vol, scale=0.5, lights=72, precision="float32", f0=0.04, threads=0))
        out.append(dict(volume=vol, scale=0.5, lights=72, precision="float32", f0=0.0, threads=1))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip 512 lights and full-scale large volumes")
    ap.add_argument("--ct", default=str(DEFAULT_CT), help="the real CT (default: %(default)s)")
    ap.add_argument("--out", default=str(ROOT / "docs"), help="folder for the report and plot")
    ap.add_argument("--repeats", type=int, default=2, help="runs per configuration; the best is kept")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(json.loads(args.child))
        return
    ct = args.ct if os.path.exists(args.ct) else None
    if ct is None:
        print(f"note: {args.ct} not found; run scripts/setup.sh to fetch the CT. Benchmarking synthetic volumes only.")
    rows = []
    header = f"{'volume':8s} {'scale':>5s} {'lights':>6s} {'prec':>7s} {'F0':>4s} {'thr':>3s} {'field dims':>14s} " \
             f"{'seconds':>8s} {'classify':>8s} {'reflect':>8s} {'updates/s':>10s} {'field MiB':>9s} {'peak MiB':>8s} {'est MiB':>7s}"
    print(header)
    for cfg in configs(args.quick, ct):
        cfg.update(ct=ct, repeats=args.repeats)
        out = subprocess.run([sys.executable, __file__, "--child", json.dumps(cfg)], capture_output=True, text=True)
        if out.returncode != 0:
            print(f"{cfg['volume']} failed: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode}")
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        r.update(cfg)
        r["ups"] = r["updates"] / r["seconds"]
        rows.append(r)
        print(f"{r['volume']:8s} {r['scale']:5.2f} {r['lights']:6d} {r['precision']:>7s} {r['f0']:4.2f} "
              f"{r['threads'] or os.cpu_count():3d} {'x'.join(map(str, r['dims'])):>14s} {r['seconds']:8.3f} "
              f"{r['classify']:8.3f} {r['reflect']:8.3f} {r['ups']:10.3g} {r['bytes'] / 2**20:9.1f} {r['peak_mib']:8.0f} "
              f"{r['estimate'] / 2**20:7.0f}",
              flush=True)
    bw = bandwidth_gbs()
    write_report(rows, bw, pathlib.Path(args.out), args)


def bound_analysis(rows, bw):
    """Split the time into classification and sweep, and relate the sweep to memory traffic."""
    def find(vol, threads, f0=0.0):
        for r in rows:
            if (r["volume"], r["scale"], r["lights"], r["precision"], r["f0"], r["threads"]) == \
                    (vol, 0.5, 72, "float32", f0, threads):
                return r
        return None

    out = []
    for vol in ("lung1", "256^3"):
        two, one, refl = find(vol, 0), find(vol, 1), find(vol, 0, 0.04)
        if not (two and one):
            continue
        s2 = two["updates"] / (two["seconds"] - two["classify"])
        s1 = one["updates"] / (one["seconds"] - one["classify"])
        out.append(
            f"- {vol}, scale 1/2, 72 lights: classification takes {two['classify']:.3f} s of {two['seconds']:.3f} s "
            f"({100 * two['classify'] / two['seconds']:.0f}%; it interpolates 8 sub-samples per cell and is "
            f"independent of the light count). The sweep alone runs at {s1:.3g} updates/s on 1 thread and "
            f"{s2:.3g} on {os.cpu_count()}, a {s2 / s1:.2f}x scaling.")
        if refl:
            out.append(f"  With F0 = 0.04 the reflection pass adds {refl['reflect']:.2f} s of ray tracing and "
                       f"{refl['seconds'] - refl['reflect'] - two['seconds']:.2f} s of spawning to the sweep.")
    rate = max((r["updates"] / (r["seconds"] - r["classify"]) for r in rows
                if r["f0"] == 0 and r["threads"] == 0 and r["precision"] == "float32"), default=0.0)
    out.append(
        f"- The sweep kernel does about 25 floating-point operations per update (a 2x2 stencil, a 7-term "
        f"exponential, the accumulation) and moves about 8 bytes (one transmittance value read, one written; "
        f"the medium and accumulator rows stay in L1 across the lights of a group). At its best measured rate "
        f"here, {rate:.3g} updates/s, that is about {rate * 8 / 1e9:.0f} GB/s against the {bw:.1f} GB/s "
        f"streaming copy measured in the same run: the transmittance rows of a "
        f"group (2 x 12 lights x one slice) exceed L2, so the two threads share the L3/memory path, which is "
        f"why two threads give well under 2x. Arithmetic ({rate * 25 / 1e9:.0f} GFLOP/s of AVX2 single "
        f"precision) is not the limit.")
    return out


def write_report(rows, bw, out, args):
    out.mkdir(parents=True, exist_ok=True)
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    lines = [
        "# Ambient-field precompute benchmark",
        "",
        f"Produced by `bench/bench_precompute.py{' --quick' if args.quick else ''}` on {os.cpu_count()} cores ({cpu}); "
        f"best of {args.repeats} runs per row, each configuration in its own process. TF: the ct-bone preset. "
        "Seconds are the whole precompute (classification, sweep, reflections, normalisation); "
        "updates/s = field cells x lights / seconds; peak MiB is the process's peak resident memory "
        "during the precompute above its resident memory before it (heap trimmed, VmHWM reset through "
        "clear_refs), estimate MiB the core's own bound that the memory limit checks.",
        "",
        "| volume | field scale | lights | precision | F0 | threads | field dims | seconds | classify s | reflect s | voxel-light updates/s | field MiB | peak MiB | estimate MiB |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['volume']} | {r['scale']:g} | {r['lights']} | {r['precision']} | {r['f0']:g} | "
                     f"{r['threads'] or os.cpu_count()} | {'x'.join(map(str, r['dims']))} | {r['seconds']:.3f} | "
                     f"{r['classify']:.3f} | {r['reflect']:.3f} | {r['ups']:.3g} | {r['bytes'] / 2**20:.1f} | {r['peak_mib']:.0f} | "
                     f"{r['estimate'] / 2**20:.0f} |")
    lines += ["", f"Streaming copy bandwidth measured in the same run (numpy, 256 MiB): {bw:.1f} GB/s.", ""]
    main_rows = [r for r in rows if r["threads"] == 0 and r["f0"] == 0 and r["precision"] == "float32"]
    if main_rows:
        best = max(main_rows, key=lambda r: r["ups"])
        lines.append(f"Fastest row: {best['ups']:.3g} updates/s ({best['volume']}, scale {best['scale']:g}, "
                     f"{best['lights']} lights).")
    lines += ["", "## What bounds it", ""] + bound_analysis(rows, bw)
    plot = out / "bench-precompute.png"
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for vol in sorted({r["volume"] for r in rows}):
            for scale in (1.0, 0.5, 0.25):
                pts = sorted((r["lights"], r["seconds"], r["ups"]) for r in main_rows
                             if r["volume"] == vol and r["scale"] == scale)
                if pts:
                    ax[0].plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"{vol} scale {scale:g}")
                    ax[1].plot([p[0] for p in pts], [p[2] for p in pts], "o-", label=f"{vol} scale {scale:g}")
        for a, t in zip(ax, ("precompute seconds", "voxel-light updates / s")):
            a.set_xscale("log")
            a.set_yscale("log")
            a.set_xlabel("lights")
            a.set_title(t)
            a.grid(True, which="both", alpha=0.3)
        ax[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(plot, dpi=110)
        lines += ["", f"![precompute time and throughput against the light count]({plot.name})"]
    except ImportError:
        lines += ["", "(matplotlib not installed: no plot)"]
    doc = out / "bench-precompute.md"
    # Keep the section bench/bench_crop.py writes between its markers.
    begin, end = "<!-- field-crop: bench/bench_crop.py -->", "<!-- /field-crop -->"
    old = doc.read_text() if doc.exists() else ""
    if begin in old and end in old:
        lines += ["", old[old.index(begin):old.index(end) + len(end)]]
    doc.write_text("\n".join(lines) + "\n")
    print(f"wrote {out / 'bench-precompute.md'}")


if __name__ == "__main__":
    main()
