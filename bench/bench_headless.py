#!/usr/bin/env python3
"""Headless EGL window against VTK's X window on Xvfb: frame time and image of the mapper.

The same scene (vtkAmbientFieldVolumeMapper, FUSION, the lung1 CT with ct-bone, 512x512,
the camera orbiting 3 degrees per frame, the field precomputed once before timing) is
rendered in alternating child processes: EGL (DISPLAY unset: vtkHeadlessEGLRenderWindow)
and X (xvfb-run with SHADOWLESS_EGL=0: vtkXOpenGLRenderWindow), ROUNDS times each, so
drift of the machine shows up in both. A frame is Render() + WaitForCompletion(). Also
compares the first frame's pixels between the two windows. Without a GPU both run Mesa
llvmpipe: the claim tested is "EGL costs nothing over X", as a ratio measured side by side.

Usage:  .venv/bin/python bench/bench_headless.py [--quick] [--ct PATH] [--out docs]
Writes OUT/bench-headless{,-quick}.md and .json. About 1 minute on 2 cores; --quick
(256x256, the 128^3 phantom, 2 rounds of 4 frames) about 20 s.
"""
import argparse
import json
import os
import pathlib
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"
XVFB = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 -noreset"]

CHILD = r"""
import json, statistics, sys, time
import numpy as np
import shadowless
from shadowless import core, io as sio, scene
from vtkmodules.vtkRenderingCore import vtkVolume

cfg = json.loads(sys.argv[1])
if cfg["volume"] == "lung1":
    vol, spacing, origin = sio.read_volume(cfg["ct"])
else:
    n = int(cfg["volume"].split("^")[0])
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = (n - 1) / 2
    vol = (1200.0 * (np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) < 0.4 * n) - 1000.0).astype(np.int16)
    spacing, origin = (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)
lo, hi = core.finite_range(vol)
opacity, color = core.preset("ct-bone", lo, hi)
mapper = shadowless.vtkAmbientFieldVolumeMapper()
mapper.SetInputData(scene.image_data(vol, spacing, origin))
volume = vtkVolume()
volume.SetMapper(mapper)
volume.SetProperty(scene.volume_property(opacity, color))
window, renderer = scene.offscreen_window(cfg["size"], cfg["size"])
renderer.AddVolume(volume)
scene.frame_camera(renderer, volume.GetBounds(), azimuth=0.0, elevation=-90.0)
window.Render()                      # precompute + first frame (upload, shader compile)
window.WaitForCompletion()
first = scene.read_rgba(window)
np.save(cfg["image"], (first * 255.0 + 0.5).astype(np.uint8))
times = []
cam = renderer.GetActiveCamera()
for _ in range(cfg["frames"]):
    cam.Azimuth(3.0)
    t0 = time.perf_counter()
    window.Render()
    window.WaitForCompletion()
    times.append(1000.0 * (time.perf_counter() - t0))
print(json.dumps({"window": window.GetClassName(), "frames_ms": times,
                  "precomputes": mapper.GetPrecomputeCount(),
                  "context": window.GetContextDescription() if hasattr(window, "GetContextDescription") else ""}))
"""


def run_child(kind, cfg):
    env = os.environ.copy()
    env["MESA_SHADER_CACHE_DISABLE"] = "true"
    if kind == "egl":
        env.pop("DISPLAY", None)
        env.pop("SHADOWLESS_EGL", None)
        prefix = []
    else:
        env["SHADOWLESS_EGL"] = "0"
        prefix = [] if env.get("DISPLAY") else XVFB
    r = subprocess.run([*prefix, sys.executable, "-c", CHILD, json.dumps(cfg)], env=env,
                       capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        sys.exit(f"bench_headless.py: the {kind} run failed (rc {r.returncode}):\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="256x256, 128^3 phantom, 2 rounds x 4 frames")
    ap.add_argument("--ct", default=str(DEFAULT_CT))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--rounds", type=int, help="alternating EGL/X rounds (default 3; quick 2)")
    ap.add_argument("--frames", type=int, help="timed frames per round (default 8; quick 4)")
    args = ap.parse_args()
    if not shutil.which("xvfb-run") and not os.environ.get("DISPLAY"):
        sys.exit("bench_headless.py: the X side needs xvfb-run (apt-get install xvfb xauth)")
    rounds = args.rounds or (2 if args.quick else 3)
    frames = args.frames or (4 if args.quick else 8)
    size = 256 if args.quick else 512
    volume = "128^3" if args.quick else "lung1"
    import numpy as np

    results = {"egl": [], "x": []}
    with tempfile.TemporaryDirectory() as tmp:
        images = {}
        for r in range(rounds):
            for kind in ("egl", "x"):
                cfg = dict(volume=volume, ct=args.ct, size=size, frames=frames,
                           image=os.path.join(tmp, f"{kind}{r}.npy"))
                out = run_child(kind, cfg)
                results[kind].append(out)
                images.setdefault(kind, np.load(cfg["image"]).astype(np.int32))
                print(f"round {r + 1} {kind:3s} {out['window']:28s} median "
                      f"{statistics.median(out['frames_ms']):8.1f} ms", flush=True)
        diff = np.abs(images["egl"] - images["x"])
    med = {k: statistics.median([t for o in v for t in o["frames_ms"]]) for k, v in results.items()}
    ratio = med["egl"] / med["x"]
    report = dict(volume=volume, size=size, rounds=rounds, frames=frames, median_ms=med,
                  egl_over_x=ratio, max_pixel_diff=int(diff.max()),
                  mean_pixel_diff=float(diff.mean()), machine=platform.processor() or platform.machine(),
                  cores=os.cpu_count(), context=results["egl"][0]["context"], runs=results)
    print(f"median frame: EGL {med['egl']:.1f} ms, X {med['x']:.1f} ms, EGL/X {ratio:.3f}; "
          f"first-frame pixels: max |diff| {diff.max()}, mean {diff.mean():.4f} (of 255)")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench-headless-quick" if args.quick else "bench-headless"
    (out / f"{stem}.json").write_text(json.dumps(report, indent=1))
    lines = [
        "# Headless EGL window against the X window (Xvfb): the mapper's frame time",
        "",
        f"`.venv/bin/python bench/bench_headless.py{' --quick' if args.quick else ''}`: "
        f"vtkAmbientFieldVolumeMapper, FUSION, {volume} with ct-bone, {size}x{size}, camera "
        f"orbiting 3 degrees per frame, {rounds} alternating rounds of {frames} frames per window "
        f"(each round a fresh process), frame = Render() + WaitForCompletion(). "
        f"{os.cpu_count()} cores, no GPU: both windows run Mesa llvmpipe, so only the ratio means anything.",
        "",
        f"EGL context: {report['context']}",
        "",
        "| window | median frame (ms) | per-round medians (ms) |",
        "|---|---|---|",
    ]
    for k, name in (("egl", "vtkHeadlessEGLRenderWindow (no X)"), ("x", "vtkXOpenGLRenderWindow on Xvfb")):
        per = ", ".join(f"{statistics.median(o['frames_ms']):.1f}" for o in results[k])
        lines.append(f"| {name} | {med[k]:.1f} | {per} |")
    lines += ["", f"EGL / X = **{ratio:.3f}**. First frames' pixels: max |difference| "
              f"{diff.max()} of 255, mean {diff.mean():.4f}.", ""]
    (out / f"{stem}.md").write_text("\n".join(lines))
    print(f"wrote {out / (stem + '.md')} and .json")


if __name__ == "__main__":
    main()
