#!/usr/bin/env python3
"""Gradient opacity benchmark (not a test): what a gradient opacity costs the precompute.

The field's classification holds one gradient opacity factor per data point when the
transfer function has a gradient opacity (docs/core.md, "Gradient opacity"): VTK's
gradient at every point, then one more interpolated value per sub-sample. This computes
the chest CT's field (ct-bone preset, the default field scale) without a gradient opacity,
with one that is 1 everywhere (which must cost nothing: no factor volume is made) and with
uCT-Skull's gradient opacity from 3D Slicer's presets, and prints the precompute, its
classification step and the memory estimate of each, best of --repeats runs, interleaved.

Timings on the project's 2-core machines are shared with other jobs: compare the rows of
one run, not absolute times.

Usage:  .venv/bin/python bench/bench_gradient_opacity.py [--ct PATH] [--repeats 2]
"""
import argparse
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ct", default=str(DEFAULT_CT))
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--lights", type=int, default=72)
    args = ap.parse_args()

    from shadowless import core, tfpresets
    from shadowless.io import read_volume

    volume, spacing, origin = read_volume(args.ct)
    lo, hi = float(volume.min()), float(volume.max())
    opacity, color = core.preset("ct-bone", lo, hi)
    skull = tfpresets.resolve(core, "uCT-Skull", lo, hi).gradient_opacity
    cases = {"none": None, "1 everywhere": [(0.0, 1.0), (255.0, 1.0)], "uCT-Skull's": skull}
    best = {}
    for _ in range(args.repeats):
        for name, gradient in cases.items():
            f = core.compute_field(volume, spacing=spacing, origin=origin, opacity=opacity, color=color,
                                   lights=args.lights, gradient_opacity=gradient)
            row = (f.seconds, f.classify_seconds, f.peak_working_bytes / 2**20, list(f.dims))
            if name not in best or row[0] < best[name][0]:
                best[name] = row
            del f
    print(f"lung1 CT {list(volume.shape[::-1])}, {args.lights} lights, best of {args.repeats}")
    print("| gradient opacity | precompute s | of which classification s | memory estimate MiB | field |")
    print("|---|---|---|---|---|")
    for name, (sec, cls, mib, dims) in best.items():
        print(f"| {name} | {sec:.2f} | {cls:.2f} | {mib:.0f} | {'x'.join(map(str, dims))} |")


if __name__ == "__main__":
    main()
