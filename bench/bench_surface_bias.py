#!/usr/bin/env python3
"""Surface-bias benchmark (not a test): the ambient field's error where the viewer reads it.

For each volume and transfer function it runs build/bin/shadowless-surface-bias (C++,
Testing/Core/SurfaceBias.h), which draws fixed probe points once — random points in the
tissue and the compositing-weighted samples of the pixels of several views — computes a
field-free ground truth there (the mean over M Fibonacci directions of the exact
transmittance to the volume's box), then precomputes the field for every field scale and
sampling rule and reports its relative L2 error and brightness ratio against that truth
in the tissue ("interior") and per pixel ("visible"), with the precompute time and the
field's memory. Writes docs/bench-surface-bias.md and .json.

Usage:  .venv/bin/python bench/bench_surface_bias.py [--quick] [--out docs]
"""
import argparse
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / ".cache" / "data"
TOOL = ROOT / "build" / "bin" / "shadowless-surface-bias"

#: The cases: volume, the opacity nodes (per mm), what the case shows.
CASES = [
    ("brain1", "mr-opaque", "0:0,250:0,400:0.4,1200:0.8,3057:0.8",
     "MR head, opaque TF (0.4 to 0.8 per mm): penetration depth below one default cell",
     dict(pixels=24, points=500, directions=128, ripple_view="0:0")),
    ("lung1", "ct-bone", "-1024:0,150:0,300:0.15,700:0.6,3071:0.9",
     "chest CT, the ct-bone preset (soft bone)",
     dict(pixels=16, points=400, directions=96, ripple_view="0:-90")),
    ("lung1", "ct-skin", "-1024:0,-600:0,-400:0.1,-100:0.6,3071:0.6",
     "chest CT, the ct-skin preset (the wood-grain case)",
     dict(pixels=16, points=400, directions=96, ripple_view="0:-90")),
]
SAMPLINGS = ["slab-entry", "cell-centre"]
SCALES = ["1", "0.5", "0.25"]
VIEWS = "0:0,90:0,0:-90,45:30"


def load(name):
    """The volume's scalars in file order (x fastest) and spacing, read with SimpleITK:
    shadowless.io refuses brain1, whose space directions are a reflection, and a mirror
    changes nothing measured here (the views are in data coordinates)."""
    import SimpleITK as sitk

    image = sitk.ReadImage(str(DATA / f"{name}_image.nrrd"))
    return sitk.GetArrayFromImage(image), image.GetSpacing()


def run_case(volume, case, args, tmp):
    values, spacing = volume
    opacity, size = case[2], dict(case[4])
    if args.quick:
        size.update(pixels=12, points=150, directions=64)
    raw = pathlib.Path(tmp) / "volume.raw"
    values.astype("<i2").tofile(raw)
    nz, ny, nx = values.shape
    cmd = [str(TOOL), "--raw", str(raw), "--type", "int16", "--dims", f"{nx},{ny},{nz}",
           "--spacing", ",".join(f"{s:.9g}" for s in spacing), "--opacity", opacity,
           "--scales", ",".join(args.scales), "--samplings", ",".join(args.samplings),
           "--pixels", str(size["pixels"]), "--points", str(size["points"]),
           "--directions", str(size["directions"]), "--views", VIEWS,
           "--ripple-view", size["ripple_view"], "--ripple-pixels", "192"]
    print(" ".join(cmd), file=sys.stderr)
    t0 = time.time()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    sys.stderr.write(out.stderr)
    rows = [json.loads(line) for line in out.stdout.splitlines() if line.strip()]
    return rows, time.time() - t0


def report(results, args):
    lines = ["# Surface bias of the ambient field",
             "",
             "The field's error against a field-free ground truth (the mean over M Fibonacci "
             "directions of the exact transmittance from the point to the volume's box, marched "
             "at half the smallest data spacing), in the tissue (random points with opacity > 0) "
             "and at the points the viewer sees (per pixel, the compositing-weighted mean over "
             f"its samples, from each of the views {VIEWS} (azimuth:elevation, data coordinates)). "
             "Relative L2 and the brightness ratio field / truth; ripple: the RMS of field / truth "
             "about its 9-pixel moving average along the middle row of 192 pixels of the ripple "
             "view (contours). The sizes and the command of each case are in its heading. See "
             "docs/core.md, \"The surface bias\".",
             "",
             "```bash",
             ".venv/bin/python bench/bench_surface_bias.py" + (" --quick" if args.quick else ""),
             "```",
             "",
             ("Written with --from-json from the JSON lines of runs of build/bin/shadowless-surface-bias "
              "with the sizes below (the commands: docs/core.md, \"The surface bias\"); a '-' ripple "
              "was not measured." if args.from_json else ""),
             "",
             f"Machine: {platform.node()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} when written "
             "(timings are noisy: compare ratios within one run).",
             ""]
    by_name = {c[1]: c for c in CASES}
    for name, rows in results.items():
        case = by_name[name]
        lines += [f"## {case[1]} on {case[0]}: {case[3]}", "", f"Sizes: {case[4]}", "",
                  "| scale | sampling | visible L2 | visible ratio | tissue L2 | tissue ratio | ripple | precompute s | field MiB |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['scale']} | {r['sampling']} | {100 * r['visible']['relative_l2']:.1f}% | "
                         f"{r['visible']['ratio']:.3f} | {100 * r['interior']['relative_l2']:.1f}% | "
                         f"{r['interior']['ratio']:.3f} | "
                         + (f"{100 * r['ripple']:.1f}%" if "ripple" in r else "-") + " | "
                         f"{r['precompute_seconds']:.2f} | {r['field_bytes'] / 2**20:.1f} |")
        lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer points, pixels and directions")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--samplings", nargs="+", default=SAMPLINGS)
    ap.add_argument("--cases", nargs="+", default=[c[1] for c in CASES])
    ap.add_argument("--scales", nargs="+", default=SCALES)
    ap.add_argument("--from-json", nargs="+", metavar="CASE=FILE",
                    help="write the report from the tool's JSON lines of earlier runs instead "
                    "(CASE: mr-opaque, ct-bone or ct-skin)")
    args = ap.parse_args()
    if args.from_json:
        results = {}
        for item in args.from_json:
            name, path = item.split("=", 1)
            results[name] = [json.loads(line) for line in open(path) if line.strip()]
        pathlib.Path(args.out, "bench-surface-bias.md").write_text(report(results, args) + "\n")
        pathlib.Path(args.out, "bench-surface-bias.json").write_text(json.dumps(results, indent=1) + "\n")
        return
    if not TOOL.exists():
        sys.exit(f"{TOOL} is missing: build the project first (cmake --build build)")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        loaded = {}
        for case in CASES:
            if case[1] not in args.cases:
                continue
            if case[0] not in loaded:
                loaded[case[0]] = load(case[0])
            rows, seconds = run_case(loaded[case[0]], case, args, tmp)
            print(f"{case[1]} on {case[0]}: {seconds:.0f} s", file=sys.stderr)
            for r in rows:
                print(json.dumps(r))
            results[case[1]] = rows
    out = pathlib.Path(args.out)
    (out / "bench-surface-bias.md").write_text(report(results, args) + "\n")
    (out / "bench-surface-bias.json").write_text(json.dumps(
        results, indent=1) + "\n")


if __name__ == "__main__":
    main()
