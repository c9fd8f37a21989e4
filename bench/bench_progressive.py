#!/usr/bin/env python3
"""Progressive refinement benchmark (not a test): how soon a lit image follows an edit.

With AsynchronousPrecompute on, an edit that needs a new field (an opacity edit, a
clipping-plane move with LightCutFaces on) starts the precompute on a worker; with
ProgressiveRefinement on (the default) the worker first computes the coarse stage
(shadowless::coarseStage(), Limits.h: at most 12 lights, a grid twice as coarse, one
classification sub-sample per cell), then the requested field. This times, side by side
in one run and alternating the two settings, on the chest CT (lung1) in a 256x256 window:

- first lit: from the Render() that makes the edit to the end of the first frame drawn
  with a field of the edited state (the coarse stage's with it on, the requested one's off);
- final: from that Render() to the end of the frame drawn with the requested field;
- the mapper's own precompute times (LastCoarseStageSeconds, LastPrecomputeSeconds: the
  two stages of one job, back to back on the same worker), and their ratio;
- how far from the final image the edit's frame (the previous field's light) and the coarse
  stage's frame are: mean |difference| over the window's RGB, in 1/255.

The worker is polled every 5 ms here (PollPrecompute(), as the command line's --progressive
does); a GUI's 100 ms timer adds up to 100 ms to both. Edits alternate the ct-bone and
ct-skin presets; the plane moves sweep x. Timings on the project's 2-core machines carry
other jobs' load: compare the columns of one run, not absolute times.

Usage:  .venv/bin/python bench/bench_progressive.py [--ct PATH] [--edits 2] [--out DIR]
Prints the table and writes OUT/bench-progressive.json (every timing).
"""
import argparse
import json
import os
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"
POLL_SECONDS = 0.005


def timed_edit(mapper, window, timeout=900.0):
    """Render once (the edit), then poll and draw each stage. Returns the seconds to the
    first lit frame and to the final one, and each frame's image (RGB, 0..255)."""
    from shadowless import scene

    grab = lambda: 255.0 * scene.read_rgba(window)[..., :3]  # noqa: E731
    t0 = time.perf_counter()
    window.Render()
    window.WaitForCompletion()
    images = {"edit": grab()}
    first = None
    while mapper.IsPrecomputePending():
        if time.perf_counter() - t0 > timeout:
            sys.exit("bench_progressive.py: the precompute never finished")
        if not mapper.PollPrecompute():
            time.sleep(POLL_SECONDS)
            continue
        window.Render()
        window.WaitForCompletion()
        if first is None and mapper.GetRenderedFieldStage() in (mapper.COARSE_FIELD, mapper.REQUESTED_FIELD):
            first = time.perf_counter() - t0
        images[mapper.GetRenderedFieldStage()] = grab()  # not timed: after the frame
    final = time.perf_counter() - t0
    assert mapper.GetRenderedFieldStage() == mapper.REQUESTED_FIELD, "the last frame is not the requested field's"
    return first, final, images


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ct", default=str(DEFAULT_CT))
    ap.add_argument("--edits", type=int, default=2, help="edits per series and setting (default 2)")
    ap.add_argument("--out", default=str(ROOT / "docs"), help="folder for the JSON")
    args = ap.parse_args()

    import numpy as np

    import shadowless
    from shadowless import core, scene
    from shadowless.io import read_volume
    from vtkmodules.vtkCommonDataModel import vtkPlane
    from vtkmodules.vtkRenderingCore import vtkVolume
    from vtkmodules.vtkRenderingUI import vtkGenericRenderWindowInteractor

    volume, spacing, origin = read_volume(args.ct)
    lo, hi = float(volume.min()), float(volume.max())
    props = [scene.volume_property(*core.preset(name, lo, hi)) for name in ("ct-bone", "ct-skin")]
    img = scene.image_data(volume, spacing, origin)
    window, ren = scene.offscreen_window(256, 256)
    mapper = shadowless.vtkAmbientFieldVolumeMapper()
    mapper.SetInputData(img)
    mapper.AsynchronousPrecomputeOn()
    iren = vtkGenericRenderWindowInteractor()  # never started: this script polls the worker
    iren.SetRenderWindow(window)
    mapper.SetPrecomputeInteractor(iren)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(props[0])
    ren.AddVolume(vol)
    scene.frame_camera(ren, azimuth=-90.0, elevation=0.0)
    timed_edit(mapper, window)  # the first field: not an edit

    rows = []

    def record(series, progressive):
        mapper.SetProgressiveRefinement(progressive)
        coarse_count = mapper.GetCoarseStageCount()
        first, final, images = timed_edit(mapper, window)
        done = images[mapper.REQUESTED_FIELD]
        differ = lambda a: float(np.abs(a - done).mean()) if a is not None else None  # noqa: E731
        rows.append(dict(series=series, progressive=progressive, first_lit_s=first, final_s=final,
                         coarse_precompute_s=mapper.GetLastCoarseStageSeconds()
                         if mapper.GetCoarseStageCount() != coarse_count else None,
                         precompute_s=mapper.GetLastPrecomputeSeconds(),
                         edit_frame_diff=differ(images["edit"]),
                         coarse_frame_diff=differ(images.get(mapper.COARSE_FIELD))))

    for i in range(args.edits):
        for progressive in (1, 0):
            vol.SetProperty(props[(len(rows) + 1) % 2])
            record("opacity edit (preset)", progressive)
    vol.SetProperty(props[0])
    timed_edit(mapper, window)
    plane = vtkPlane()
    plane.SetNormal(1, 0, 0)
    b = img.GetBounds()
    mapper.AddClippingPlane(plane)
    for i in range(args.edits):
        for progressive in (1, 0):
            plane.SetOrigin(b[0] + (b[1] - b[0]) * (0.3 + 0.05 * (2 * i + progressive)), 0, 0)
            record("plane move (LightCutFaces)", progressive)

    print(f"lung1 {volume.shape[2]}x{volume.shape[1]}x{volume.shape[0]}, field "
          f"{'x'.join(map(str, mapper.GetFieldDimensions()))}, {mapper.GetNumberOfLights()} lights, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; medians of {args.edits}")
    print(f"{'series':30s}{'progr.':>7s}{'first lit s':>13s}{'final s':>10s}{'coarse pre s':>14s}"
          f"{'field pre s':>13s}{'coarse/field':>14s}{'edit |d|':>10s}{'coarse |d|':>12s}")
    for series in dict.fromkeys(r["series"] for r in rows):
        for progressive in (1, 0):
            rs = [r for r in rows if r["series"] == series and r["progressive"] == progressive]
            med = lambda k: statistics.median(r[k] for r in rs) if all(r[k] is not None for r in rs) else float("nan")  # noqa: E731
            print(f"{series:30s}{'on' if progressive else 'off':>7s}{med('first_lit_s'):13.3f}{med('final_s'):10.3f}"
                  f"{med('coarse_precompute_s'):14.3f}{med('precompute_s'):13.3f}"
                  f"{med('coarse_precompute_s') / med('precompute_s'):14.3f}"
                  f"{med('edit_frame_diff'):10.2f}{med('coarse_frame_diff'):12.2f}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench-progressive.json").write_text(json.dumps(dict(rows=rows, loadavg=os.getloadavg()), indent=1))
    mapper.SetPrecomputeInteractor(None)


if __name__ == "__main__":
    main()
