"""Lifetime and concurrency of vtkAmbientFieldVolumeMapper.

- 1000 opacity edits, each recomputing the field and rendering, keep the resident memory
  flat after a warm-up (a leaked field, table or texture per edit would grow it by tens
  of MiB);
- one mapper drawn by two renderers of one window and by two windows gives, in each, the
  image a single window gives, without OpenGL errors or VTK state-cache warnings;
- a window that dies without releasing the mapper (its volume was given another mapper),
  followed by a new window (often at the same address), draws correctly;
- an asynchronous precompute cancelled at random moments by a newer edit, an abort, an
  explicit cancel or the mapper's destruction (a seeded stress run) never crashes, hangs
  or leaks a worker thread, and the last state's image is the synchronous one.

The 200-window release check is the C++ test TestAmbientFieldLifetime (it counts the
mapper's ReleaseGraphicsResources calls). Figures are printed (pytest -s) and recorded in
docs/reliability.md. SHADOWLESS_LONG_TESTS=1 runs longer variants.
"""

import gc
import os
import random
import time

import numpy as np
import pytest

from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from conftest import resident_mib
from mapper_scenes import Scene, grab, image_data, new_mapper, shell_phantom, volume_property
from test_mapper_async import Loop, set_opacity

LONG = os.environ.get("SHADOWLESS_LONG_TESTS") == "1"
OPACITY = ((0, 0.0), (250, 0.0), (500, 0.3), (1000, 0.9))
# OpenGL errors and VTK's state-cache checks go to stderr through vtkLogger.
GL_TROUBLE = ("Error in cache state", "OpenGL errors detected", "ERR|")


def thread_count():
    return len(os.listdir("/proc/self/task"))


def window(width, height):
    w = vtkRenderWindow()
    w.SetSize(width, height)
    w.SetMultiSamples(0)
    w.OffScreenRenderingOn()
    return w


def view(win, mapper, prop, camera, viewport=(0, 0, 1, 1)):
    """A renderer of `win` drawing a new vtkVolume of `mapper` through `camera`."""
    ren = vtkRenderer()
    ren.SetViewport(*viewport)
    ren.SetActiveCamera(camera)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    win.AddRenderer(ren)
    return ren, vol


def test_the_memory_probe_sees_an_allocation():
    """What the bounds below rely on: 64 MiB written shows in VmRSS."""
    before = resident_mib()
    block = b"\x01" * (64 << 20)
    grown = resident_mib() - before
    del block
    assert grown > 56, f"VmRSS grew {grown:.1f} MiB for 64 MiB written"


def test_opacity_edits_keep_memory_bounded():
    edits = 5000 if LONG else 1000
    m = new_mapper(NumberOfLights=8, FieldResolutionScale=1.0, NumberOfThreads=1)
    s = Scene(m, image_data(shell_phantom(24)), size=32)
    op = s.prop.GetScalarOpacity()
    marks = {}
    t0 = time.perf_counter()
    for i in range(edits):
        op.RemoveAllPoints()
        for x, a in ((0, 0.0), (250, 0.0), (500, 0.2 + 0.6 * i / edits), (1000, 0.9)):
            op.AddPoint(x, a)
        s.win.Render()
        if i + 1 in (1, edits // 4, edits // 2, 3 * edits // 4, edits):
            marks[i + 1] = resident_mib()
    seconds = time.perf_counter() - t0
    assert m.GetPrecomputeCount() == edits, "an edit did not recompute the field"
    assert m.GetLastErrorText() == ""
    assert grab(s.win)[..., :3].max() > 0, "the last frame is empty"
    growth = marks[edits] - marks[edits // 4]
    per_edit_field = 24 ** 3 * 4 / 2 ** 20
    print(f"\n{edits} opacity edits (24^3, field 24^3, a render each, {seconds:.1f} s): VmRSS "
          + ", ".join(f"{k}: {v:.1f}" for k, v in marks.items())
          + f" MiB; growth after the first quarter {growth:.2f} MiB "
          f"(one field per edit would be {per_edit_field * 3 * edits / 4:.0f} MiB)")
    assert growth < 8.0, marks


def test_one_mapper_in_two_renderers_and_two_windows(capfd):
    img = image_data(shell_phantom(32))
    single = Scene(new_mapper(), img, size=48)
    reference = single.render()
    camera = single.ren.GetActiveCamera()
    m = new_mapper()
    m.SetInputData(img)
    prop = volume_property()
    win_a, win_b = window(48, 48), window(48, 48)
    keep = [view(win_a, m, prop, camera), view(win_b, m, prop, camera)]
    for frame in range(3):  # each switch releases the other window's objects
        for w in (win_a, win_b):
            w.Render()
            assert np.array_equal(grab(w), reference), f"frame {frame}: differs from one window"
    # The same vtkVolume in a third window, and two renderers side by side in a fourth.
    ren_c = vtkRenderer()
    ren_c.SetActiveCamera(camera)
    ren_c.AddVolume(keep[0][1])
    win_c = window(48, 48)
    win_c.AddRenderer(ren_c)
    win_d = window(96, 48)
    keep += [view(win_d, m, prop, camera, (0, 0, 0.5, 1)), view(win_d, m, prop, camera, (0.5, 0, 1, 1))]
    for w in (win_a, win_c, win_d, win_a):
        w.Render()
    both = grab(win_d)
    assert np.array_equal(both[:, :48], reference) and np.array_equal(both[:, 48:], reference)
    assert np.array_equal(grab(win_a), reference)
    assert m.GetPrecomputeCount() == 1 and m.GetLastErrorText() == ""
    err = capfd.readouterr().err
    assert not any(t in err for t in GL_TROUBLE), err[:2000]


def test_a_window_that_dies_unreleased_is_forgotten(capfd):
    """The mapper leaves window A's scene without a release (its volume takes another
    mapper), A dies, and B (often at A's address) must get fresh textures."""
    img = image_data(shell_phantom(32))
    single = Scene(new_mapper(), img, size=48)
    reference = single.render()
    m = new_mapper()
    m.SetInputData(img)
    for trial in range(4):
        win_a = window(48, 48)
        _, vol = view(win_a, m, single.prop, single.ren.GetActiveCamera())
        win_a.Render()
        other = new_mapper()
        other.SetInputData(img)
        vol.SetMapper(other)
        del win_a, vol
        gc.collect()
        win_b = window(48, 48)
        keep = view(win_b, m, single.prop, single.ren.GetActiveCamera())
        win_b.Render()
        assert np.array_equal(grab(win_b), reference), f"trial {trial}"
        del keep, win_b
    err = capfd.readouterr().err
    assert not any(t in err for t in GL_TROUBLE), err[:2000]


# ---- the asynchronous precompute under random cancellation --------------------------------


@pytest.mark.parametrize("also_cancel", [False, True])
def test_an_abort_cancels_an_asynchronous_precompute(also_cancel):
    """SetAbortExecute(1) from a ProgressEvent observer (the polling timer reports progress)
    cancels the worker, and the abort stays one for that state; an observer that also
    calls CancelPrecompute() from inside the event must not crash the timer."""
    m = new_mapper(NumberOfLights=256)
    m.AsynchronousPrecomputeOn()
    s = Scene(m, image_data(shell_phantom(40)), size=32)
    loop = Loop(s)
    fired = []

    def abort(mapper, _event):
        if not fired:
            fired.append(mapper.GetProgress())
            mapper.SetAbortExecute(1)
            if also_cancel:
                mapper.CancelPrecompute()

    m.AddObserver("ProgressEvent", abort)
    s.win.Render()
    loop.run(m)
    assert fired
    if also_cancel:
        # CancelPrecompute() drops the job without a failure: the timer's render restarts it.
        assert m.GetPrecomputeCount() == 1 and m.GetLastErrorText() == ""
        return
    assert m.GetPrecomputeCount() == 0 and "cancelled" in m.GetLastErrorText()
    s.win.Render()
    assert not m.IsPrecomputePending(), "an aborted precompute restarted for the same state"
    set_opacity(s.prop, ((0, 0.0), (250, 0.0), (500, 0.5), (1000, 0.9)))
    s.win.Render()  # a change of the field's inputs computes again
    loop.run(m)
    assert m.GetPrecomputeCount() == 1 and m.GetLastErrorText() == ""


class Stress:
    """A scene with an asynchronous mapper, a hand-driven loop and a seeded dice."""

    def __init__(self, seed, img):
        self.rng = random.Random(seed)
        self.img = img
        self.opacity = OPACITY
        self.aborts = 0
        self.fresh()

    def fresh(self):
        m = new_mapper(NumberOfLights=self.rng.choice((64, 128, 256)))
        m.AsynchronousPrecomputeOn()
        self.scene = Scene(m, self.img, volume_property(self.opacity), size=32)
        self.loop = Loop(self.scene)
        self.abort_next = False
        m.AddObserver("ProgressEvent", self._progress)

    def _progress(self, mapper, _event):
        if self.abort_next:
            self.abort_next = False
            self.aborts += 1
            mapper.SetAbortExecute(1)

    @property
    def mapper(self):
        return self.scene.mapper

    def edit(self):
        peak = round(self.rng.uniform(0.2, 0.9), 3)
        self.opacity = ((0, 0.0), (250, 0.0), (500, peak), (1000, 0.9))
        set_opacity(self.scene.prop, self.opacity)
        self.scene.win.Render()

    def tick(self):
        time.sleep(self.rng.uniform(0.0, 0.03))
        self.loop.iren.SetTimerEventPlatformId(42)
        self.loop.iren.TimerEvent()

    def step(self):
        """One random action; returns its name, with "+pending" when a precompute was
        running (or finished and not yet taken) as it began."""
        action = self.rng.choice(("edit", "edit", "edit", "tick", "tick", "render", "abort",
                                  "cancel", "wait", "destroy"))
        pending = self.mapper.IsPrecomputePending()
        if action == "edit":
            self.edit()
        elif action == "tick":
            self.tick()
        elif action == "render":
            self.scene.win.Render()
        elif action == "abort":
            self.abort_next = True
            self.tick()
        elif action == "cancel":
            self.mapper.CancelPrecompute()
        elif action == "wait":
            self.mapper.WaitForPrecompute()
        elif action == "destroy":  # at whatever moment its worker is in
            del self.scene, self.loop
            gc.collect()
            self.fresh()
        return action + ("+pending" if pending else "")


def test_async_precompute_survives_random_cancellation():
    steps = 400 if LONG else 80
    img = image_data(shell_phantom(40))
    threads_before = thread_count()
    stress = Stress(20240611, img)
    counts = {}
    t0 = time.perf_counter()
    for i in range(steps):
        if i == steps // 4:
            rss_start = resident_mib()  # after a warm-up: GL contexts, shaders, pools
        action = stress.step()
        counts[action] = counts.get(action, 0) + 1
        assert time.perf_counter() - t0 < (600 if LONG else 120), "the stress run hangs"
    # The last state: a change nothing cancels, driven to the end by the timer.
    stress.abort_next = False
    stress.edit()
    stress.loop.run(stress.mapper)
    assert stress.mapper.GetLastErrorText() == "", stress.mapper.GetLastErrorText()
    final = grab(stress.scene.win)
    lights, opacity, aborts = stress.mapper.GetNumberOfLights(), stress.opacity, stress.aborts
    del stress
    gc.collect()
    rss_end, threads_after = resident_mib(), thread_count()
    sync = Scene(new_mapper(NumberOfLights=lights), img, volume_property(opacity), size=32)
    expected = sync.render()
    print(f"\n{steps} random steps {counts} ({aborts} aborts fired), {time.perf_counter() - t0:.1f} s; "
          f"threads {threads_before} -> {threads_after}; VmRSS {rss_start:.1f} -> {rss_end:.1f} MiB")
    for what in ("edit+pending", "cancel+pending", "destroy+pending"):
        assert counts.get(what, 0) > 0, f"the run never did {what}: change the seed"
    assert aborts > 0, "no abort fired: change the seed"
    assert np.abs(final - expected).max() <= 1, "the last state's image is not the synchronous one"
    assert threads_after <= threads_before, "a worker thread outlived its mapper"
    assert rss_end - rss_start < 16.0
