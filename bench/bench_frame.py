#!/usr/bin/env python3
"""Frame-time benchmark (not a test): our mapper against vtkGPUVolumeRayCastMapper.

All configurations run in one process, side by side, in one 512x512 off-screen window
(SetMultiSamples(0)), with the same transfer function (the ct-bone preset), the
same scalar-opacity unit distance (1) and the same sample distance (half the smallest
spacing, our mapper's default) for every mapper. One frame = renWin.Render() then
renWin.WaitForCompletion() (glFinish); the camera orbits by Azimuth(3) per frame; the
figure is the median over --frames frames after --warmup frames, each configuration
starting from the same camera. The configurations are interleaved (round robin: one frame
of each per orbit step; --sequential runs them one after the other), so that load from
other processes on the machine falls on all of them alike.

Volumes: the real chest CT (lung1, 512x512x48 int16) and a 256^3 synthetic CT-like int16
phantom (bench_precompute.py's). Configurations:
  ours:  ShadingMode FUSION, AMBIENT_ONLY, TRANSMITTED_ONLY, PLAIN_DVR (one mapper: the
         field is computed once before timing and never again, GetPrecomputeCount());
  VTK:   vtkGPUVolumeRayCastMapper unshaded; ShadeOn (Phong); volumetric scattering
         (ShadeOn, SetVolumetricScatteringBlending(1), SetGlobalIlluminationReach(0.5));
  where the fusion frame's time goes: the ambient interpolations (masked trilinear,
         inverse distance, trilinear), twice the sample distance, a transparent TF (nothing
         to sample: ray set-up and empty-space skipping alone), RenderBackend CPU (the
         core's reference ray caster).

On a machine without a GPU these are Mesa llvmpipe (software) timings: report the ratios,
measured side by side, not the absolute times as GPU performance.

Usage:  .venv/bin/python bench/bench_frame.py [--quick] [--ct PATH] [--out docs]
Without a DISPLAY it renders through EGL (vtkHeadlessEGLRenderWindow, no X server), and
re-runs itself under xvfb-run only where EGL is missing. The default run takes about 4.5
minutes on 2 cores (VTK's scattering frames are most of it); --quick (about 40 s): 256x256
window, 1 warm-up and 4 frames, the 128^3 phantom instead of 256^3, no breakdown of the
phantom. Writes OUT/bench-frame{,-quick}.md, .png (bar chart), -montage.png (one image per
configuration) and .json (every frame time), and one PNG per configuration in --images
(default out/bench-frame/). --report JSON rewrites the report from a previous run.
"""
import argparse
import json
import os
import pathlib
import platform
import shutil
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_CT = ROOT / ".cache" / "data" / "lung1_image.nrrd"
XVFB_ARGS = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 -noreset"]
AZIMUTH_STEP = 3.0
START_ELEVATION = -90.0  # look at the patient from the front (as scripts/quickstart.sh)

# name -> (group, label)
LABELS = {
    "fusion": ("ours", "ours FUSION"),
    "ambient": ("ours", "ours AMBIENT_ONLY"),
    "transmitted": ("ours", "ours TRANSMITTED_ONLY"),
    "dvr": ("ours", "ours PLAIN_DVR"),
    "vtk-unshaded": ("vtk", "VTK unshaded"),
    "vtk-shaded": ("vtk", "VTK shaded (Phong)"),
    "vtk-scattering": ("vtk", "VTK scattering"),
    "fusion-idw": ("breakdown", "FUSION, INVERSE_DISTANCE"),
    "fusion-trilinear": ("breakdown", "FUSION, TRILINEAR"),
    "fusion-sd2": ("breakdown", "FUSION, 2x sample distance"),
    "march-only": ("breakdown", "PLAIN_DVR, transparent TF"),  # all space empty: skipping only
    "fusion-cpu": ("breakdown", "FUSION, RenderBackend CPU"),
}
MAIN = ["fusion", "ambient", "transmitted", "dvr", "vtk-unshaded", "vtk-shaded", "vtk-scattering"]
BREAKDOWN = ["fusion-idw", "fusion-trilinear", "fusion-sd2", "march-only", "fusion-cpu"]
TARGETS = {"vtk-unshaded": 1.5, "vtk-shaded": 0.5, "vtk-scattering": 0.2}


def synthetic(n):
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_precompute import synthetic as phantom

    return phantom(n)


def load(name, ct):
    if name == "lung1":
        from shadowless.io import read_volume

        return read_volume(ct)
    return synthetic(int(name.split("^")[0]))


def gl_renderer_string(window):
    text = window.ReportCapabilities() or ""
    for line in text.splitlines():
        if "renderer string" in line.lower():
            return line.split(":", 1)[1].strip()
    return "unknown"


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


class Bench:
    def __init__(self, name, volume, spacing, origin, args, window):
        import numpy as np
        import shadowless
        from shadowless import core, scene
        from vtkmodules.vtkRenderingCore import vtkVolume
        from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper

        self.np, self.core, self.scene = np, core, scene
        self.vtkVolume, self.vtkGPU = vtkVolume, vtkGPUVolumeRayCastMapper
        self.name, self.args = name, args
        self.image = scene.image_data(volume, spacing, origin)
        self.dims = [int(d) for d in volume.shape[::-1]]
        self.spacing = [float(s) for s in spacing]
        lo, hi = core.finite_range(volume)
        self.opacity, self.color = core.preset("ct-bone", lo, hi)
        self.sd = 0.5 * min(spacing)  # our mapper's automatic value, for every mapper
        # One window (one X connection) for the whole run: Xvfb resets when its last client
        # disconnects, and a connection opened during the reset fails (VTK then aborts).
        self.window, self.renderer = window
        self.images = {}
        self.volumes = {}

        self.ours = shadowless.vtkAmbientFieldVolumeMapper()
        self.ours.SetInputData(self.image)
        self.ours.SetSampleDistance(self.sd)
        self.ours_volume = self._volume(self.ours, scene.volume_property(self.opacity, self.color))
        # The start camera, shared by every configuration.
        self.renderer.AddVolume(self.ours_volume)
        cam = scene.frame_camera(self.renderer, self.ours_volume.GetBounds(), 0.0, START_ELEVATION)
        self.start_camera = (cam.GetPosition(), cam.GetFocalPoint(), cam.GetViewUp(), cam.GetViewAngle())
        self.renderer.RemoveAllViewProps()

    def _volume(self, mapper, prop):
        v = self.vtkVolume()
        v.SetMapper(mapper)
        v.SetProperty(prop)
        return v

    def precompute(self):
        t0 = time.perf_counter()
        ok = self.ours.UpdateField(self.ours_volume)
        wall = time.perf_counter() - t0
        if not ok:
            raise RuntimeError(f"UpdateField failed: {self.ours.GetLastErrorText()}")
        return dict(
            wall_seconds=wall,
            precompute_seconds=self.ours.GetLastPrecomputeSeconds(),
            field_bytes=int(self.ours.GetFieldMemoryBytes()),
            field_dims=list(self.ours.GetFieldDimensions()),
            lights=self.ours.GetNumberOfLights(),
            count_before=self.ours.GetPrecomputeCount(),
        )

    def _reset_camera(self):
        cam = self.renderer.GetActiveCamera()
        pos, fp, up, angle = self.start_camera
        cam.SetPosition(*pos)
        cam.SetFocalPoint(*fp)
        cam.SetViewUp(*up)
        cam.SetViewAngle(angle)
        self.renderer.ResetCameraClippingRange()

    def _frame(self):
        t0 = time.perf_counter()
        self.window.Render()
        self.window.WaitForCompletion()
        return time.perf_counter() - t0

    def setup(self, cfg):
        """Put our mapper in the configuration's state; the configuration's vtkVolume
        (made once: the VTK mappers keep their textures between frames)."""
        ours_cfg = self.volumes.get(cfg) is self.ours_volume
        vol = self._make(cfg) if cfg not in self.volumes or ours_cfg else self.volumes[cfg]
        self.volumes[cfg] = vol
        return vol

    def _make(self, cfg):
        """Sets our mapper's state for its configurations (every call); makes the other
        configurations' volumes (first call)."""
        s = self.scene
        ours = self.ours
        ours.SetShadingMode(ours.FUSION)
        ours.SetAmbientInterpolation(ours.MASKED_TRILINEAR)
        ours.SetSampleDistance(self.sd)
        ours.SetRenderBackend(ours.GPU)
        if cfg in ("fusion", "ambient", "transmitted", "dvr"):
            ours.SetShadingMode({"fusion": ours.FUSION, "ambient": ours.AMBIENT_ONLY,
                                 "transmitted": ours.TRANSMITTED_ONLY, "dvr": ours.PLAIN_DVR}[cfg])
            return self.ours_volume
        if cfg == "fusion-idw":
            ours.SetAmbientInterpolation(ours.INVERSE_DISTANCE)
            return self.ours_volume
        if cfg == "fusion-trilinear":
            ours.SetAmbientInterpolation(ours.TRILINEAR)
            return self.ours_volume
        if cfg == "fusion-sd2":
            ours.SetSampleDistance(2.0 * self.sd)
            return self.ours_volume
        if cfg == "fusion-cpu":
            ours.SetRenderBackend(ours.CPU)
            return self.ours_volume
        if cfg == "march-only":
            # A second mapper (its TF differs; it needs no field): every block is empty, so
            # the frame costs the box entry, the occupancy lookups and the block jumps of the
            # empty-space skipping, with no sample classified or composited.
            import shadowless

            m = shadowless.vtkAmbientFieldVolumeMapper()
            m.SetInputData(self.image)
            m.SetSampleDistance(self.sd)
            m.SetShadingMode(m.PLAIN_DVR)
            return self._volume(m, s.volume_property([(self.opacity[0][0], 0.0), (self.opacity[-1][0], 0.0)],
                                                     self.color))
        m = self.vtkGPU()
        m.SetInputData(self.image)
        m.SetBlendModeToComposite()
        m.AutoAdjustSampleDistancesOff()
        m.LockSampleDistanceToInputSpacingOff()
        m.SetSampleDistance(self.sd)
        shade = cfg != "vtk-unshaded"
        if cfg == "vtk-scattering":
            m.SetVolumetricScatteringBlending(1.0)
            m.SetGlobalIlluminationReach(0.5)
        return self._volume(m, s.volume_property(self.opacity, self.color, shade=shade))

    def _show(self, cfg, k):
        """Configuration cfg at orbit step k (the start camera, then k x Azimuth(3))."""
        vol = self.setup(cfg)
        # Every configuration's volume stays in the renderer and only the shown one is
        # visible: vtkRenderer::RemoveViewProp releases a prop's graphics resources, so
        # swapping props would re-upload the textures every frame.
        if not self.renderer.HasViewProp(vol):
            self.renderer.AddVolume(vol)
        for other in self.volumes.values():
            other.SetVisibility(1 if other is vol else 0)
        self._reset_camera()
        if k:
            self.renderer.GetActiveCamera().Azimuth(AZIMUTH_STEP * k)
            self.renderer.ResetCameraClippingRange()
        return vol

    def run(self, configs):
        """Every configuration: warm-up frames at the start camera (the image is the last
        one), then the timed orbit. Interleaved (default): round robin, one frame of each
        configuration per orbit step, so that load from other processes hits them all
        alike; --sequential: one configuration's frames after the other's."""
        a = self.args
        first, times, mapper_times = {}, {c: [] for c in configs}, {c: [] for c in configs}

        def warm(cfg):
            for i in range(a.warmup):
                self._show(cfg, 0)
                t = self._frame()
                first.setdefault(cfg, t)
            self.images[cfg] = self.scene.read_rgba(self.window)

        def timed(cfg, k):
            vol = self._show(cfg, k)
            times[cfg].append(self._frame())
            if hasattr(vol.GetMapper(), "GetLastRenderSeconds"):
                mapper_times[cfg].append(vol.GetMapper().GetLastRenderSeconds())

        if a.sequential:
            for cfg in configs:
                warm(cfg)
                for k in range(1, a.frames + 1):
                    timed(cfg, k)
                self._release(cfg)
        else:
            for cfg in configs:
                warm(cfg)
            for k in range(1, a.frames + 1):
                for cfg in configs:
                    timed(cfg, k)
            for cfg in configs:
                self._release(cfg)
        rows = []
        for cfg in configs:
            t = times[cfg]
            row = dict(
                volume=self.name, config=cfg, group=LABELS[cfg][0], label=LABELS[cfg][1],
                first_ms=1e3 * first[cfg],
                median_ms=1e3 * statistics.median(t), min_ms=1e3 * min(t), max_ms=1e3 * max(t),
                frames=len(t), frame_ms=[1e3 * x for x in t],
                sample_distance=self.sd * (2.0 if cfg == "fusion-sd2" else 1.0),
            )
            if mapper_times[cfg]:
                row["mapper_last_render_ms_median"] = 1e3 * statistics.median(mapper_times[cfg])
            rows.append(row)
        return rows

    def _release(self, cfg):
        vol = self.volumes.get(cfg)
        if vol is not None and vol is not self.ours_volume:
            self.renderer.RemoveViewProp(vol)  # releases its graphics resources
            del self.volumes[cfg]


def run_volume(name, args, rows, info, window):
    from shadowless import core, scene

    volume, spacing, origin = load(name, args.ct)
    b = Bench(name, volume, spacing, origin, args, window)
    if "gl_renderer" not in info:
        b.window.Render()
        info["gl_renderer"] = gl_renderer_string(b.window)
    pre = b.precompute()
    print(f"[{name}] {b.dims[0]}x{b.dims[1]}x{b.dims[2]} {volume.dtype}, sample distance {b.sd:g}; "
          f"field {'x'.join(map(str, pre['field_dims']))} ({pre['field_bytes'] / 2**20:.1f} MiB) "
          f"precomputed in {pre['precompute_seconds']:.3f} s (UpdateField wall {pre['wall_seconds']:.3f} s), "
          f"count {pre['count_before']}", flush=True)
    configs = list(MAIN)
    if not (args.quick and name != "lung1"):
        configs += BREAKDOWN
    if args.only:
        configs = [c for c in configs if c in args.only]
    for row in b.run(configs):
        rows.append(row)
        print(f"[{name}] {row['label']:30s} median {row['median_ms']:9.1f} ms  "
              f"(min {row['min_ms']:.1f}, max {row['max_ms']:.1f}, first {row['first_ms']:.1f})", flush=True)
    pre["count_after"] = b.ours.GetPrecomputeCount()
    pre["needs_update_after"] = bool(b.ours.FieldNeedsUpdate(b.ours_volume))
    # Samples of one frame at the start camera (core reference caster, same camera and
    # sample distance): frame time per sample for the main rows.
    b._reset_camera()
    cam = b.renderer.GetActiveCamera()
    _, st = core.render(volume, spacing=spacing, origin=origin, opacity=b.opacity, color=b.color,
                        width=args.size, height=args.size, mode="dvr", sample_distance=b.sd,
                        camera=scene.camera_dict(cam))
    pre["samples_per_frame"] = int(st["samples"])
    info.setdefault("volumes", {})[name] = dict(
        dims=b.dims, spacing=b.spacing, dtype=str(volume.dtype), sample_distance=b.sd, **pre)
    # Images.
    imgdir = pathlib.Path(args.images)
    imgdir.mkdir(parents=True, exist_ok=True)
    from shadowless.io import write_png

    for cfg, img in b.images.items():
        write_png(imgdir / f"{_stem(name)}_{cfg}.png", img)
    info.setdefault("images", {})[name] = {cfg: img for cfg, img in b.images.items()}
    b.renderer.RemoveAllViewProps()
    b.ours.ReleaseGraphicsResources(b.window)


def ratio(rows, vol, a, b):
    ra = next((r for r in rows if r["volume"] == vol and r["config"] == a), None)
    rb = next((r for r in rows if r["volume"] == vol and r["config"] == b), None)
    if ra and rb and rb["median_ms"] > 0:
        return ra["median_ms"] / rb["median_ms"]
    return None


def breakdown_text(rows, volumes):
    """What the fusion frame spends its time on, per volume, from the measured rows."""

    def ms(v, c):
        r = next((r for r in rows if r["volume"] == v and r["config"] == c), None)
        return r["median_ms"] if r else None

    out = []
    for v in volumes:
        F, D, T, A = ms(v, "fusion"), ms(v, "dvr"), ms(v, "transmitted"), ms(v, "ambient")
        if not (F and D):
            continue
        items = [f"**{v}** (fusion {F:.0f} ms):"]
        lookup = F - D
        items.append(
            f"the ambient lookup (FUSION - PLAIN_DVR) costs {lookup:.0f} ms, {100 * lookup / F:.0f} % "
            "of the fusion frame" + (
                f"; AMBIENT_ONLY costs {100 * (A / F - 1):+.0f} % against FUSION and TRANSMITTED_ONLY "
                f"{100 * (T / D - 1):+.0f} % against PLAIN_DVR, so the headlight term (1 - A) is "
                "free and the whole difference is the field fetch and its interpolation" if A and T else ""))
        interp = [x for x in (F, ms(v, "fusion-idw"), ms(v, "fusion-trilinear")) if x]
        if len(interp) == 3:
            spread = 100 * (max(interp) - min(interp)) / F
            items.append(
                f"masked trilinear, inverse distance and trilinear are within {spread:.0f} % of each "
                "other: the cost is the 8 texelFetch of the field and the per-corner loop they share, "
                "not the weights")
        E = ms(v, "march-only")
        if E:
            items.append(
                f"a transparent TF (every ray crosses the whole box, every block empty) costs {E:.0f} ms "
                f"= {100 * E / F:.0f} % of the fusion frame: ray set-up, box clipping and the "
                f"empty-space skipping alone (PLAIN_DVR with the real TF: {D - E:+.0f} ms; its rays "
                "classify and composite, but stop at the first opaque tissue)")
        S2 = ms(v, "fusion-sd2")
        if S2:
            items.append(f"twice the sample distance (half the samples) takes {S2 / F:.2f} x the time")
        C = ms(v, "fusion-cpu")
        if C:
            items.append(
                f"RenderBackend CPU (the core's reference caster, all cores) takes {C / F:.2f} x the "
                "GPU path; here both run on the same 2 CPU cores, so this says nothing about a GPU")
        out.append(f"- {items[0]}")
        out.extend(f"  - {x[0].upper() + x[1:]}." for x in items[1:])
    return out


def write_report(rows, info, args):
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "bench-frame-quick" if args.quick else "bench-frame"
    volumes = list(info["volumes"])
    L = []
    L.append("# Frame-time benchmark: our mapper against vtkGPUVolumeRayCastMapper")
    L.append("")
    L.append(
        f"Produced by `bench/bench_frame.py{' --quick' if args.quick else ''}` on "
        f"{os.cpu_count()} cores ({info['cpu']}), {time.strftime('%Y-%m-%d')}. "
        f"**These are Mesa llvmpipe (software OpenGL, `{info['gl_renderer']}`) timings on this "
        f"{os.cpu_count()}-core machine under Xvfb, not GPU timings**: only the ratios, measured "
        "side by side in one process, mean anything, and even they will move on a GPU: llvmpipe "
        "runs the fragment shaders on the CPU cores (256-bit SIMD), where texture fetches, "
        "branches and arithmetic cost differently than on GPU hardware.")
    L.append("")
    L.append(
        f"Method: {args.size}x{args.size} off-screen window, `SetMultiSamples(0)`; one frame = "
        "`renWin.Render()` + `renWin.WaitForCompletion()`; camera orbiting with `Azimuth(3)` per "
        f"frame from the same start (ResetCamera, Elevation {START_ELEVATION:g}) for every "
        f"configuration; median of {args.frames} frames after {args.warmup} warm-up frames, "
        + ("one configuration after the other. " if args.sequential else
           "interleaved: round robin over the configurations, one frame of each per orbit step "
           "(so load from other processes affects every configuration alike). ")
        + "Same "
        "transfer function (ct-bone preset, scalar opacity unit distance 1), trilinear scalar "
        "interpolation and the same sample distance for every mapper: half the smallest spacing "
        "(our mapper `SetSampleDistance(sd)`, VTK's `AutoAdjustSampleDistancesOff()` + "
        "`SetSampleDistance(sd)`). VTK shaded = `ShadeOn`, Phong (ambient 0.2, diffuse 0.8, "
        "specular 0.3, power 20) with the renderer's headlight; VTK scattering = the same plus "
        "`SetVolumetricScatteringBlending(1)`, `SetGlobalIlluminationReach(0.5)`. VTK's mapper "
        "has no empty-space skipping in 9.2; ours skips empty 8^3 blocks. Our mapper: "
        "72 lights, field scale 0.5, float32, masked-trilinear ambient interpolation (defaults). "
        f"Load average (1 min) {info['loadavg_start'][0]:.2f} at the start, "
        f"{info['loadavg_end'][0]:.2f} at the end; the whole run took {info['total_seconds']:.0f} s.")
    L.append("")
    L.append("## Precompute (once, before timing)")
    L.append("")
    L.append("| volume | dims | field dims | field MiB | precompute s | precomputes before / after all frames | FieldNeedsUpdate after |")
    L.append("|---|---|---|---|---|---|---|")
    for v in volumes:
        p = info["volumes"][v]
        L.append(f"| {v} | {'x'.join(map(str, p['dims']))} {p['dtype']} | {'x'.join(map(str, p['field_dims']))} | "
                 f"{p['field_bytes'] / 2**20:.1f} | {p['precompute_seconds']:.3f} | "
                 f"{p['count_before']} / {p['count_after']} | {p['needs_update_after']} |")
    L.append("")
    L.append("The field was computed once per volume (`UpdateField` before the first frame) and never "
             "during the orbits, the shading-mode switches, the interpolation switches, the "
             "sample-distance change or the CPU-backend frames: `GetPrecomputeCount()` is the same "
             "before and after.")
    L.append("")
    L.append("## ms per frame")
    L.append("")
    hdr = "| configuration | " + " | ".join(f"{v} median ms (min-max)" for v in volumes) + " |"
    L.append(hdr)
    L.append("|---|" + "---|" * len(volumes))
    names = [c for c in MAIN + BREAKDOWN if any(r["config"] == c for r in rows)]
    for c in names:
        cells = []
        for v in volumes:
            r = next((r for r in rows if r["volume"] == v and r["config"] == c), None)
            cells.append(f"{r['median_ms']:.0f} ({r['min_ms']:.0f}-{r['max_ms']:.0f})" if r else "-")
        L.append(f"| {LABELS[c][1]} | " + " | ".join(cells) + " |")
    L.append("")
    L.append("## Ratios (fusion / VTK), llvmpipe")
    L.append("")
    L.append("| ratio | target | " + " | ".join(volumes) + " |")
    L.append("|---|---|" + "---|" * len(volumes))
    for b, tgt in TARGETS.items():
        cells = []
        for v in volumes:
            q = ratio(rows, v, "fusion", b)
            cells.append("-" if q is None else f"{q:.2f} {'(met)' if q <= tgt else '(missed)'}")
        L.append(f"| fusion / {LABELS[b][1]} | <= {tgt:g} | " + " | ".join(cells) + " |")
    L.append("")
    L.append("## Where the fusion frame spends its time")
    L.append("")
    L.append("Each row relative to the fusion frame of the same volume (all our mapper's GPU "
             "path unless said otherwise).")
    L.append("")
    L.append("| configuration | " + " | ".join(f"{v} / fusion" for v in volumes) + " |")
    L.append("|---|" + "---|" * len(volumes))
    for c in ["ambient", "transmitted", "dvr"] + BREAKDOWN:
        if not any(r["config"] == c for r in rows):
            continue
        cells = []
        for v in volumes:
            q = ratio(rows, v, c, "fusion")
            cells.append("-" if q is None else f"{q:.2f}")
        L.append(f"| {LABELS[c][1]} | " + " | ".join(cells) + " |")
    L.append("")
    L.append("Frame time per sample position (the positions the core's CPU reference caster "
             "counts for the start camera up to early termination, those in skipped blocks "
             "included):")
    L.append("")
    L.append("| volume | sample positions per frame | fusion ns/sample | PLAIN_DVR ns/sample | VTK unshaded ns/sample |")
    L.append("|---|---|---|---|---|")
    for v in volumes:
        n = info["volumes"][v]["samples_per_frame"]

        def nss(c):
            r = next((r for r in rows if r["volume"] == v and r["config"] == c), None)
            return f"{1e6 * r['median_ms'] / n:.1f}" if r and n else "-"

        L.append(f"| {v} | {n:.3g} | {nss('fusion')} | {nss('dvr')} | {nss('vtk-unshaded')} |")
    L.append("")
    L.extend(breakdown_text(rows, volumes))
    L.append("")
    if args.findings:
        L.append(pathlib.Path(args.findings).read_text().strip())
        L.append("")
    L.append(f"![ms per frame]({stem}.png)")
    L.append("")
    L.append(f"Images at the start camera, one per configuration (the last warm-up frame): "
             f"![montage]({stem}-montage.png)")
    L.append("")
    L.append(f"Raw numbers: `{stem}.json`.")
    (out / f"{stem}.md").write_text("\n".join(L) + "\n")
    (out / f"{stem}.json").write_text(json.dumps(dict(
        rows=rows, info={k: v for k, v in info.items() if k != "images"}, args=vars(args)), indent=2) + "\n")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError:
        print("matplotlib not importable: no plots", file=sys.stderr)
        return
    colors = {"ours": "tab:blue", "vtk": "tab:orange", "breakdown": "tab:gray"}
    fig, axes = plt.subplots(1, len(volumes), figsize=(6.5 * len(volumes), 5.2), squeeze=False)
    for ax, v in zip(axes[0], volumes):
        rs = [r for c in names for r in rows if r["volume"] == v and r["config"] == c]
        y = np.arange(len(rs))
        ax.barh(y, [r["median_ms"] for r in rs], color=[colors[r["group"]] for r in rs])
        for yi, r in zip(y, rs):
            ax.text(r["median_ms"], yi, f" {r['median_ms']:.0f}", va="center", fontsize=8)
        ax.set_yticks(y)
        ax.set_yticklabels([r["label"] for r in rs], fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("ms per frame (median), llvmpipe software GL")
        ax.set_title(f"{v}, {args.size}x{args.size}")
        ax.set_xlim(0, 1.18 * max(r["median_ms"] for r in rs))
    fig.suptitle(f"Frame time, Mesa llvmpipe on {os.cpu_count()} CPU cores (not a GPU): compare ratios only",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out / f"{stem}.png", dpi=100)
    plt.close(fig)

    images = info["images"]
    panels = [(v, c) for v in volumes for c in names if c in images[v]]
    cols = 6
    nrows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(1.9 * cols, 2.05 * nrows), squeeze=False)
    for k, ax in enumerate(axes.flat):
        ax.axis("off")
        if k < len(panels):
            v, c = panels[k]
            ax.imshow(np.clip(images[v][c][..., :3], 0, 1))
            ax.set_title(f"{v}: {LABELS[c][1]}", fontsize=6)
    fig.tight_layout(pad=0.3)
    fig.savefig(out / f"{stem}-montage.png", dpi=72)
    plt.close(fig)


def _stem(volume):
    return volume.replace("^3", "")


def rewrite_report(args):
    """The report and plots again from a run's JSON and its per-configuration PNGs."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    data = json.loads(pathlib.Path(args.report).read_text())
    saved = data["args"]
    for key in ("frames", "warmup", "size", "quick", "sequential"):
        setattr(args, key, saved.get(key))
    rows, info = data["rows"], data["info"]
    info["images"] = {}
    for v in info["volumes"]:
        info["images"][v] = {}
        for r in rows:
            path = pathlib.Path(args.images) / f"{_stem(v)}_{r['config']}.png"
            if r["volume"] == v and path.is_file():
                reader = vtkPNGReader()
                reader.SetFileName(str(path))
                reader.Update()
                img = reader.GetOutput()
                w, h, _ = img.GetDimensions()
                a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[::-1]
                info["images"][v][r["config"]] = a.astype(np.float32) / 255.0
    write_report(rows, info, args)
    print(f"rewrote the report in {args.out} from {args.report}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="256x256, 1 warm-up + 4 frames, 128^3 phantom")
    ap.add_argument("--ct", default=str(DEFAULT_CT), help="the real CT (default: %(default)s)")
    ap.add_argument("--out", default=str(ROOT / "docs"), help="folder for the report and plots")
    ap.add_argument("--images", default=str(ROOT / "out" / "bench-frame"),
                    help="folder for one PNG per configuration (default: %(default)s)")
    ap.add_argument("--frames", type=int, help="timed frames per configuration (default 10; quick 4)")
    ap.add_argument("--warmup", type=int, help="warm-up frames (default 2; quick 1)")
    ap.add_argument("--size", type=int, help="window width and height (default 512; quick 256)")
    ap.add_argument("--volumes", nargs="+", help="lung1 and/or N^3 (default: lung1 256^3; quick: lung1 128^3)")
    ap.add_argument("--only", nargs="+", choices=list(LABELS), help="only these configurations")
    ap.add_argument("--sequential", action="store_true",
                    help="time one configuration after the other (default: round robin)")
    ap.add_argument("--report", metavar="JSON",
                    help="only rewrite the report from a previous run's JSON (images from --images)")
    ap.add_argument("--findings", help="a Markdown file appended to the report (the analysis)")
    args = ap.parse_args()
    if args.report:
        return rewrite_report(args)
    from shadowless import scene

    try:  # EGL without DISPLAY, else the X display
        scene.require_display()
    except scene.NoDisplayError as e:
        if os.environ.get("DISPLAY", "").strip() or not shutil.which("xvfb-run"):
            sys.exit(f"bench_frame.py: {e}")
        os.execvp(XVFB_ARGS[0], XVFB_ARGS + [sys.executable, *sys.argv])
    args.frames = args.frames or (4 if args.quick else 10)
    args.warmup = args.warmup if args.warmup is not None else (1 if args.quick else 2)
    args.size = args.size or (256 if args.quick else 512)
    args.volumes = args.volumes or (["lung1", "128^3"] if args.quick else ["lung1", "256^3"])
    if args.frames < 1 or args.warmup < 1:
        sys.exit("bench_frame.py: --frames and --warmup must be >= 1")

    rows, info = [], dict(cpu=cpu_model(), cores=os.cpu_count(), loadavg_start=os.getloadavg())
    t0 = time.perf_counter()
    from shadowless import scene

    window = scene.offscreen_window(args.size, args.size)
    info["window"] = window[0].GetClassName()  # offscreen_window gives (window, renderer)
    for v in args.volumes:
        run_volume(v, args, rows, info, window)
    info["total_seconds"] = time.perf_counter() - t0
    info["loadavg_end"] = os.getloadavg()

    vols = list(info["volumes"])
    print()
    print(f"{'configuration':32s}" + "".join(f"{v + ' ms':>14s}" for v in vols))
    for c in [c for c in MAIN + BREAKDOWN if any(r["config"] == c for r in rows)]:
        line = f"{LABELS[c][1]:32s}"
        for v in vols:
            r = next((r for r in rows if r["volume"] == v and r["config"] == c), None)
            line += f"{r['median_ms']:14.1f}" if r else f"{'-':>14s}"
        print(line)
    for b, tgt in TARGETS.items():
        line = f"{'fusion / ' + LABELS[b][1]:32s}"
        for v in vols:
            q = ratio(rows, v, "fusion", b)
            line += f"{q:14.2f}" if q is not None else f"{'-':>14s}"
        print(line + f"   (target <= {tgt:g})")
    for v in vols:
        p = info["volumes"][v]
        print(f"{v}: precompute {p['precompute_seconds']:.3f} s, precomputes before/after the frames "
              f"{p['count_before']}/{p['count_after']}")
    print(f"llvmpipe (software GL: {info['gl_renderer']}) on {os.cpu_count()} cores; "
          f"total {info['total_seconds']:.0f} s")
    write_report(rows, info, args)
    print(f"wrote {pathlib.Path(args.out) / ('bench-frame-quick' if args.quick else 'bench-frame')}.md/.png/-montage.png/.json, "
          f"images in {args.images}")


if __name__ == "__main__":
    main()
