"""vtkAmbientFieldVolumeMapper's asynchronous precompute (AsynchronousPrecompute).

An interactive application must stay usable while the field is recomputed: with the
option on and an interactor attached, Render() returns at once (drawing with the previous
field of the same data, or with no ambient term before the first), a repeating interactor
timer polls the worker and calls the interactor's Render() when the field is ready, and a
newer change cancels a running precompute. The event loop is driven by hand here: a
vtkGenericRenderWindowInteractor whose CreateTimerEvent the test answers, then
TimerEvent() calls, as a GUI toolkit's loop would make them.
"""

import time

import numpy as np
import pytest

from vtkmodules.vtkRenderingUI import vtkGenericRenderWindowInteractor

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import Mapper, Scene, grab, image_data, new_mapper, shell_phantom, volume_property

PLATFORM_TIMER = 42
OPACITY_B = ((0, 0.0), (250, 0.0), (500, 0.6), (1000, 1.0))
OPACITY_C = ((0, 0.0), (300, 0.0), (600, 0.2), (1000, 0.5))


class Loop:
    """A hand-driven event loop on a generic interactor attached to the scene's window."""

    def __init__(self, scene):
        self.iren = vtkGenericRenderWindowInteractor()
        self.iren.SetRenderWindow(scene.win)
        self.iren.Enable()
        self.created, self.destroyed, self.renders = [], [], []
        self.iren.AddObserver("CreateTimerEvent", self._create)
        self.iren.AddObserver("DestroyTimerEvent", lambda o, e: self.destroyed.append(1))
        self.iren.AddObserver("RenderEvent", lambda o, e: self.renders.append(1))

    def _create(self, iren, event):
        iren.SetTimerEventPlatformId(PLATFORM_TIMER)
        self.created.append(iren.GetTimerEventDuration())

    def run(self, mapper, timeout=60.0):
        """Fire the timer every 20 ms until the mapper has nothing pending."""
        t0 = time.perf_counter()
        while mapper.IsPrecomputePending():
            assert time.perf_counter() - t0 < timeout, "the precompute never finished"
            time.sleep(0.02)
            self.iren.SetTimerEventPlatformId(PLATFORM_TIMER)
            self.iren.TimerEvent()


def reference(opacity=None, **settings):
    """The synchronous image of the same scene."""
    s = Scene(new_mapper(**settings), image_data(shell_phantom(40)),
              volume_property(opacity) if opacity else None, size=64)
    s.win.Render()
    return grab(s.win)


def async_scene(**settings):
    m = new_mapper(**settings)
    m.AsynchronousPrecomputeOn()
    s = Scene(m, image_data(shell_phantom(40)), size=64)
    return m, s


def set_opacity(prop, nodes):
    op = prop.GetScalarOpacity()
    op.RemoveAllPoints()
    for x, a in nodes:
        op.AddPoint(x, a)


def close(a, b):
    return int(np.abs(a - b).max()) <= 1


def test_off_by_default_and_synchronous_without_an_interactor():
    assert Mapper().GetAsynchronousPrecompute() == 0
    m, s = async_scene()
    s.win.Render()  # no interactor: nothing could poll a worker, so it computes now
    assert m.GetPrecomputeCount() == 1 and not m.IsPrecomputePending()
    assert close(grab(s.win), reference())


def test_render_returns_at_once_and_the_timer_brings_the_field():
    m, s = async_scene()
    loop = Loop(s)
    s.win.Render()
    assert m.IsPrecomputePending() and m.GetPrecomputeCount() == 0
    assert loop.created == [100], "the mapper did not start its 100 ms polling timer"
    # Before the first field: no ambient term, i.e. the image of Dim1 = 0.
    assert close(grab(s.win), reference(Dim1=0.0))
    progress = []
    m.AddObserver("ProgressEvent", lambda o, e: progress.append(o.GetProgress()))
    loop.run(m)
    assert m.GetPrecomputeCount() == 1 and m.GetLastErrorText() == ""
    assert loop.renders, "the finished field did not trigger the interactor's Render()"
    assert loop.destroyed, "the polling timer was not destroyed"
    assert progress and all(0.0 <= p <= 1.0 for p in progress)
    # The timer's render drew the finished field: the synchronous image, to the pixel.
    assert close(grab(s.win), reference())
    s.win.Render()  # camera or nothing changed: no new precompute
    assert m.GetPrecomputeCount() == 1 and not m.IsPrecomputePending()


def test_edits_keep_the_stale_field_and_the_latest_wins():
    m, s = async_scene()
    loop = Loop(s)
    s.win.Render()
    loop.run(m)
    first = grab(s.win)
    set_opacity(s.prop, OPACITY_B)
    s.win.Render()  # starts B's precompute; draws B's tables with the old field
    assert m.IsPrecomputePending()
    stale = grab(s.win)
    assert not close(stale, first), "the opacity edit did not show before its field"
    set_opacity(s.prop, OPACITY_C)
    s.win.Render()  # cancels B, starts C
    loop.run(m)
    assert m.GetPrecomputeCount() == 2, "the cancelled precompute was counted (or C's was not)"
    assert close(grab(s.win), reference(OPACITY_C))


def test_reverting_an_edit_cancels_its_precompute():
    m, s = async_scene()
    loop = Loop(s)
    s.win.Render()
    loop.run(m)
    original = [(x, a) for x, a in ((0, 0.0), (250, 0.0), (500, 0.3), (1000, 0.9))]
    set_opacity(s.prop, OPACITY_B)
    s.win.Render()
    assert m.IsPrecomputePending()
    set_opacity(s.prop, original)
    s.win.Render()
    assert not m.IsPrecomputePending(), "a precompute for an abandoned state kept running"
    assert m.GetPrecomputeCount() == 1
    assert close(grab(s.win), reference())


def test_wait_cancel_and_delete_while_running():
    m, s = async_scene(NumberOfLights=512)
    Loop(s)
    s.win.Render()
    assert m.IsPrecomputePending()
    assert m.WaitForPrecompute() and m.GetPrecomputeCount() == 1
    assert not m.IsPrecomputePending() and m.GetPrecomputeProgress() == 1.0
    set_opacity(s.prop, OPACITY_B)
    s.win.Render()
    m.CancelPrecompute()
    assert not m.IsPrecomputePending() and m.GetPrecomputeCount() == 1
    set_opacity(s.prop, OPACITY_C)
    s.win.Render()
    assert m.IsPrecomputePending()
    del s, m  # the destructor cancels and joins the worker: no crash, no leak report
