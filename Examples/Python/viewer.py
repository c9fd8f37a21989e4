#!/usr/bin/env python3
"""Interactive viewer: a volume through vtkAmbientFieldVolumeMapper, with keyboard controls.

    1-5   transfer-function preset (ct-bone, ct-skin, ct-lung, ct-soft-tissue, mr-default);
          the opacity changes, so the ambient field is recomputed once (the terminal
          says how long it took; the mapper keeps only the current preset's field)
    f     ShadingMode FUSION            a   AMBIENT_ONLY
    t     TRANSMITTED_ONLY              d   PLAIN_DVR
    m     next ShadingMode              i   next ambient interpolation
    b     RenderBackend GPU <-> CPU (the core's reference ray caster)
    p     ProgressiveRefinement on <-> off: after a preset change, a coarse field first
          (in a fraction of the precompute's time), then the requested one (on by default)
    + / - Dim1 up / down (the ambient weight; never recomputes)
    r     reset the camera              h   print this help
    q, e  quit                          mouse: VTK's trackball camera

The interactive viewer needs an X display. Run:
    .venv/bin/python Examples/Python/viewer.py [VOLUME]      (default: the lung1 CT)
On a headless machine, `--offscreen-test` renders two presets off screen (driving the same
key handler), checks that they differ, prints the timings and exits (0 on success): without
a DISPLAY it renders through EGL (no X server). `--save DIR` also writes the two images.
"""
import argparse
import os
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODES = ["FUSION", "AMBIENT_ONLY", "TRANSMITTED_ONLY", "PLAIN_DVR"]
INTERPOLATION_NAMES = {0: "INVERSE_DISTANCE", 1: "MASKED_TRILINEAR", 2: "TRILINEAR"}  # enum values
MODE_KEYS = {"f": "FUSION", "a": "AMBIENT_ONLY", "t": "TRANSMITTED_ONLY", "d": "PLAIN_DVR"}


class Viewer:
    def __init__(self, path, size, offscreen, lights):
        import vtkmodules.vtkInteractionStyle  # noqa: F401  (the interactor styles)
        import vtkmodules.vtkRenderingFreeType  # noqa: F401  (text for the overlay)
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)
        from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkTextActor, vtkVolume

        import shadowless
        from shadowless import core, io, scene

        self.core = core
        read = io.read_image(path)  # with its orientation (LPS)
        volume = read.volume
        image = scene.image_data(volume, read.spacing, read.origin, direction=read.direction)
        self.range = core.finite_range(volume)
        self.presets = list(core.presets())[:5]
        self.preset = None

        self.mapper = shadowless.vtkAmbientFieldVolumeMapper()
        self.mapper.SetInputData(image)
        self.mapper.SetNumberOfLights(lights)
        self.volume = vtkVolume()
        self.volume.SetMapper(self.mapper)

        self.renderer = vtkRenderer()
        self.renderer.SetBackground(0.1, 0.1, 0.12)
        self.renderer.AddVolume(self.volume)
        self.text = vtkTextActor()
        self.text.GetTextProperty().SetFontSize(max(8, min(14, size // 40)))
        self.text.SetPosition(8, 8)
        self.renderer.AddActor2D(self.text)
        self.window = vtkRenderWindow()
        self.window.SetSize(size, size)
        self.window.SetMultiSamples(0)
        self.window.SetWindowName("Shadowless viewer")
        self.window.SetOffScreenRendering(1 if offscreen else 0)
        self.window.AddRenderer(self.renderer)
        self.status = ""
        self.last_ms = 0.0
        self.set_preset(0, render=False)
        self.reset_camera()

    # ---- state -------------------------------------------------------------------------
    def set_preset(self, index, render=True):
        from shadowless import scene

        if index >= len(self.presets):
            return
        self.preset = self.presets[index]
        opacity_nodes, color_nodes = self.core.preset(self.preset, *self.range)
        prop = scene.volume_property(opacity_nodes, color_nodes, unit_distance=1.0)
        self.volume.SetProperty(prop)
        if render:
            self.render()

    def reset_camera(self):
        self.renderer.ResetCamera()
        cam = self.renderer.GetActiveCamera()
        cam.Elevation(-90.0)  # from the front for a CT (patient z up)
        cam.SetViewUp(0.0, 0.0, 1.0 if cam.GetDirectionOfProjection()[1] > 0 else -1.0)
        cam.OrthogonalizeViewUp()
        self.renderer.ResetCameraClippingRange()

    def _state(self):
        m = self.mapper
        return (f"{self.preset} | {MODES[m.GetShadingMode()]} | "
                f"{INTERPOLATION_NAMES[m.GetAmbientInterpolation()]} | "
                f"{'CPU' if m.GetRenderBackend() else 'GPU'} | Dim1 {m.GetDim1():.2f} | "
                f"progressive {'on' if m.GetProgressiveRefinement() else 'off'}")

    def render(self):
        m = self.mapper
        count = m.GetPrecomputeCount()
        # The overlay shows the state being drawn and the previous frame's time.
        self.text.SetInput(f"{self._state()} | last frame {self.last_ms:.0f} ms   (h: help)")
        t0 = time.perf_counter()
        self.window.Render()
        self.window.WaitForCompletion()
        dt = time.perf_counter() - t0
        self.last_ms = 1e3 * dt
        pre = ""
        if m.GetPrecomputeCount() != count:
            pre = f", field recomputed in {m.GetLastPrecomputeSeconds():.2f} s"
        self.status = f"{self._state()} | {1e3 * dt:.0f} ms{pre}"
        return dt

    # ---- keys --------------------------------------------------------------------------
    def handle_key(self, key):
        """Apply one key; returns True when it was ours (False: VTK's default applies)."""
        m = self.mapper
        if key and key.isdigit() and 1 <= int(key) <= len(self.presets):
            self.set_preset(int(key) - 1)
        elif key in MODE_KEYS:
            m.SetShadingMode(getattr(m, MODE_KEYS[key]))
            self.render()
        elif key == "m":
            m.SetShadingMode((m.GetShadingMode() + 1) % len(MODES))
            self.render()
        elif key == "i":
            order = [m.MASKED_TRILINEAR, m.INVERSE_DISTANCE, m.TRILINEAR]
            m.SetAmbientInterpolation(order[(order.index(m.GetAmbientInterpolation()) + 1) % 3])
            self.render()
        elif key == "b":
            m.SetRenderBackend(m.CPU if m.GetRenderBackend() == m.GPU else m.GPU)
            self.render()
        elif key in ("plus", "equal", "+", "KP_Add"):
            m.SetDim1(m.GetDim1() + 0.1)
            self.render()
        elif key in ("minus", "-", "KP_Subtract"):
            m.SetDim1(max(0.0, m.GetDim1() - 0.1))
            self.render()
        elif key == "p":
            m.SetProgressiveRefinement(0 if m.GetProgressiveRefinement() else 1)
            self.render()
        elif key == "r":
            self.reset_camera()
            self.render()
        elif key == "h":
            print(__doc__.split("Needs an X display")[0].split("\n", 2)[2])
        else:
            return False
        print(self.status, flush=True)
        return True

    def interact(self):
        self.make_interactor().Start()

    def make_interactor(self):
        """The interactor (initialised, first frame drawn), its key handler installed."""
        from vtkmodules.vtkInteractionStyle import vtkInteractorStyleTrackballCamera
        from vtkmodules.vtkRenderingCore import vtkRenderWindowInteractor

        interactor = vtkRenderWindowInteractor()
        style = vtkInteractorStyleTrackballCamera()
        interactor.SetInteractorStyle(style)
        interactor.SetRenderWindow(self.window)

        # An observer of the style's CharEvent replaces vtkInteractorStyle::OnChar (which
        # would toggle stereo on '3' and wireframe on 'w'); keys that are not ours go on to
        # OnChar, so 'q' and 'e' still quit.
        def on_char(_obj, _event):
            if not self.handle_key(interactor.GetKeySym()):
                style.OnChar()

        style.AddObserver("CharEvent", on_char)
        # Interactive: preset changes recompute the field on a worker thread; the view
        # keeps turning (with the previous field) and updates itself when it is ready.
        # The off-screen test has no running event loop, so it stays synchronous.
        # With ProgressiveRefinement (on by default) a coarse field comes first: the
        # terminal says when each stage arrives.
        self.mapper.AsynchronousPrecomputeOn()
        self._watch_stages()
        interactor.Initialize()
        self.render()
        print(self.status, flush=True)
        print("keys: 1-5 presets, f/a/t/d/m shading, i interpolation, b backend, +/- Dim1, "
              "p progressive, r reset, h help, q quit", flush=True)
        return interactor

    def _watch_stages(self):
        """Print each field stage the asynchronous precompute brings (the coarse, then the
        requested one), with its time since the edit that asked for it."""
        m = self.mapper
        seen = {"coarse": m.GetCoarseStageCount(), "field": m.GetPrecomputeCount()}
        started = [time.perf_counter()]

        def on_start(_obj, _event):
            started[0] = time.perf_counter()

        def on_render(_obj, _event):
            dt = time.perf_counter() - started[0]
            if m.GetCoarseStageCount() != seen["coarse"]:
                seen["coarse"] = m.GetCoarseStageCount()
                print(f"coarse field after {dt:.2f} s (its precompute {m.GetLastCoarseStageSeconds():.2f} s)",
                      flush=True)
            if m.GetPrecomputeCount() != seen["field"]:
                seen["field"] = m.GetPrecomputeCount()
                print(f"requested field after {dt:.2f} s (its precompute {m.GetLastPrecomputeSeconds():.2f} s)",
                      flush=True)

        m.AddObserver("StartEvent", on_start)
        self.window.AddObserver("EndEvent", on_render)

    def snapshot(self):
        from shadowless import scene

        return scene.read_rgba(self.window)


def offscreen_test(viewer, save):
    """Two presets through the key handler, off screen; the images must differ."""
    import numpy as np

    images = []
    for key in ("1", "2"):
        viewer.handle_key(key)
        images.append(viewer.snapshot())
    for key in ("a", "t", "d", "m", "i", "+", "-", "b", "b", "p", "p"):  # every other handler
        viewer.handle_key(key)
    viewer.handle_key("f")
    m = viewer.mapper
    diff = float(np.abs(images[0][..., :3] - images[1][..., :3]).mean())
    lit = [float((img[..., 3] > 0.05).mean()) for img in images]
    print(f"offscreen test: presets {viewer.presets[0]} and {viewer.presets[1]}: "
          f"covered fractions {lit[0]:.3f}, {lit[1]:.3f}; mean |difference| {diff:.4f}; "
          f"precomputes {m.GetPrecomputeCount()}", flush=True)
    if save:
        from shadowless.io import write_png

        d = pathlib.Path(save)
        d.mkdir(parents=True, exist_ok=True)
        for name, img in zip(viewer.presets, images):
            write_png(d / f"viewer_{name}.png", img)
    ok = all(f > 0.001 for f in lit) and diff > 1e-3 and m.GetPrecomputeCount() == 2
    if not ok:
        print("offscreen test FAILED: an image is empty, the presets look the same, or the "
              "field was not computed exactly once per preset", file=sys.stderr)
    return 0 if ok else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n", 2)[2])
    ap.add_argument("input", nargs="?", default=str(ROOT / ".cache" / "data" / "lung1_image.nrrd"))
    ap.add_argument("--size", type=int, default=640, help="window size (default 640; test 256)")
    ap.add_argument("--lights", type=int, default=72)
    ap.add_argument("--offscreen-test", action="store_true",
                    help="render two presets off screen and exit (for tests; EGL without DISPLAY)")
    ap.add_argument("--save", metavar="DIR", help="with --offscreen-test: write the images here")
    args = ap.parse_args(argv)
    if not args.offscreen_test and not os.environ.get("DISPLAY"):
        sys.exit("viewer.py: the interactive viewer needs an X display (on a headless "
                 "machine: viewer.py --offscreen-test renders through EGL)")
    from shadowless import scene

    try:
        scene.require_display()
    except scene.NoDisplayError as e:
        sys.exit(f"viewer.py: {e}")
    size = args.size if not args.offscreen_test or args.size != 640 else 256
    viewer = Viewer(args.input, size, args.offscreen_test, args.lights)
    if args.offscreen_test:
        return offscreen_test(viewer, args.save)
    viewer.interact()
    return 0


if __name__ == "__main__":
    sys.exit(main())
