#!/usr/bin/env python3
"""One-fetch field lookup (docs/mapper.md, "The fusion pass"): the GPU images of masked
trilinear interpolation before and after, measured image by image.

--render OUT.npz renders a fixed set of images with the shadowless package on PYTHONPATH:
for the chest CT (lung1, ct-bone and ct-skin) and the 128^3 phantom of
bench_precompute.py, field float32 and float16, masked trilinear, fusion: the GL host
(core.render(backend='egl'), float RGBA), the VTK mapper in the EGL window (8-bit RGBA)
and the CPU caster (core.render(backend='cpu')). Run it with two builds (an older one's
package first on PYTHONPATH), then --compare OLD.npz NEW.npz prints, per image, the max
and mean |difference| in units of 1/255 against the other build and against the CPU
caster, and writes a Markdown table (--md).

Usage:
  PYTHONPATH=OLD/site-packages .venv/bin/python bench/bench_field_lookup.py --render old.npz
  PYTHONPATH=NEW/site-packages .venv/bin/python bench/bench_field_lookup.py --render new.npz
  .venv/bin/python bench/bench_field_lookup.py --compare old.npz new.npz --md out.md
"""
import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
ROOT = pathlib.Path(__file__).resolve().parents[1]
CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"
SIZE = 256
AZIMUTH, ELEVATION = 30.0, -70.0


def volumes():
    import bench_precompute as bp
    from shadowless.io import read_volume

    yield "lung1", read_volume(str(CT)), ("ct-bone", "ct-skin")
    yield "128^3", bp.synthetic(128), ("ct-bone",)


def mapper_image(volume, spacing, origin, opacity, color, precision, window):
    import shadowless
    from shadowless import scene

    win, ren = window
    ren.RemoveAllViewProps()
    m = shadowless.vtkAmbientFieldVolumeMapper()
    m.SetInputData(scene.image_data(volume, spacing, origin))
    m.SetFieldPrecision(m.FLOAT16 if precision == "float16" else m.FLOAT32)
    m.SetAmbientInterpolation(m.MASKED_TRILINEAR)
    from vtkmodules.vtkRenderingCore import vtkVolume

    v = vtkVolume()
    v.SetMapper(m)
    v.SetProperty(scene.volume_property(opacity, color))
    ren.AddVolume(v)
    scene.frame_camera(ren, v.GetBounds(), AZIMUTH, ELEVATION)
    win.Render()
    if m.GetLastErrorText():
        raise RuntimeError(m.GetLastErrorText())
    img = scene.read_rgba(win)
    ren.RemoveAllViewProps()
    return img


def render(out):
    from shadowless import core, scene

    scene.require_display()
    window = scene.offscreen_window(SIZE, SIZE)
    images = {}
    for name, (volume, spacing, origin), presets in volumes():
        for preset in presets:
            opacity, color = core.preset(preset, *core.finite_range(volume))
            for precision in ("float32", "float16"):
                field = core.compute_field(volume, spacing=spacing, origin=origin, opacity=opacity, color=color,
                                           precision=precision)
                args = dict(spacing=spacing, origin=origin, opacity=opacity, color=color, field=field, width=SIZE,
                            height=SIZE, azimuth=AZIMUTH, elevation=ELEVATION, interpolation="masked-trilinear")
                key = f"{name}/{preset}/{precision}"
                images[key + "/glhost"] = np.asarray(core.render(volume, backend="egl", **args)[0], np.float32)
                images[key + "/cpu"] = np.asarray(core.render(volume, backend="cpu", **args)[0], np.float32)
                images[key + "/mapper"] = mapper_image(volume, spacing, origin, opacity, color, precision, window)
                print(key, flush=True)
    np.savez_compressed(out, **images)


def compare(old_path, new_path, md):
    old, new = np.load(old_path), np.load(new_path)
    rows = []
    for key in sorted(k for k in new.files if not k.endswith("/cpu")):
        a, b = old[key][..., :3].astype(np.float64), new[key][..., :3].astype(np.float64)
        cpu = new[key.rsplit("/", 1)[0] + "/cpu"][..., :3].astype(np.float64)
        if cpu.shape != b.shape:
            cpu = None
        d = 255 * np.abs(a - b)
        line = dict(key=key, max=d.max(), mean=d.mean())
        if key.endswith("/glhost"):  # same camera and layout as the CPU caster
            line["cpu_old"] = 255 * np.abs(a - cpu).mean()
            line["cpu_new"] = 255 * np.abs(b - cpu).mean()
            line["cpu_old_max"] = 255 * np.abs(a - cpu).max()
            line["cpu_new_max"] = 255 * np.abs(b - cpu).max()
        rows.append(line)
        print(f"{key:36s} new - old: max {line['max']:.2e}/255 mean {line['mean']:.2e}/255"
              + (f"; mean |GPU - CPU| old {line['cpu_old']:.2e} new {line['cpu_new']:.2e}/255, max old "
                 f"{line['cpu_old_max']:.2e} new {line['cpu_new_max']:.2e}" if "cpu_old" in line else ""))
    if md:
        L = ["| image | new - old max (1/255) | new - old mean (1/255) | mean / max GPU - CPU, old (1/255) | "
             "mean / max GPU - CPU, new (1/255) |", "|---|---|---|---|---|"]
        for r in rows:
            cpu = (f"{r['cpu_old']:.2e} / {r['cpu_old_max']:.2e} | {r['cpu_new']:.2e} / {r['cpu_new_max']:.2e}"
                   if "cpu_old" in r else "- | -")
            L.append(f"| {r['key']} | {r['max']:.2e} | {r['mean']:.2e} | {cpu} |")
        pathlib.Path(md).write_text("\n".join(L) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--render", metavar="OUT.npz")
    ap.add_argument("--compare", nargs=2, metavar=("OLD.npz", "NEW.npz"))
    ap.add_argument("--md", help="with --compare: write the table here")
    args = ap.parse_args()
    if args.render:
        render(args.render)
    elif args.compare:
        compare(*args.compare, args.md)
    else:
        ap.error("give --render or --compare")


if __name__ == "__main__":
    main()
