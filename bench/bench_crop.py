#!/usr/bin/env python3
"""The field's crop (docs/core.md, "The field's crop"): precompute time and memory of the
whole grid against the crop, per preset, side by side in one run, with VTK's own unshaded
ray caster frame (vtkGPUVolumeRayCastMapper, 512x512) for the ratio.

Each precompute runs in its own process (its peak resident memory is its own), best of
--repeats; the rows of a volume and preset alternate whole, crop, whole, crop... so that
load from other processes hits both alike. Defaults: the CT (lung1) and the 256^3 phantom
of bench_precompute.py, presets ct-bone and ct-skin, field scale 1/2, 72 lights, float32.
Writes the section between the "field-crop" markers of OUT/bench-precompute.md (made when
missing) and OUT/bench-precompute-crop.json.

Usage:  .venv/bin/python bench/bench_crop.py [--ct PATH] [--volumes lung1 256^3] [--out docs]
"""
import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import bench_precompute as bp  # noqa: E402  (its phantom, its peak-RSS reset)

ROOT = pathlib.Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- field-crop: bench/bench_crop.py -->", "<!-- /field-crop -->"


def load(cfg):
    from shadowless.io import read_volume

    if cfg["volume"] == "lung1":
        return read_volume(cfg["ct"])
    return bp.synthetic(int(cfg["volume"].split("^")[0]))


def child_field(cfg):
    from shadowless import core

    volume, spacing, origin = load(cfg)
    rss0 = bp.reset_peak_rss()
    opacity, color = core.preset(cfg["preset"], *core.finite_range(volume))
    best = None
    for _ in range(cfg["repeats"]):
        f = core.compute_field(volume, spacing=spacing, origin=origin, opacity=opacity, color=color,
                               lights=cfg["lights"], field_scale=cfg["scale"], crop=cfg["crop"])
        if best is None or f.seconds < best["seconds"]:
            best = dict(seconds=f.seconds, classify=f.classify_seconds, sweep=f.sweep_seconds,
                        dims=list(f.dims), whole_dims=list(f.whole_dims), bytes=f.bytes,
                        estimate=f.peak_working_bytes, updates=f.voxel_light_updates)
        del f
    best["peak_mib"] = (bp.peak_rss_kib() - rss0) / 1024.0
    return best


def child_vtk(cfg):
    """Median ms of VTK's unshaded ray caster frame (bench_frame.py's configuration)."""
    import bench_frame as bf
    from shadowless import core, scene

    volume, spacing, origin = load(cfg)
    window = scene.offscreen_window(cfg["size"], cfg["size"])
    args = argparse.Namespace(warmup=2, frames=cfg["frames"], sequential=False)
    b = bf.Bench(cfg["volume"], volume, spacing, origin, args, window)
    b.opacity, b.color = core.preset(cfg["preset"], *core.finite_range(volume))
    row = b.run(["vtk-unshaded"])[0]
    return dict(vtk_ms=row["median_ms"], gl=bf.gl_renderer_string(window[0]))


def run_child(kind, cfg):
    out = subprocess.run([sys.executable, __file__, "--child", kind, json.dumps(cfg)], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{kind} {cfg}: {out.stderr.strip()[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(args):
    rows = []
    for vol in args.volumes:
        for preset in args.presets:
            base = dict(volume=vol, preset=preset, ct=args.ct, lights=args.lights, scale=args.scale,
                        repeats=1, size=args.size, frames=args.frames)
            runs = {False: [], True: []}
            for _ in range(args.repeats):
                for crop in (False, True):
                    runs[crop].append(run_child("field", dict(base, crop=crop)))
            vtk = run_child("vtk", base)
            for crop in (False, True):
                r = min(runs[crop], key=lambda x: x["seconds"])
                r["peak_mib"] = min(x["peak_mib"] for x in runs[crop])
                r.update(volume=vol, preset=preset, crop=crop, vtk_ms=vtk["vtk_ms"], gl=vtk["gl"])
                rows.append(r)
                print(f"{vol:6s} {preset:8s} {'crop' if crop else 'whole':5s} {'x'.join(map(str, r['dims'])):>12s} "
                      f"{r['seconds']:7.3f} s (classify {r['classify']:.3f}) {r['bytes'] / 2**20:7.1f} MiB field "
                      f"{r['peak_mib']:6.0f} MiB peak {r['estimate'] / 2**20:6.0f} MiB est; VTK frame {vtk['vtk_ms']:.0f} ms",
                      flush=True)
    return rows


def section(rows, args, info):
    L = [BEGIN, "", "## The field's crop (before / after)", "",
         f"`bench/bench_crop.py` ({info['cores']} cores, {info['cpu']}; load average {info['load'][0]:.1f} at the "
         f"start, {info['load'][1]:.1f} at the end; {info['seconds']:.0f} s): field scale {args.scale:g}, "
         f"{args.lights} lights, float32, F0 0; each precompute in its own process, best of {args.repeats} "
         "(whole and crop alternating), peak MiB as above; VTK = the median "
         f"{args.size}x{args.size} frame of VTK's unshaded ray caster (vtkGPUVolumeRayCastMapper, bench_frame.py's "
         f"configuration, {args.frames} frames, {rows[0]['gl'] if rows else ''}) in the same run, the precompute "
         "time over it in the last column. Timings on a shared machine: compare the ratios, not the times. "
         "`compute_field` crops by default since this section was added; the main table above is the whole "
         "grid's unless re-run.", "",
         "| volume | preset | field | field dims (of whole) | cells kept | precompute s | classify s | "
         "field MiB | peak MiB | estimate MiB | VTK frame ms | precompute / VTK frame |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        kept = 1.0
        for d, w in zip(r["dims"], r["whole_dims"]):
            kept *= d / w
        L.append(f"| {r['volume']} | {r['preset']} | {'crop' if r['crop'] else 'whole'} | "
                 f"{'x'.join(map(str, r['dims']))} ({'x'.join(map(str, r['whole_dims']))}) | {100 * kept:.0f}% | "
                 f"{r['seconds']:.3f} | {r['classify']:.3f} | {r['bytes'] / 2**20:.1f} | {r['peak_mib']:.0f} | "
                 f"{r['estimate'] / 2**20:.0f} | {r['vtk_ms']:.0f} | {1e3 * r['seconds'] / r['vtk_ms']:.2f} |")
    L.append("")
    for vol in args.volumes:
        for preset in args.presets:
            w = next((r for r in rows if (r["volume"], r["preset"], r["crop"]) == (vol, preset, False)), None)
            c = next((r for r in rows if (r["volume"], r["preset"], r["crop"]) == (vol, preset, True)), None)
            if w and c:
                L.append(f"- {vol}, {preset}: the crop takes {c['seconds'] / w['seconds']:.2f}x the whole grid's "
                         f"precompute time, {c['bytes'] / w['bytes']:.2f}x its field memory and "
                         f"{c['peak_mib'] / max(w['peak_mib'], 1e-9):.2f}x its peak memory.")
    L += ["", END]
    return L


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ct", default=str(bp.DEFAULT_CT))
    ap.add_argument("--volumes", nargs="+", default=["lung1", "256^3"])
    ap.add_argument("--presets", nargs="+", default=["ct-bone", "ct-skin"])
    ap.add_argument("--lights", type=int, default=72)
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--report", metavar="JSON", help="only rewrite the section from a previous run's JSON")
    args = ap.parse_args()
    if args.child:
        kind, cfg = args.child[0], json.loads(args.child[1])
        print(json.dumps(child_field(cfg) if kind == "field" else child_vtk(cfg)))
        return
    from shadowless import scene

    try:
        if not args.report:
            scene.require_display()
    except scene.NoDisplayError as e:
        if os.environ.get("DISPLAY", "").strip() or not shutil.which("xvfb-run"):
            sys.exit(f"bench_crop.py: {e}")
        os.execvp("xvfb-run", ["xvfb-run", "-a", sys.executable, *sys.argv])
    if "lung1" in args.volumes and not os.path.exists(args.ct):
        sys.exit(f"bench_crop.py: {args.ct} not found (scripts/setup.sh fetches it)")
    out = pathlib.Path(args.out)
    if args.report:
        saved = json.loads(pathlib.Path(args.report).read_text())
        rows, info = saved["rows"], saved["info"]
    else:
        t0, load0 = time.perf_counter(), os.getloadavg()[0]
        rows = measure(args)
        info = dict(cores=os.cpu_count(), cpu=bp.platform.processor() or "", seconds=time.perf_counter() - t0,
                    load=(load0, os.getloadavg()[0]))
        try:
            info["cpu"] = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo")
                               if l.startswith("model name"))
        except (OSError, StopIteration):
            pass
        (out / "bench-precompute-crop.json").write_text(json.dumps(dict(rows=rows, info=info), indent=1) + "\n")
    doc = out / "bench-precompute.md"
    text = doc.read_text() if doc.exists() else "# Ambient-field precompute benchmark\n"
    new = "\n".join(section(rows, args, info))
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + new + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n" + new + "\n"
    doc.write_text(text)
    print(f"wrote {doc} and {out / 'bench-precompute-crop.json'}")


if __name__ == "__main__":
    main()
