#!/usr/bin/env python3
"""Cut-face lighting benchmark (not a test): what a clipping-plane change costs.

With LightCutFaces on (the default) the region a clipping plane removes is empty to the
precompute too, so moving the plane recomputes the field. This runs that through the
asynchronous path an interactive application uses (AsynchronousPrecompute on, a
vtkGenericRenderWindowInteractor whose timer the script fires every 20 ms, as a GUI loop
would): for each plane position it times the Render() call that sees the change (it
returns at once, drawing with the previous field), the wall time until the new field is
taken (PollPrecompute through the timer) and the precompute's own LastPrecomputeSeconds;
then LightCutFaces turned off (one recompute: the uncut field, the precompute without the
cut test), the same plane moves with it off (no recompute) and camera moves (no recompute). The volume is the chest CT (lung1, ct-bone preset), the plane sweeps along
x through the patient; the window is 256x256.

Timings on the project's 2-core machines are Mesa llvmpipe with other jobs running:
compare the rows of one run (the plane change against the camera move), not absolute times.

Usage:  .venv/bin/python bench/bench_cut_faces.py [--ct PATH] [--moves 4] [--out docs]
Prints the table and writes OUT/bench-cut-faces.json (every timing) and .png (bar chart of
the medians). About 5 minutes on 2 loaded cores (each precompute of the CT's field is most of it).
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
TIMER_ID = 42


class Loop:
    """A hand-driven event loop: the interactor's timer fired every 20 ms."""

    def __init__(self, window):
        from vtkmodules.vtkRenderingUI import vtkGenericRenderWindowInteractor

        self.iren = vtkGenericRenderWindowInteractor()
        self.iren.SetRenderWindow(window)
        self.iren.Enable()
        self.iren.AddObserver("CreateTimerEvent", lambda o, e: o.SetTimerEventPlatformId(TIMER_ID))

    def wait(self, mapper, timeout=600.0):
        t0 = time.perf_counter()
        while mapper.IsPrecomputePending():
            if time.perf_counter() - t0 > timeout:
                sys.exit("bench_cut_faces.py: the precompute never finished")
            time.sleep(0.02)
            self.iren.SetTimerEventPlatformId(TIMER_ID)
            self.iren.TimerEvent()
        return time.perf_counter() - t0


def timed_render(window):
    t0 = time.perf_counter()
    window.Render()
    window.WaitForCompletion()
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ct", default=str(DEFAULT_CT))
    ap.add_argument("--moves", type=int, default=4, help="plane positions per series (default 4)")
    ap.add_argument("--out", default=str(ROOT / "docs"), help="folder for the JSON and the plot")
    args = ap.parse_args()

    import shadowless
    from shadowless import core, scene
    from shadowless.io import read_volume
    from vtkmodules.vtkCommonDataModel import vtkPlane
    from vtkmodules.vtkRenderingCore import vtkVolume

    volume, spacing, origin = read_volume(args.ct)
    lo, hi = float(volume.min()), float(volume.max())
    opacity, color = core.preset("ct-bone", lo, hi)
    img = scene.image_data(volume, spacing, origin)
    window, ren = scene.offscreen_window(256, 256)
    mapper = shadowless.vtkAmbientFieldVolumeMapper()
    mapper.SetInputData(img)
    mapper.AsynchronousPrecomputeOn()
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(scene.volume_property(opacity, color))
    ren.AddVolume(vol)
    scene.frame_camera(ren, azimuth=-90.0, elevation=0.0)  # looking at the cut face (+x)
    loop = Loop(window)
    plane = vtkPlane()
    bounds = img.GetBounds()
    xs = [bounds[0] + (bounds[1] - bounds[0]) * (0.3 + 0.1 * i) for i in range(args.moves)]
    plane.SetOrigin(xs[0], 0, 0)
    plane.SetNormal(1, 0, 0)
    mapper.AddClippingPlane(plane)

    rows = []
    timed_render(window)
    first = loop.wait(mapper)
    rows.append(dict(series="first field, cut", render_s=None, ready_s=first,
                     precompute_s=mapper.GetLastPrecomputeSeconds(), count=mapper.GetPrecomputeCount()))
    for light_cut in (1, 0):
        mapper.SetLightCutFaces(light_cut)
        count = mapper.GetPrecomputeCount()
        r = timed_render(window)
        ready = loop.wait(mapper)
        if light_cut == 0:  # the field without the cut: the precompute's cost without the cut test
            rows.append(dict(series="LightCutFaces 1 -> 0 (uncut field)", render_s=r, ready_s=ready,
                             precompute_s=mapper.GetLastPrecomputeSeconds(), count=mapper.GetPrecomputeCount() - count))
        for x in xs[1:] + xs[:1]:
            plane.SetOrigin(x, 0, 0)
            count = mapper.GetPrecomputeCount()
            r = timed_render(window)
            ready = loop.wait(mapper)
            recomputed = mapper.GetPrecomputeCount() - count
            rows.append(dict(series=f"plane move, LightCutFaces {light_cut}", render_s=r, ready_s=ready,
                             precompute_s=mapper.GetLastPrecomputeSeconds() if recomputed else 0.0,
                             count=recomputed))
    cam = ren.GetActiveCamera()
    for _ in range(args.moves):
        cam.Azimuth(10)
        count = mapper.GetPrecomputeCount()
        r = timed_render(window)
        rows.append(dict(series="camera move", render_s=r, ready_s=loop.wait(mapper), precompute_s=0.0,
                         count=mapper.GetPrecomputeCount() - count))

    print(f"lung1 {volume.shape[2]}x{volume.shape[1]}x{volume.shape[0]}, field "
          f"{'x'.join(map(str, mapper.GetFieldDimensions()))}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"{'series':36s}{'n':>3s}{'Render() ms':>14s}{'to new field s':>16s}{'precompute s':>14s}{'recomputes':>12s}")
    for series in dict.fromkeys(r["series"] for r in rows):
        rs = [r for r in rows if r["series"] == series]
        render = [r["render_s"] for r in rs if r["render_s"] is not None]
        print(f"{series:36s}{len(rs):3d}"
              f"{(statistics.median(render) * 1e3 if render else float('nan')):14.1f}"
              f"{statistics.median(r['ready_s'] for r in rs):16.3f}"
              f"{statistics.median(r['precompute_s'] for r in rs):14.3f}"
              f"{sum(r['count'] for r in rs):12d}")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench-cut-faces.json").write_text(json.dumps(dict(rows=rows, loadavg=os.getloadavg()), indent=1))
    plot(rows, out / "bench-cut-faces.png")


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(r["series"] for r in rows))
    med = lambda key, n: statistics.median([r[key] or 0.0 for r in rows if r["series"] == n])  # noqa: E731
    fig, ax = plt.subplots(figsize=(9, 4))
    x = range(len(names))
    ax.bar([i - 0.2 for i in x], [med("render_s", n) for n in names], 0.4, label="Render() call, s")
    ax.bar([i + 0.2 for i in x], [med("ready_s", n) for n in names], 0.4, label="until the new field, s")
    ax.set_xticks(list(x))
    ax.set_xticklabels(names, rotation=15, ha="right", fontsize=8)
    ax.set_ylabel("seconds (median)")
    ax.set_title("Clipping-plane change with AsynchronousPrecompute (lung1, llvmpipe)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)


if __name__ == "__main__":
    main()
